"""Trains JointFlowNet on a dataset written by `fhf dataset`, exports joint_flow.onnx and metrics.json.

    python train.py --data data/train --val data/val --out models/joint_flow --max-minutes 30 --threads 2
    python train.py --data DIR --out /tmp/jf --smoke          # CI: a few steps, then export (< 1 min)

Loss (mm): mean L2 distance of the predicted joints at the 17 frame times to the ground truth, relative
to joint 9 (the paper's loss), plus the absolute mean L2 distance (weights --w-rel, --w-abs; 1:1).
The absolute term scores what inference keeps (--translation fit, the default): the joints' centroid
trajectory is the WLS fit's (`joint_flow::keep_fit_translation` in the crate), so the network's own change to
it is taken out before the loss and never trained or selected on. `--translation own` scores the
network's own translation (the networks trained before 2026-12-17).
--window-weight inverse (the default) weights each window by 1 / (its WLS fit's root-relative error + 1 mm),
normalised over the batch, so the loss measures each window's error relative to LPF's on it, as the
out-of-distribution targets do: with plain means (--window-weight uniform, the networks before 2026-12-17)
the noisy windows' tens of mm outweighed the clean ones, and the network added ~1.4 mm to nearly clean
joints (1.73x LPF at noise x0.05). Validation and the epoch choice use the same weights.
Adam, learning rate cosine from --lr to --lr-min over the run (the run's progress is the larger of the
epoch fraction and the time-budget fraction), early stopping on the validation loss; the best
validation weights are exported.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import amp  # noqa: E402  (models/amp.py: --amp auto)
from model import NUM_JOINTS, ROOT_JOINT, T_FRAMES, JointFlowNet, parameter_count  # noqa: E402

ONNX_NAME = "joint_flow.onnx"


# ---- data ----------------------------------------------------------------------------------------------
def load_dataset(path: str, harmonics: int) -> dict:
    with open(os.path.join(path, "meta.json")) as f:
        meta = json.load(f)
    n, t, j = int(meta["count"]), int(meta.get("T", T_FRAMES)), int(meta.get("J", NUM_JOINTS))
    h = int(meta.get("harmonics", harmonics))
    if (t, j) != (T_FRAMES, NUM_JOINTS):
        raise SystemExit(f"{path}: T={t}, J={j}; this network needs T={T_FRAMES}, J={NUM_JOINTS}")
    if h != harmonics:
        raise SystemExit(f"{path}: dataset has {h} harmonics, --harmonics is {harmonics}")
    m = 3 * (2 * h + 1)
    shapes = {"joints": (n, t, j, 3), "weights": (n, t), "init": (n, j, m), "truth": (n, t, j, 3)}
    out = {"meta": meta}
    for name, shape in shapes.items():
        arr = np.fromfile(os.path.join(path, f"{name}.f32"), dtype="<f4")
        if arr.size != int(np.prod(shape)):
            raise SystemExit(f"{path}/{name}.f32: {arr.size} floats, {shape} expected")
        out[name] = torch.from_numpy(arr.reshape(shape).astype(np.float32))
    for name in ("weights", "init", "truth"):
        if not torch.isfinite(out[name]).all():
            raise SystemExit(f"{path}/{name}.f32 holds non-finite values")
    return out


def subset(d: dict, idx) -> dict:
    return {k: (v[idx] if torch.is_tensor(v) else v) for k, v in d.items()}


def count(d: dict) -> int:
    return d["joints"].shape[0]


# ---- loss and metrics ------------------------------------------------------------------------------------
def errors_mm(pred: torch.Tensor, truth: torch.Tensor):
    """Per-joint L2 errors [B, T, J] in mm: root-relative (joint 9) and absolute."""
    rel = (pred - pred[:, :, ROOT_JOINT:ROOT_JOINT + 1]) - (truth - truth[:, :, ROOT_JOINT:ROOT_JOINT + 1])
    return 1000.0 * rel.norm(dim=-1), 1000.0 * (pred - truth).norm(dim=-1)


def with_fit_translation(pred: torch.Tensor, fit: torch.Tensor) -> torch.Tensor:
    """`pred` [B, T, J, 3] with its joints' centroid per frame replaced by `fit`'s: the positions of the
    crate's `keep_fit_translation` (it removes the centroid change per coefficient; the series are linear)."""
    return pred - pred.mean(dim=2, keepdim=True) + fit.mean(dim=2, keepdim=True)


def window_errors(model: JointFlowNet, coeffs: torch.Tensor, b: dict, translation: str = "fit"):
    """Per-joint errors (mm) [B, T, J] of a batch's network output `coeffs`: root-relative and absolute
    (the absolute with the WLS fit's translation, or with the network's own for `translation` "own"),
    and the WLS fit's root-relative error (what `window_loss` weights each window by)."""
    pred, fit = model.positions(coeffs.float()), model.positions(b["init"])
    if translation == "fit":
        pred = with_fit_translation(pred, fit)
    rel, ab = errors_mm(pred, b["truth"])
    return rel, ab, errors_mm(fit, b["truth"])[0]


def window_loss(rel: torch.Tensor, ab: torch.Tensor, init_rel: torch.Tensor, w_rel: float, w_abs: float,
                weighting: str) -> tuple[torch.Tensor, torch.Tensor]:
    """The loss of a batch from per-joint errors [B, T, J] (mm) and the WLS fit's root-relative errors
    `init_rel` [B, T, J]: returns (sum of window weights x window losses, sum of weights)."""
    per_window = w_rel * rel.mean(dim=(1, 2)) + w_abs * ab.mean(dim=(1, 2))
    if weighting == "uniform":
        wgt = torch.ones_like(per_window)
    else:
        wgt = 1.0 / (init_rel.mean(dim=(1, 2)).detach() + 1.0)
    return (wgt * per_window).sum(), wgt.sum()


def rotate_z(d: dict, ang: torch.Tensor, per_coord: int) -> dict:
    """Rotates a batch about the camera axis (exact for the WLS init too: the fit is linear and isotropic)."""
    c, s = torch.cos(ang), torch.sin(ang)
    zero, one = torch.zeros_like(c), torch.ones_like(c)
    r = torch.stack([torch.stack([c, -s, zero], -1), torch.stack([s, c, zero], -1),
                     torch.stack([zero, zero, one], -1)], -2)  # [B, 3, 3]
    out = dict(d)
    out["joints"] = torch.einsum("bij,btkj->btki", r, d["joints"])
    out["truth"] = torch.einsum("bij,btkj->btki", r, d["truth"])
    b = d["init"].shape[0]
    init = d["init"].reshape(b, NUM_JOINTS, 3, per_coord)
    out["init"] = torch.einsum("bij,bkjm->bkim", r, init).reshape(b, NUM_JOINTS, 3 * per_coord)
    return out


@torch.no_grad()
def evaluate(model: JointFlowNet, d: dict, a, batch: int = 1024) -> dict:
    """Mean errors (mm) of the network and of its input fit, and the loss of `a` (the arguments: its
    weights, window weighting and translation); `net_abs` with `a.translation`, `net_abs_own` always with
    the network's own."""
    model.eval()
    sums = {k: 0.0 for k in ("net_rel", "net_abs", "net_abs_own", "init_rel", "init_abs", "net_rel_missing",
                             "net_abs_missing", "init_rel_missing", "init_abs_missing")}
    n_all = 0
    n_missing = 0
    loss_num, loss_den = 0.0, 0.0
    for s in range(0, count(d), batch):
        j, w, i, g = (d[k][s:s + batch] for k in ("joints", "weights", "init", "truth"))
        missing = (w <= 0).unsqueeze(-1).expand(-1, -1, NUM_JOINTS)  # [B, T, J]
        net, fit = model.positions(model(j, w, i)), model.positions(i)
        sums["net_abs_own"] += errors_mm(net, g)[1].sum().item()
        init_rel = errors_mm(fit, g)[0]
        for tag, pos in (("net", with_fit_translation(net, fit) if a.translation == "fit" else net), ("init", fit)):
            rel, ab = errors_mm(pos, g)
            if tag == "net":
                num, den = window_loss(rel, ab, init_rel, a.w_rel, a.w_abs, a.window_weight)
                loss_num += num.item()
                loss_den += den.item()
            sums[f"{tag}_rel"] += rel.sum().item()
            sums[f"{tag}_abs"] += ab.sum().item()
            sums[f"{tag}_rel_missing"] += rel[missing].sum().item()
            sums[f"{tag}_abs_missing"] += ab[missing].sum().item()
        n_all += rel.numel()
        n_missing += int(missing.sum())
    out = {k: v / max(n_missing if "missing" in k else n_all, 1) for k, v in sums.items()}
    out["missing_frame_fraction"] = n_missing / max(n_all, 1)
    out["loss"] = loss_num / max(loss_den, 1e-12)
    return out


# ---- export ----------------------------------------------------------------------------------------------
def export_onnx(model: JointFlowNet, path: str, sample: dict) -> dict:
    import onnx
    import onnxruntime as ort

    model.eval()
    args = tuple(sample[k][:1] for k in ("joints", "weights", "init"))
    # exported in its joint-major form (JointFlowNet.forward_joint_major: the same function in the layout
    # tract runs fastest; the checks below compare the file with the frame-major forward), its parameters
    # kept as named initializers (no constant folding: tract and onnxruntime fold the weight transposes at
    # load), so that hint_train.load_shipped reads them back by name
    model.forward = model.forward_joint_major
    try:
        torch.onnx.export(
            model, args, path, dynamo=False, opset_version=17, do_constant_folding=False,
            input_names=["joints", "weights", "init"], output_names=["coeffs"],
            dynamic_axes={"joints": {0: "batch"}, "weights": {0: "batch"}, "init": {0: "batch"}, "coeffs": {0: "batch"}},
        )
    finally:
        del model.forward
    graph = onnx.load(path)
    # the exporter names the output's fixed axes symbolically: state them
    dims = graph.graph.output[0].type.tensor_type.shape.dim
    for d, v in zip(dims[1:], (NUM_JOINTS, model.per_point)):
        d.ClearField("dim_param")
        d.dim_value = v
    onnx.checker.check_model(graph, full_check=True)
    onnx.save(graph, path)
    ops = sorted({n.op_type for n in graph.graph.node})
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    max_diff = 0.0
    checks = []
    n = count(sample)
    for b in (1, min(4, n), min(16, n)):
        feed = {k: sample[k][:b].numpy() for k in ("joints", "weights", "init")}
        with torch.no_grad():
            ref = model(*(sample[k][:b] for k in ("joints", "weights", "init"))).numpy()
        got = sess.run(["coeffs"], feed)[0]
        diff = float(np.abs(got - ref).max())
        checks.append({"batch": b, "max_abs_diff": diff})
        max_diff = max(max_diff, diff)
    # garbage, even NaN, in weight-0 frames must not change the output
    feed = {k: sample[k][:4].numpy().copy() for k in ("joints", "weights", "init")}
    feed["weights"][:, 5] = 0.0
    base = sess.run(["coeffs"], feed)[0]
    feed["joints"][:, 5] = np.nan
    nan_out = sess.run(["coeffs"], feed)[0]
    nan_ok = bool(np.isfinite(nan_out).all() and np.abs(nan_out - base).max() == 0.0)
    # the file is the joint-major form and the reference the frame-major forward: one function, or no file
    if max_diff > 1e-4 or not nan_ok:
        raise RuntimeError(f"{path}: the exported network differs from the model by {max_diff:g} (NaN in a missing frame ignored: {nan_ok})")
    return {"tract": tract_check(path, sample, sess),"file": os.path.basename(path), "bytes": os.path.getsize(path), "opset": 17, "op_types": ops,
            "onnxruntime_vs_torch_max_abs_diff": max_diff, "checks": checks,
            "missing_frame_nan_ignored": nan_ok, "node_count": len(graph.graph.node)}


def tract_check(path: str, sample: dict, sess) -> dict:
    """Loads and runs the ONNX file with tract's Python bindings (the engine the product uses), if present."""
    try:
        import tract
    except ImportError:
        return {"checked": False, "why": "python package tract not installed"}
    out = {"checked": True, "version": tract.version(), "checks": []}
    try:
        for b in (1, min(4, count(sample))):
            feed = [sample[k][:b].numpy() for k in ("joints", "weights", "init")]
            ref = sess.run(["coeffs"], dict(zip(("joints", "weights", "init"), feed)))[0]
            runnable = tract.onnx().load(path).into_model().into_runnable()
            got = runnable.run(feed)[0].to_numpy()
            out["checks"].append({"batch": b, "max_abs_diff_vs_onnxruntime": float(np.abs(got - ref).max())})
        out["ok"] = all(c["max_abs_diff_vs_onnxruntime"] < 1e-4 for c in out["checks"])
    except Exception as e:  # a failure here is a finding, not a crash of the training run
        out["ok"] = False
        out["error"] = repr(e)
    return out


# ---- training --------------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="training dataset directory (fhf dataset)")
    ap.add_argument("--val", help="validation dataset directory; default: a held-out split of --data")
    ap.add_argument("--val-fraction", type=float, default=0.1)
    ap.add_argument("--out", required=True, help="where joint_flow.onnx and metrics.json go")
    ap.add_argument("--epochs", type=int, default=200)
    ap.add_argument("--max-minutes", type=float, default=30.0, help="training time budget (export excluded)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--harmonics", type=int, default=6)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--lr-min", type=float, default=1e-5)
    ap.add_argument("--weight-decay", type=float, default=0.0)
    ap.add_argument("--w-rel", type=float, default=1.0, help="weight of the root-relative loss")
    ap.add_argument("--w-abs", type=float, default=1.0, help="weight of the absolute loss")
    ap.add_argument("--translation", choices=("fit", "own"), default="fit",
                    help="the translation the absolute loss and the epoch choice score: the WLS fit's (what "
                         "inference keeps) or the network's own")
    ap.add_argument("--window-weight", choices=("inverse", "uniform"), default="inverse",
                    help="inverse: each window weighted by 1 / (its WLS fit's root-relative error + 1 mm); "
                         "uniform: plain mean")
    ap.add_argument("--aug-rot-deg", type=float, default=0.0,
                    help="random rotation about the camera axis, uniform in ±this (0 = off)")
    ap.add_argument("--patience", type=int, default=12, help="epochs without validation improvement")
    ap.add_argument("--max-train", type=int, default=0, help="use at most this many training windows (0 = all)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads; use 2 only on an otherwise idle machine: when other jobs (a cargo "
                         "build) share the 2 cores, 2 OpenMP threads ran a step 5-30x slower than 1")
    ap.add_argument("--convs-per-block", type=int, default=1, choices=(1, 2),
                    help="Chebyshev convolutions per residual block (1 trains ~1.6x faster and did better per minute)")
    ap.add_argument("--hidden", type=int, default=128,
                    help="graph convolution channels (128: the 2026-12-17 network; 64, shipped since 2026-12-24: a stream's learned push 0.53-0.66x, issue #14)")
    ap.add_argument("--mlp", type=int, default=256, help="width of the refinement MLP's two hidden layers")
    ap.add_argument("--residual-input", type=int, default=0, choices=(0, 1),
                    help="each frame's misfit to the WLS fit as extra node features (the noise level made visible)")
    ap.add_argument("--global-context", type=int, default=0, choices=(0, 1),
                    help="1: each joint's refinement MLP also gets the mean temporal feature over all joints")
    ap.add_argument("--amp", choices=("auto", "bf16", "off"), default="auto",
                    help="bfloat16 autocast for training steps (auto: on where the CPU has AVX512-BF16/AMX, "
                         "2x faster there and many times slower where emulated; validation and export stay float32)")
    ap.add_argument("--init", help="start from the weights of this exported joint_flow.onnx (a fine-tune; its widths "
                                   "must be --hidden and --mlp) instead of a fresh network")
    ap.add_argument("--smoke", action="store_true", help="a few steps on a few windows, then export")
    a = ap.parse_args(argv)
    a.amp = amp.resolve(a.amp)

    t_start = time.time()
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)

    train = load_dataset(a.data, a.harmonics)
    if a.val:
        val = load_dataset(a.val, a.harmonics)
    else:
        perm = torch.from_numpy(rng.permutation(count(train)))
        nv = max(1, int(round(a.val_fraction * count(train))))
        val, train = subset(train, perm[:nv]), subset(train, perm[nv:])
    if a.smoke:
        train, val = subset(train, slice(0, 64)), subset(val, slice(0, 32))
        a.epochs, a.batch, a.max_minutes = 2, 16, 0.5
    if a.max_train:
        train = subset(train, slice(0, a.max_train))
    n_train, n_val = count(train), count(val)
    print(f"[joint_flow] train {n_train} windows ({a.data}), val {n_val} windows ({a.val or 'split'})", flush=True)

    config = dict(harmonics=a.harmonics, hidden=a.hidden, mlp=a.mlp, convs_per_block=a.convs_per_block, global_context=bool(a.global_context),
                  residual_input=bool(a.residual_input))
    if a.init:
        from onnx_weights import load_shipped, onnx_widths
        widths = onnx_widths(a.init)
        if widths != {"hidden": a.hidden, "mlp": a.mlp}:
            raise SystemExit(f"--init {a.init} is {widths}, this run --hidden {a.hidden} --mlp {a.mlp}")
        model = load_shipped(a.init, **config)
        print(f"[joint_flow] weights from {a.init}", flush=True)
    else:
        model = JointFlowNet(**config)
    params = parameter_count(model)
    print(f"[joint_flow] {params} parameters ({params * 4 / 1e6:.2f} MB float32)", flush=True)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr, weight_decay=a.weight_decay)
    steps_per_epoch = math.ceil(n_train / a.batch)
    total_steps = max(1, a.epochs * steps_per_epoch)
    budget_s = a.max_minutes * 60.0

    base = evaluate(model, val, a)
    print(f"[joint_flow] init-only val MPJPE: rel {base['init_rel']:.2f} mm, abs {base['init_abs']:.2f} mm", flush=True)
    if a.init:
        print(f"[joint_flow] --init network before training: val loss {base['loss']:.3f}, rel {base['net_rel']:.2f} mm, "
              f"abs {base['net_abs']:.2f} mm", flush=True)
    history = []
    best = {"val_loss": float("inf"), "epoch": -1, "state": None}
    step = 0
    stop_reason = "epochs"
    t_train = time.time()
    for epoch in range(a.epochs):
        model.train()
        perm = torch.from_numpy(rng.permutation(n_train))
        tot = {"loss": 0.0, "rel": 0.0, "abs": 0.0}
        seen = 0
        for s in range(0, n_train, a.batch):
            idx = perm[s:s + a.batch]
            b = subset(train, idx)
            if a.aug_rot_deg > 0:
                ang = (torch.rand(len(idx)) * 2 - 1) * math.radians(a.aug_rot_deg)
                b = rotate_z(b, ang, 2 * a.harmonics + 1)
            progress = max(step / total_steps, (time.time() - t_train) / budget_s)
            lr = a.lr_min + 0.5 * (a.lr - a.lr_min) * (1 + math.cos(math.pi * min(progress, 1.0)))
            for g in opt.param_groups:
                g["lr"] = lr
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=a.amp == "bf16"):
                coeffs = model(b["joints"], b["weights"], b["init"])
            rel, ab, init_rel = window_errors(model, coeffs, b, a.translation)
            num, den = window_loss(rel, ab, init_rel, a.w_rel, a.w_abs, a.window_weight)
            loss = num / den
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            k = len(idx)
            tot["loss"] += loss.item() * k
            tot["rel"] += rel.mean().item() * k
            tot["abs"] += ab.mean().item() * k
            seen += k
            if a.smoke and step >= 4:
                break
            if time.time() - t_train >= budget_s:
                break
        ev = evaluate(model, val, a)
        val_loss = ev["loss"]
        rec = {"epoch": epoch + 1, "lr": lr, "train_loss": tot["loss"] / seen, "train_rel_mm": tot["rel"] / seen,
               "train_abs_mm": tot["abs"] / seen, "val_loss": val_loss, "val_rel_mm": ev["net_rel"],
               "val_abs_mm": ev["net_abs"], "val_abs_own_mm": ev["net_abs_own"], "elapsed_s": time.time() - t_start}
        history.append(rec)
        improved = val_loss < best["val_loss"] - 1e-4
        if improved:
            best = {"val_loss": val_loss, "epoch": epoch + 1,
                    "state": {k: v.detach().clone() for k, v in model.state_dict().items()}}
        print(f"[joint_flow] epoch {epoch + 1:3d} lr {lr:.2e} train {rec['train_loss']:.3f} "
              f"(rel {rec['train_rel_mm']:.2f}, abs {rec['train_abs_mm']:.2f} mm) val {val_loss:.3f} "
              f"(rel {ev['net_rel']:.2f}, abs {ev['net_abs']:.2f} mm){' *' if improved else ''} "
              f"[{rec['elapsed_s']:.0f} s]", flush=True)
        if a.smoke:
            stop_reason = "smoke"
            break
        if epoch + 1 - best["epoch"] >= a.patience:
            stop_reason = f"early stop (no val improvement for {a.patience} epochs)"
            break
        if time.time() - t_train >= budget_s:
            stop_reason = f"time budget ({a.max_minutes} min)"
            break
    train_s = time.time() - t_train
    if best["state"] is not None:
        model.load_state_dict(best["state"])
    final = evaluate(model, val, a)

    os.makedirs(a.out, exist_ok=True)
    onnx_info = export_onnx(model, os.path.join(a.out, ONNX_NAME), val)
    wall_s = time.time() - t_start
    metrics = {
        "model": "JointFlowNet (models/joint_flow/model.py)",
        "smoke": a.smoke,
        "seed": a.seed,
        "parameters": params,
        "weights_bytes_float32": params * 4,
        "train_windows": n_train,
        "val_windows": n_val,
        "data": {"train": a.data, "val": a.val or f"split {a.val_fraction} of train",
                 "train_meta": train["meta"], "val_meta": val["meta"]},
        "config": {k: v for k, v in vars(a).items()},
        "model_config": model.config,
        "epochs_run": len(history),
        "best_epoch": best["epoch"],
        "stop_reason": stop_reason,
        "train_seconds": train_s,
        "wall_seconds": wall_s,
        "threads": a.threads,
        "val_mpjpe_mm": {
            "init_root_relative": final["init_rel"], "init_absolute": final["init_abs"],
            "net_root_relative": final["net_rel"], "net_absolute": final["net_abs"],
            "net_absolute_own_translation": final["net_abs_own"], "translation": a.translation,
            "missing_frames": {"init_root_relative": final["init_rel_missing"], "init_absolute": final["init_abs_missing"],
                               "net_root_relative": final["net_rel_missing"], "net_absolute": final["net_abs_missing"],
                               "fraction_of_frames": final["missing_frame_fraction"]},
        },
        "history": history,
        "onnx": onnx_info,
    }
    with open(os.path.join(a.out, "metrics.json"), "w") as f:
        json.dump(metrics, f, indent=1)
    print(f"[joint_flow] val MPJPE root-relative: init {final['init_rel']:.2f} mm -> net {final['net_rel']:.2f} mm; "
          f"absolute: init {final['init_abs']:.2f} mm -> net {final['net_abs']:.2f} mm (best epoch {best['epoch']})")
    print(f"[joint_flow] {onnx_info['file']}: {onnx_info['bytes']} bytes, onnxruntime vs torch max |diff| "
          f"{onnx_info['onnxruntime_vs_torch_max_abs_diff']:.2e}, ops {', '.join(onnx_info['op_types'])}")
    tr = onnx_info["tract"]
    print(f"[joint_flow] tract: {'not checked (' + tr['why'] + ')' if not tr['checked'] else ('ok' if tr['ok'] else 'FAILED') + ' ' + tr['version'] + ' ' + str(tr.get('checks') or tr.get('error'))}")
    print(f"[joint_flow] training {train_s:.1f} s, wall time {wall_s:.1f} s ({stop_reason})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
