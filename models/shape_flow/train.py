"""Trains ShapeFlowNet on windows written by `fhf shape-dataset`, exports shape_flow.onnx and metrics.json.

    python train.py --data data/shape_train --val data/shape_val --out models/shape_flow --max-minutes 30
    python train.py --data DIR --out /tmp/sf --smoke          # CI: a few steps, then export (< 1 min)

The joint flow network is frozen: its output is already baked into the data set (pose flow of every
window). Loss: the paper's correspondence loss, the mean L2 distance (mm) between the final query
positions (pose flow + displacement flow) at the 17 sample times and the ground-truth vertices, root-
aligned (joint 9 of the joint flow onto the ground truth's), times lambda = 10 (--lambda-corr). The paper adds an occupancy loss against the canonical occupancy; it is
left out here, see README.md ("Why no occupancy loss"). Adam, learning rate cosine from --lr to
--lr-min over the run (progress = larger of epoch fraction and time-budget fraction), early stopping on
the validation error; the best validation weights are exported.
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
from model import NUM_JOINTS, QUERY_FEATURES, T_FRAMES, ShapeFlowNet, parameter_count  # noqa: E402

ONNX_NAME = "shape_flow.onnx"
INPUTS = ("query", "posed", "normals", "joints", "side")


def load_dataset(path: str) -> dict:
    with open(os.path.join(path, "meta.json")) as f:
        meta = json.load(f)
    n, t, s = int(meta["count"]), int(meta["T"]), int(meta["S"])
    if t != T_FRAMES or int(meta["Q"]) != QUERY_FEATURES:
        raise SystemExit(f"{path}: T={t}, Q={meta['Q']}; this network needs T={T_FRAMES}, Q={QUERY_FEATURES}")
    shapes = {"query": (n, s, QUERY_FEATURES), "posed": (n, t, s, 3), "normals": (n, t, s, 3),
              "truth": (n, t, s, 3), "joints": (n, t, NUM_JOINTS, 3), "side": (n,),
              "truth_joints": (n, t, NUM_JOINTS, 3)}
    out = {"meta": meta}
    for name, shape in shapes.items():
        arr = np.fromfile(os.path.join(path, f"{name}.f32"), dtype="<f4")
        if arr.size != int(np.prod(shape)):
            raise SystemExit(f"{path}/{name}.f32: {arr.size} floats, {shape} expected")
        if not np.isfinite(arr).all():
            raise SystemExit(f"{path}/{name}.f32 holds non-finite values")
        out[name] = torch.from_numpy(arr.reshape(shape))
    return out


def subset(d: dict, idx) -> dict:
    return {k: (v[idx] if torch.is_tensor(v) else v) for k, v in d.items()}


def count(d: dict) -> int:
    return d["posed"].shape[0]


def run(model: ShapeFlowNet, b: dict) -> torch.Tensor:
    """Coefficients [B, S, 39] for a batch whose windows each carry their own S query points."""
    return model(b["query"], b["posed"], b["normals"], b["joints"], b["side"])


ROOT_JOINT = 9  # middle MCP: positions are compared root-aligned, as `fhf eval` does


def corr_mm(model: ShapeFlowNet, coeffs: torch.Tensor, b: dict) -> torch.Tensor:
    """Per (window, sample, query) root-aligned L2 error in mm of the final positions: the prediction
    is shifted so that the joint flow's root joint sits on the ground truth's (the camera-depth error
    of a monocular estimate belongs to the joint flow, whose loss has an absolute term)."""
    base = b["posed"] if model.pose_flow else 0.0
    shift = (b["truth_joints"][:, :, ROOT_JOINT] - b["joints"][:, :, ROOT_JOINT])[:, :, None, :]  # [B, T, 1, 3]
    return 1000.0 * (base + model.displacements(coeffs) + shift - b["truth"]).norm(dim=-1)


@torch.no_grad()
def evaluate(model: ShapeFlowNet, d: dict, batch: int = 64) -> dict:
    model.eval()
    net, pose = 0.0, 0.0
    n = 0
    for s in range(0, count(d), batch):
        b = subset(d, slice(s, s + batch))
        e = corr_mm(model, run(model, b), b)
        net += e.sum().item()
        shift = (b["truth_joints"][:, :, ROOT_JOINT] - b["joints"][:, :, ROOT_JOINT])[:, :, None, :]
        pose += (1000.0 * (b["posed"] + shift - b["truth"]).norm(dim=-1)).sum().item()
        n += e.numel()
    return {"net_corr_mm": net / max(n, 1), "pose_flow_corr_mm": pose / max(n, 1)}


def export_onnx(model: ShapeFlowNet, path: str, sample: dict) -> dict:
    import onnx
    import onnxruntime as ort

    model.eval()
    args = (sample["query"][0], sample["posed"][:1], sample["normals"][:1], sample["joints"][:1], sample["side"][:1])
    # exported in its channels-last form (ShapeFlowNet.forward_channels_last: the same function in the layout
    # tract runs fastest; the checks below compare the file with the frame-major forward), its parameters
    # kept as named initializers (no constant folding: tract and onnxruntime fold the weight transposes at
    # load), so that relayout.py can read them back by name
    model.forward = model.forward_channels_last
    try:
        torch.onnx.export(
            model, args, path, dynamo=False, opset_version=17, do_constant_folding=False,
            input_names=list(INPUTS), output_names=["coeffs"],
            dynamic_axes={"query": {0: "vertices"}, "posed": {0: "batch", 2: "vertices"},
                          "normals": {0: "batch", 2: "vertices"}, "joints": {0: "batch"}, "side": {0: "batch"},
                          "coeffs": {0: "batch", 1: "vertices"}},
        )
    finally:
        del model.forward
    graph = onnx.load(path)
    dims = graph.graph.output[0].type.tensor_type.shape.dim
    dims[2].ClearField("dim_param")
    dims[2].dim_value = model.per_point
    onnx.checker.check_model(graph, full_check=True)
    onnx.save(graph, path)
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    checks = []
    for i in range(min(3, count(sample))):
        feed = {"query": sample["query"][i].numpy(), "posed": sample["posed"][i:i + 1].numpy(),
                "normals": sample["normals"][i:i + 1].numpy(), "joints": sample["joints"][i:i + 1].numpy(),
                "side": sample["side"][i:i + 1].numpy()}
        with torch.no_grad():
            ref = model(*(torch.from_numpy(feed[k]) for k in INPUTS)).numpy()
        got = sess.run(["coeffs"], feed)[0]
        checks.append({"window": i, "max_abs_diff": float(np.abs(got - ref).max())})
    # the file is the channels-last form and the reference the frame-major forward: one function, or no file
    worst = max(c["max_abs_diff"] for c in checks)
    if worst > 1e-4:
        raise RuntimeError(f"{path}: the exported network differs from the model by {worst:g}")
    tract_info = tract_check(path, sample, sess)
    return {"file": os.path.basename(path), "bytes": os.path.getsize(path), "opset": 17,
            "op_types": sorted({n.op_type for n in graph.graph.node}), "node_count": len(graph.graph.node),
            "onnxruntime_vs_torch_max_abs_diff": max(c["max_abs_diff"] for c in checks), "checks": checks,
            "tract": tract_info}


def tract_check(path: str, sample: dict, sess) -> dict:
    try:
        import tract
    except ImportError:
        return {"checked": False, "why": "python package tract not installed"}
    out = {"checked": True, "version": tract.version()}
    try:
        feed = [sample["query"][0].numpy(), sample["posed"][:1].numpy(), sample["normals"][:1].numpy(),
                sample["joints"][:1].numpy(), sample["side"][:1].numpy()]
        ref = sess.run(["coeffs"], dict(zip(INPUTS, feed)))[0]
        # with concrete input facts, as the crate loads it (shape_flow::network): tract 0.23's declutter fails on
        # this graph with a symbolic vertex count (the split of a MatMul over a concatenated input)
        model = tract.onnx().load(path)
        for i, a in enumerate(feed):
            model.set_input_fact(i, ",".join(map(str, a.shape)) + ",f32")
        got = model.into_model().into_runnable().run(feed)[0].to_numpy()
        out["max_abs_diff_vs_onnxruntime"] = float(np.abs(got - ref).max())
        out["ok"] = out["max_abs_diff_vs_onnxruntime"] < 1e-5
    except Exception as e:  # a finding, not a crash of the training run
        out["ok"] = False
        out["error"] = repr(e)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--val", help="validation dataset directory; default: a held-out split of --data")
    ap.add_argument("--val-fraction", type=float, default=0.05)
    ap.add_argument("--out", required=True)
    ap.add_argument("--epochs", type=int, default=100)
    ap.add_argument("--max-minutes", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batch", type=int, default=16, help="windows per step (each with its S query points)")
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--lr-min", type=float, default=1e-5)
    ap.add_argument("--lambda-corr", type=float, default=10.0, help="weight of the correspondence loss (the paper's lambda)")
    ap.add_argument("--patience", type=int, default=8)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--hidden", type=int, default=128, help="width of the query and temporal encoders (the paper: 128)")
    ap.add_argument("--no-pose-flow", action="store_true", help="ablation: predict whole trajectories, no pose flow")
    ap.add_argument("--amp", choices=("auto", "bf16", "off"), default="auto",
                    help="bfloat16 autocast for training steps (auto: on where the CPU has AVX512-BF16/AMX, "
                         "2x faster there and many times slower where emulated; validation and export stay float32)")
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    a.amp = amp.resolve(a.amp)

    t_start = time.time()
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    train = load_dataset(a.data)
    if a.val:
        val = load_dataset(a.val)
    else:
        perm = torch.from_numpy(rng.permutation(count(train)))
        nv = max(1, int(round(a.val_fraction * count(train))))
        val, train = subset(train, perm[:nv]), subset(train, perm[nv:])
    if a.smoke:
        train, val = subset(train, slice(0, 32)), subset(val, slice(0, 8))
        a.epochs, a.batch, a.max_minutes = 1, 4, 0.5
    n_train, n_val = count(train), count(val)
    print(f"[shape_flow] train {n_train} windows, val {n_val} windows", flush=True)
    model = ShapeFlowNet(hidden=a.hidden, pose_flow=not a.no_pose_flow)
    params = parameter_count(model)
    print(f"[shape_flow] {params} parameters", flush=True)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    total_steps = max(1, a.epochs * math.ceil(n_train / a.batch))
    budget_s = a.max_minutes * 60.0
    base = evaluate(model, val)
    print(f"[shape_flow] pose flow alone: val L1-Corr {base['pose_flow_corr_mm']:.2f} mm", flush=True)
    history, best, step, stop = [], {"val": float("inf"), "epoch": -1, "state": None}, 0, "epochs"
    t_train = time.time()
    for epoch in range(a.epochs):
        model.train()
        perm = torch.from_numpy(rng.permutation(n_train))
        tot, seen = 0.0, 0
        for s in range(0, n_train, a.batch):
            idx = perm[s:s + a.batch]
            b = subset(train, idx)
            progress = max(step / total_steps, (time.time() - t_train) / budget_s)
            lr = a.lr_min + 0.5 * (a.lr - a.lr_min) * (1 + math.cos(math.pi * min(progress, 1.0)))
            for g in opt.param_groups:
                g["lr"] = lr
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=a.amp == "bf16"):
                coeffs = run(model, b)
            e = corr_mm(model, coeffs.float(), b)
            loss = a.lambda_corr * e.mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            tot += e.mean().item() * len(idx)
            seen += len(idx)
            if (a.smoke and step >= 3) or time.time() - t_train >= budget_s:
                break
            if step % 200 == 0:
                print(f"[shape_flow]   step {step} train L1-Corr {tot / seen:.3f} mm lr {lr:.2e} [{time.time() - t_start:.0f} s]", flush=True)
        ev = evaluate(model, val)
        rec = {"epoch": epoch + 1, "lr": lr, "train_corr_mm": tot / max(seen, 1), "val_corr_mm": ev["net_corr_mm"],
               "elapsed_s": time.time() - t_start, "steps": step}
        history.append(rec)
        improved = ev["net_corr_mm"] < best["val"] - 1e-4
        if improved:
            best = {"val": ev["net_corr_mm"], "epoch": epoch + 1, "state": {k: v.detach().clone() for k, v in model.state_dict().items()}}
        print(f"[shape_flow] epoch {epoch + 1} train {rec['train_corr_mm']:.3f} val {ev['net_corr_mm']:.3f} mm"
              f"{' *' if improved else ''} [{rec['elapsed_s']:.0f} s]", flush=True)
        if a.smoke:
            stop = "smoke"
            break
        if epoch + 1 - best["epoch"] >= a.patience:
            stop = f"early stop ({a.patience} epochs without improvement)"
            break
        if time.time() - t_train >= budget_s:
            stop = f"time budget ({a.max_minutes} min)"
            break
    train_s = time.time() - t_train
    if best["state"] is not None:
        model.load_state_dict(best["state"])
    final = evaluate(model, val)
    os.makedirs(a.out, exist_ok=True)
    onnx_info = export_onnx(model, os.path.join(a.out, ONNX_NAME), val)
    metrics = {
        "model": "ShapeFlowNet (models/shape_flow/model.py)", "smoke": a.smoke, "seed": a.seed,
        "parameters": params, "train_windows": n_train, "val_windows": n_val,
        "data": {"train": a.data, "val": a.val or f"split {a.val_fraction} of train", "train_meta": train["meta"], "val_meta": val["meta"]},
        "config": vars(a), "model_config": model.config, "epochs_run": len(history), "steps": step,
        "best_epoch": best["epoch"], "stop_reason": stop, "train_seconds": train_s, "wall_seconds": time.time() - t_start,
        "val_l1_corr_mm": {"pose_flow_only": final["pose_flow_corr_mm"], "full": final["net_corr_mm"]},
        "history": history, "onnx": onnx_info,
    }
    with open(os.path.join(a.out, "metrics.json"), "w") as f:
        json.dump(metrics, f, indent=1)
    print(f"[shape_flow] val L1-Corr: pose flow {final['pose_flow_corr_mm']:.2f} mm -> full {final['net_corr_mm']:.2f} mm "
          f"(best epoch {best['epoch']}, {stop})")
    print(f"[shape_flow] {onnx_info['file']}: {onnx_info['bytes']} bytes, onnxruntime vs torch {onnx_info['onnxruntime_vs_torch_max_abs_diff']:.2e}, "
          f"tract {onnx_info['tract']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
