"""Linear probes: how much of Ψ's per-frame error do the landmark model's own features predict?

Issue #11's image hints, first question. `fhf hint-probe --out DIR` writes one record per frame
where Ψ found a rendered hand (DIR/probe.json has the layout): Ψ's root-relative joints (joint 9),
its error against the truth, its presence and handedness scores, the landmark model's 14 x 14
feature map sampled at each landmark, and the pooled vector its heads read. This script splits the
records by sequence (every third sequence is the test set, none of its frames seen in fitting),
fits ridge regressions of the error on each set of inputs (the ridge chosen on a validation split of
the fitting sequences, then refitted on all of them) and reports, on the test sequences, the
root-relative MPJPE left after subtracting each probe's predicted error, the share of the error's
variance it explains, and the error left after a 9-frame moving mean of what is left (the part a
temporal smoother such as the flow's fit would not remove by itself). A control row gives each frame
another frame's features: what the ridge gains from capacity alone.

A probe that uses the features and leaves clearly less error than the joints-only probe says the
features carry information about Ψ's error that the joints do not: what a joint flow network given
them (deliverable 3) could use. One that does not is evidence against spending the network's inputs
on them. Linear probes are a lower bound on what a network could extract.

Run: python models/joint_flow/hint_probe.py DIR   (numpy only; any venv with it, e.g. models/.venv-train)
     --smoke: a tiny run's records (CI): checks the layout and that every probe runs.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def load(dir_: Path):
    meta = json.loads((dir_ / "probe.json").read_text())
    width = sum(n for _, n in meta["layout"])
    raw = np.fromfile(dir_ / "probe.f32", dtype="<f4")
    if raw.size != width * meta["records"]:
        sys.exit(f"{dir_}/probe.f32 holds {raw.size} floats, {width} x {meta['records']} records expected")
    raw = raw.reshape(meta["records"], width).astype(np.float64)
    cols, at = {}, 0
    for name, n in meta["layout"]:
        cols[name] = raw[:, at : at + n]
        at += n
    return meta, cols


def moments(train):
    """Per column of `train`: the mean and the standard deviation (1 for a constant column)."""
    mu, sd = train.mean(0), train.std(0)
    sd[sd < 1e-9] = 1.0
    return mu, sd


def standardise(train, *others):
    mu, sd = moments(train)
    return [(x - mu) / sd for x in (train, *others)]


def ridge(x, y, lam):
    """Weights of y ~ [x, 1] with an L2 penalty lam on the x weights (not the intercept)."""
    n, d = x.shape
    xm, ym = x.mean(0), y.mean(0)
    xc, yc = x - xm, y - ym
    if d <= n:
        w = np.linalg.solve(xc.T @ xc + lam * np.eye(d), xc.T @ yc)
    else:  # the dual form: fewer samples than inputs
        w = xc.T @ np.linalg.solve(xc @ xc.T + lam * np.eye(n), yc)
    return w, ym - xm @ w


def mpjpe_mm(err):
    """Root-relative MPJPE (mm) of per-frame errors (n, 63) in metres; joint 9 is the root (zero)."""
    e = err.reshape(len(err), 21, 3)
    return 1e3 * np.linalg.norm(e, axis=2).mean()


def smoothed(err, seq, frame, half=4):
    """Each frame's error averaged with the frames of its sequence within +-half (those Ψ found):
    what is left of it after a temporal smoother, the part a flow fit cannot remove by itself."""
    out = np.empty_like(err)
    for s in np.unique(seq):
        idx = np.flatnonzero(seq == s)
        f = frame[idx]
        for k, i in enumerate(idx):
            near = idx[np.abs(f - f[k]) <= half]
            out[i] = err[near].mean(0)
    return out


def fit_probe(xtr, ytr, xte, groups_tr, lams):
    """A ridge probe with its penalty chosen on the last third of the fitting sequences."""
    seqs = np.unique(groups_tr)
    val = np.isin(groups_tr, seqs[len(seqs) * 2 // 3 :])
    best = (None, lams[0])
    a, b = standardise(xtr[~val], xtr[val]) if len(lams) > 1 else (None, None)
    for lam in lams if len(lams) > 1 else []:
        w, c = ridge(a, ytr[~val], lam * len(a))
        score = mpjpe_mm(ytr[val] - (b @ w + c))
        if best[0] is None or score < best[0]:
            best = (score, lam)
    a, b = standardise(xtr, xte)
    w, c = ridge(a, ytr, best[1] * len(a))
    return b @ w + c, best[1]


def pca(train, test, k):
    a, b = standardise(train, test)
    _, _, vt = np.linalg.svd(a - a.mean(0), full_matrices=False)
    return a @ vt[:k].T, b @ vt[:k].T


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--pooled-k", type=int, default=64, help="principal components of the pooled vector kept (64)")
    ap.add_argument("--train-sequences", type=int, default=0, help="fit on the first N fitting sequences only (a learning curve; 0: all)")
    ap.add_argument("--local-k", type=int, default=8, help="principal components of each joint's feature vector kept (8)")
    args = ap.parse_args()
    meta, c = load(args.dir)
    seq = c["sequence"][:, 0].astype(int)
    frame = c["frame"][:, 0].astype(int)
    test = seq % 3 == 2
    if args.smoke:
        test = seq >= 0
        test[: len(test) // 2] = False
    if args.train_sequences:
        fitting = np.unique(seq[~test])[: args.train_sequences]
        keep = test | np.isin(seq, fitting)
        c = {name: v[keep] for name, v in c.items()}
        seq, frame, test = seq[keep], frame[keep], test[keep]
    y = c["error_rel_m"]
    scores = np.hstack([c["presence"], c["handedness_score"]])
    # the joints as the network sees them, and as the landmark model gave them in its crop's frame
    joints = np.hstack([c["joints_rel_m"], c["landmarks_crop_px"], c["world_crop_m"], scores])
    fc = meta["feature_shape"][0]
    local = c["feature_at_joint"]  # (n, 21 * C)
    pooled = c["pooled"]
    lams = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0] if not args.smoke else [1e-1]
    k = args.pooled_k if not args.smoke else 4
    ytr, yte, gtr = y[~test], y[test], seq[~test]

    rows = []
    ste, fte = seq[test], frame[test]

    def row(name, left, lam):
        rows.append((name, mpjpe_mm(left), 1 - (left**2).sum() / (yte**2).sum(), mpjpe_mm(smoothed(left, ste, fte)), lam))

    row("raw Ψ (no correction)", yte, "-")
    row("mean error per joint (a constant)", yte - ytr.mean(0), "-")

    def probe(name, x):
        pred, lam = fit_probe(x[~test], ytr, x[test], gtr, lams)
        row(name, yte - pred, f"{lam:g}")

    probe("joints (camera and crop frames) + presence, handedness scores", joints)
    ptr, pte = pca(pooled[~test], pooled[test], k)
    pool_k = np.zeros((len(y), k))
    pool_k[~test], pool_k[test] = ptr, pte
    probe(f"+ pooled vector ({pooled.shape[1]}, first {k} principal components)", np.hstack([joints, pool_k]))
    # pixel-aligned: each joint's own feature vector, compressed the same way for all joints
    ltr = local[~test].reshape(-1, fc)
    lte = local[test].reshape(-1, fc)
    kl = min(args.local_k if not args.smoke else 2, fc)
    a, b = pca(ltr, lte, kl)
    loc = np.zeros((len(y), 21 * kl))
    loc[~test], loc[test] = a.reshape(-1, 21 * kl), b.reshape(-1, 21 * kl)
    probe(f"+ feature map at each joint ({fc} ch, first {kl} principal components per joint)", np.hstack([joints, loc]))
    probe("+ both", np.hstack([joints, pool_k, loc]))
    # control: the same inputs, each frame given another frame's features (the test set's among its
    # own): any gain left is the ridge's extra capacity, not information about this frame's error
    perm = np.arange(len(y))
    rng = np.random.default_rng(0)
    for part in (~test, test):
        idx = np.flatnonzero(part)
        perm[idx] = rng.permutation(idx)
    probe("control: + both, each frame given another frame's features", np.hstack([joints, pool_k[perm], loc[perm]]))

    n_te = int(test.sum())
    print(
        f"{meta['records']} frames where Ψ ({meta['model']} models, tracking) found the hand, of {meta['rendered_frames']} rendered "
        f"({meta['sequences']} sequences of {meta['frames_per_sequence']}); test: {n_te} frames of {len(np.unique(seq[test]))} held-out "
        f"sequences; feature map {meta['feature_output']} {meta['feature_shape']}, pooled {meta['pooled_output']} ({meta['pooled']})"
    )
    print()
    print("| probe of Ψ's error (ridge, held-out sequences) | root-rel. MPJPE left (mm) | error variance explained | left after a 9-frame mean (mm) | ridge λ |")
    print("|---|---:|---:|---:|---:|")
    for name, mm, r2, sm, lam in rows:
        print(f"| {name} | {mm:.2f} | {100 * r2:.1f} % | {sm:.2f} | {lam} |")
    if not np.isfinite([r[1] for r in rows]).all():
        sys.exit("a probe gave a non-finite error")


if __name__ == "__main__":
    main()
