"""The joint flow network with and without image hints, trained on Ψ's own errors (issue #11, deliverable 3).

`fhf hint-probe --windows HOP --out DIR` renders synthetic sequences, runs Ψ itself (palm and landmark
models in tract) on every frame and writes, besides the probe records (DIR/probe.f32: per frame where
Ψ found the hand, its scores, the landmark model's 14 x 14 feature map sampled at each landmark and
the pooled vector its heads read), joint flow training windows of Ψ's observations (DIR/windows: the
`fhf dataset` format, and index.f32 with each window's sequence and first frame).

This script fine-tunes the shipped network (`joint_flow.onnx`, its weights read back into
`model.JointFlowNet`) on those windows in arms that differ only in what the network is given:

- `shipped`: the network as it ships (no training here);
- `joints`: fine-tuned on the windows, joints only (what the network sees today);
- `hints`: the same, plus per frame and joint a hint vector: the first `--local-k` principal
  components of the joint's feature vector, the first `--pooled-k` of the pooled vector, and the
  presence and handedness scores (standardised on the fitting sequences), through a zero-initialised
  linear layer added to the joint embedding (so the arm starts as `joints` does);
- `control`: `hints` with each frame given another frame's hint vector (within the fitting and the
  test frames apart): what the extra layer gains from capacity alone.

Same data, seed, schedule and epoch choice for all arms. Sequences are split as the probe splits
them: every third sequence is the test set (its identities, looks and backgrounds unseen); the last
third of the other sequences chooses the epoch. The table is the test windows' root-relative and
absolute MPJPE (absolute with the WLS fit's translation, as the crate keeps it) on the frames Ψ found
and on all 17 frames, for the WLS fit (LPF) and each arm.

Run:  models/.venv-train/bin/python models/joint_flow/hint_train.py data/hint_windows_0 data/hint_windows_1
      --smoke: two epochs on whatever the directories hold (CI), checks that every arm runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hint_probe import load as load_records, moments  # noqa: E402
from model import NUM_JOINTS, JointFlowNet, frame_positions  # noqa: E402
from train import errors_mm, load_dataset, subset, window_errors, window_loss  # noqa: E402
from onnx_weights import load_shipped, onnx_widths  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SEED_ORIGIN = 2_000_000  # fhf hint-probe's first seed: global sequence ids count from it


def check_against_onnx(model: JointFlowNet, path: str, d: dict) -> float:
    import onnxruntime as ort

    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    b = {k: d[k][:8].numpy() for k in ("joints", "weights", "init")}
    want = sess.run(None, b)[0]
    with torch.no_grad():
        got = model(d["joints"][:8], d["weights"][:8], d["init"][:8]).numpy()
    return float(np.abs(want - got).max())


def load(dirs: list[str]):
    """Windows (train.load_dataset's dict), global sequence id and first frame per window, and the
    probe records of every directory with their global sequence ids."""
    parts, recs = [], []
    for d in dirs:
        w = load_dataset(os.path.join(d, "windows"), 6)
        idx = np.fromfile(os.path.join(d, "windows", "index.f32"), dtype="<f4").reshape(-1, 2).astype(int)
        off = int(w["meta"]["seed_base"]) - SEED_ORIGIN
        w["seq"], w["start"] = idx[:, 0] + off, idx[:, 1]
        w["stride"] = int(w["meta"]["stride"])
        meta, cols = load_records(Path(d))
        cols["gseq"] = cols["sequence"][:, 0].astype(int) + int(meta.get("first_seed", SEED_ORIGIN)) - SEED_ORIGIN
        parts.append(w)
        recs.append((meta, cols))
    win = {k: torch.cat([p[k] for p in parts]) for k in ("joints", "weights", "init", "truth")}
    win["seq"] = np.concatenate([p["seq"] for p in parts])
    win["start"] = np.concatenate([p["start"] for p in parts])
    strides = {p["stride"] for p in parts}
    if len(strides) != 1:
        raise SystemExit(f"the directories' windows have strides {sorted(strides)}")
    win["stride"] = strides.pop()
    cols = {k: np.concatenate([c[k] for _, c in recs]) for k in recs[0][1]}
    return win, cols, recs[0][0]


def pca_fit(x: np.ndarray, k: int):
    """The projection of rows onto the first `k` principal components of `x` (standardised as
    hint_probe.py's `pca`), each component scaled to unit variance on `x`."""
    mu, sd = moments(x)
    z = (x - mu) / sd
    _, s, vt = np.linalg.svd(z - z.mean(0), full_matrices=False)
    comp = vt[:k]
    scale = s[:k] / np.sqrt(len(z))  # each component's standard deviation on the fitting frames
    return lambda y: (((y - mu) / sd) @ comp.T) / np.maximum(scale, 1e-9)


def hint_vectors(cols: dict, meta: dict, fit_rows: np.ndarray, local_k: int, pooled_k: int) -> np.ndarray:
    """Per record [21, local_k + pooled_k + 2]: the joint's feature PCA, the pooled PCA, the scores;
    every projection fitted on the `fit_rows` records only."""
    fc = meta["feature_shape"][0]
    local = cols["feature_at_joint"].reshape(-1, NUM_JOINTS, fc)
    lp = pca_fit(local[fit_rows].reshape(-1, fc), local_k)
    pp = pca_fit(cols["pooled"][fit_rows], pooled_k)
    scores = np.hstack([cols["presence"], cols["handedness_score"]])
    mu, sd = scores[fit_rows].mean(0), scores[fit_rows].std(0) + 1e-6
    n = len(local)
    out = np.empty((n, NUM_JOINTS, local_k + pooled_k + 2), dtype=np.float32)
    out[:, :, :local_k] = lp(local.reshape(-1, fc)).reshape(n, NUM_JOINTS, local_k)
    out[:, :, local_k:local_k + pooled_k] = pp(cols["pooled"])[:, None, :]
    out[:, :, local_k + pooled_k:] = ((scores - mu) / sd)[:, None, :]
    return out


def window_hints(win: dict, cols: dict, vec: np.ndarray) -> torch.Tensor:
    """[N, 17, 21, H]: each window sample's record's hint vector (zero where Ψ did not find the hand)."""
    row = {(int(s), int(f)): i for i, (s, f) in enumerate(zip(cols["gseq"], cols["frame"][:, 0].astype(int)))}
    n, t = win["weights"].shape
    out = np.zeros((n, t, NUM_JOINTS, vec.shape[2]), dtype=np.float32)
    for i in range(n):
        for k in range(t):
            r = row.get((int(win["seq"][i]), int(win["start"][i]) + k * win["stride"]))
            if r is not None and win["weights"][i, k] > 0:
                out[i, k] = vec[r]
    return torch.from_numpy(out)


@torch.no_grad()
def scores(model: JointFlowNet | None, d: dict, hints: torch.Tensor | None) -> dict:
    """MPJPE (mm) of a model (None: the WLS fit) on windows `d`: root-relative and absolute (the
    fit's translation kept), on the frames Ψ found and on all frames; and the window loss."""
    if model is None:
        rel, ab = errors_mm(frame_positions(d["init"]), d["truth"])
        init_rel = rel
    else:
        model.eval()
        rel, ab, init_rel = window_errors(model, model(d["joints"], d["weights"], d["init"], hints), d)
    seen = (d["weights"] > 0).unsqueeze(-1).expand_as(rel)
    num, den = window_loss(rel, ab, init_rel, 1.0, 1.0, "inverse")
    return {"rel_seen": rel[seen].mean().item(), "abs_seen": ab[seen].mean().item(), "rel_all": rel.mean().item(),
            "abs_all": ab.mean().item(), "loss": (num / den).item()}


def raw_seen(d: dict) -> float:
    rel, _ = errors_mm(d["joints"], d["truth"])
    seen = (d["weights"] > 0).unsqueeze(-1).expand_as(rel)
    return rel[seen].mean().item()


def finetune(arm: str, base: str, config: dict, tr: dict, va: dict, h_tr, h_va, a) -> tuple[JointFlowNet, dict]:
    torch.manual_seed(a.seed)
    model = load_shipped(base, **config)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=a.epochs, eta_min=a.lr * 0.01)
    n = tr["joints"].shape[0]
    best = (scores(model, va, h_va)["loss"], 0, {k: v.clone() for k, v in model.state_dict().items()})
    log = []
    for ep in range(1, a.epochs + 1):
        model.train()
        perm = torch.randperm(n)
        t0 = time.time()
        for s in range(0, n, a.batch):
            i = perm[s:s + a.batch]
            b = {k: tr[k][i] for k in ("joints", "weights", "init", "truth")}
            out = model(b["joints"], b["weights"], b["init"], h_tr[i] if h_tr is not None else None)
            rel, ab, init_rel = window_errors(model, out, b)
            num, den = window_loss(rel, ab, init_rel, 1.0, 1.0, "inverse")
            opt.zero_grad()
            (num / den).backward()
            opt.step()
        sched.step()
        v = scores(model, va, h_va)
        log.append({"epoch": ep, "val": v, "seconds": time.time() - t0})
        print(f"[{arm}] epoch {ep}: validation loss {v['loss']:.3f}, root-rel. {v['rel_seen']:.2f} mm on Ψ's frames", flush=True)
        if v["loss"] < best[0]:
            best = (v["loss"], ep, {k: t.clone() for k, t in model.state_dict().items()})
    model.load_state_dict(best[2])
    return model, {"best_epoch": best[1], "log": log}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--base", default=os.path.join(HERE, "joint_flow.onnx"), help="the network fine-tuned (joint_flow.onnx)")
    ap.add_argument("--epochs", type=int, default=25)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--local-k", type=int, default=8)
    ap.add_argument("--pooled-k", type=int, default=16)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--arms", default="joints,hints,control")
    ap.add_argument("--out", help="write the results as JSON here")
    ap.add_argument("--export", help="export the arms without hints to this folder (ARM.onnx), for the crate's evaluations")
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    torch.set_num_threads(a.threads)
    if a.smoke:
        a.epochs, a.local_k, a.pooled_k = 2, 2, 2
    win, cols, meta = load(a.dirs)
    seqs = np.unique(win["seq"])
    test = win["seq"] % 3 == 2
    fitting = np.unique(win["seq"][~test])
    val = np.isin(win["seq"], fitting[len(fitting) * 2 // 3:]) & ~test
    train = ~test & ~val
    if a.smoke:  # a tiny run: every split non-empty
        k = np.arange(len(seqs))
        test, val = np.isin(win["seq"], seqs[k % 3 == 2]), np.isin(win["seq"], seqs[k % 3 == 1])
        if not test.any() or not val.any():
            test = np.arange(len(win["seq"])) % 3 == 2
            val = np.arange(len(win["seq"])) % 3 == 1
        train = ~test & ~val
    config = {"residual_input": True, "convs_per_block": 1, **onnx_widths(a.base)}
    shipped = load_shipped(a.base, **config)
    dev = check_against_onnx(shipped, a.base, win)
    if dev > 1e-4:
        raise SystemExit(f"the weights read back from {a.base} differ from onnxruntime by {dev:g}")
    # the projections are fitted on the fitting sequences' records (a smoke run's splits are by window: all of them)
    rec_test = cols["gseq"] % 3 == 2 if not a.smoke else np.zeros(len(cols["gseq"]), dtype=bool)
    fit_rows = ~rec_test
    vec = hint_vectors(cols, meta, fit_rows, a.local_k, a.pooled_k)
    # the control: each record another's hint vector (fitting records among themselves, test among theirs)
    rng = np.random.default_rng(a.seed)
    perm = np.arange(len(vec))
    for part in (fit_rows, rec_test):
        idx = np.flatnonzero(part)
        perm[idx] = rng.permutation(idx)
    hints = {"hints": window_hints(win, cols, vec), "control": window_hints(win, cols, vec[perm])}
    idx = {name: torch.from_numpy(np.flatnonzero(m)) for name, m in (("train", train), ("val", val), ("test", test))}
    tr, va, te = (subset(win, idx[name]) for name in ("train", "val", "test"))  # train.py's (numpy columns pass as they are)
    results = {"windows": {k: int(v.numel()) for k, v in idx.items()}, "sequences": int(len(seqs)),
               "onnx_readback_max_abs": dev, "config": vars(a), "arms": {}}
    results["arms"]["raw Ψ"] = {"rel_seen": raw_seen(te)}
    results["arms"]["LPF (WLS fit)"] = scores(None, te, None)
    results["arms"]["shipped"] = scores(shipped, te, None)
    for arm in a.arms.split(","):
        h = hints.get(arm)
        cfg = dict(config, hints=h.shape[-1] if h is not None else 0)
        t0 = time.time()
        model, info = finetune(arm, a.base, cfg, tr, va, h[idx["train"]] if h is not None else None,
                               h[idx["val"]] if h is not None else None, a)
        s = scores(model, te, h[idx["test"]] if h is not None else None)
        s.update(best_epoch=info["best_epoch"], seconds=time.time() - t0)
        results["arms"][arm] = s
        results.setdefault("logs", {})[arm] = info["log"]
        if a.export and h is None:
            from train import export_onnx

            os.makedirs(a.export, exist_ok=True)
            s["onnx"] = export_onnx(model, os.path.join(a.export, f"{arm}.onnx"), te)
    print()
    print(f"{len(seqs)} sequences ({meta['model']} models; Ψ on rendered frames), windows train / val / test "
          f"{idx['train'].numel()} / {idx['val'].numel()} / {idx['test'].numel()}; hints: {a.local_k} local + {a.pooled_k} pooled "
          f"components + 2 scores; {a.epochs} epochs, lr {a.lr:g}, seed {a.seed}")
    print()
    print("| test windows | root-rel. on Ψ's frames (mm) | abs. on Ψ's frames (mm) | root-rel. all frames (mm) | abs. all frames (mm) | rel. / LPF | best epoch |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    lpf = results["arms"]["LPF (WLS fit)"]["rel_seen"]
    for name, s in results["arms"].items():
        cells = [f"{s[k]:.2f}" if k in s else "" for k in ("rel_seen", "abs_seen", "rel_all", "abs_all")]
        print(f"| {name} | {' | '.join(cells)} | {s['rel_seen'] / lpf:.3f}× | {s.get('best_epoch', '')} |")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(results, f, indent=1)
    bad = [n for n, s in results["arms"].items() if not np.isfinite(list(v for v in s.values() if isinstance(v, float))).all()]
    if bad:
        raise SystemExit(f"non-finite results for {bad}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
