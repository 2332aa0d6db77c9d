"""Stand-in dataset generator for DEVELOPMENT ONLY (never used for the shipped model).

Writes the same format as `fhf dataset --out DIR` (see README.md): random smooth hand-like trajectories
(a crude forward-kinematics hand with curling fingers, a waving, drifting wrist in front of the camera),
estimator-like noise (per-joint jitter, per-frame depth error, scores in [0.85, 1], some missing frames
holding garbage) and the WLS baseline coefficients (ridge 1e-5, as crate/src/flow.rs uses).

    python fake_data.py --out /tmp/fake/train --count 4000 --seed 1
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

T, J = 17, 21


def basis(taus: np.ndarray, n: int) -> np.ndarray:
    z = taus[:, None] - 0.5
    k = np.arange(1, n + 1)[None, :]
    return np.concatenate([np.ones_like(z), np.cos(k * np.pi * z), np.sin(k * np.pi * z)], axis=1)


def fit_wls(samples: np.ndarray, weights: np.ndarray, n: int, ridge: float) -> np.ndarray:
    """samples [T, J, 3], weights [T] -> coeffs [J, 3(2N+1)] (crate/src/fourier.rs fit_wls)."""
    taus = np.arange(T) / (T - 1)
    phi = basis(taus, n)  # [T, M]
    w = np.where(weights > 0, weights, 0.0)
    gram = (phi * w[:, None]).T @ phi
    harm = np.concatenate([[0], np.arange(1, n + 1), np.arange(1, n + 1)])
    gram += np.diag(ridge * w.sum() * (1.0 + harm ** 2) ** 2)
    x = np.where(w[:, None, None] > 0, samples, 0.0).reshape(T, -1)  # [T, J*3]
    rhs = (phi * w[:, None]).T @ x  # [M, J*3]
    c = np.linalg.solve(gram, rhs)  # [M, J*3]
    return c.T.reshape(J, 3 * (2 * n + 1))


def rot(axis: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] about unit axis by angles [...]."""
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    a = ang[..., None, None]
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * (k @ k)


def hand_window(rng: np.random.Generator) -> np.ndarray:
    """Ground-truth joints [T, J, 3] of one window (1.6 s at 30 fps, stride-3 frames)."""
    t = rng.uniform(0, 20) + np.arange(T) * 3 / 30.0
    size = rng.uniform(0.85, 1.15)
    # finger bases in the hand frame (x across the palm, -y towards the fingers), metres
    bases = np.array([[0.025, -0.02, 0], [0.025, -0.09, 0], [0.005, -0.092, 0], [-0.014, -0.088, 0], [-0.03, -0.08, 0]])
    lens = np.array([[0.035, 0.032, 0.03], [0.04, 0.025, 0.022], [0.045, 0.028, 0.024], [0.042, 0.026, 0.022], [0.033, 0.02, 0.02]])
    dirs = np.array([[0.7, -0.7, 0], [0.1, -1, 0], [0, -1, 0], [-0.1, -1, 0], [-0.25, -1, 0]])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    rates = rng.uniform(0.25, 0.6, 5)
    phases = rng.uniform(0, 2 * np.pi, 5)
    out = np.zeros((T, J, 3))
    for f in range(5):
        curl = 0.5 - 0.5 * np.cos(2 * np.pi * rates[f] * t + phases[f])  # [T]
        lateral = np.cross(dirs[f], [0, 0, 1.0])
        lateral /= np.linalg.norm(lateral)
        p = np.repeat(bases[f][None] * size, T, 0)
        d = np.repeat(dirs[f][None], T, 0)
        out[:, 1 + 4 * f] = p  # thumb CMC or finger MCP
        for k in range(3):
            d = np.einsum("tij,tj->ti", rot(lateral, (0.5 if f == 0 else 1.3) * curl), d)
            p = p + d * lens[f, k] * size
            out[:, 2 + 4 * f + k] = p
    # global motion: waving rotation about z and x, drift
    wave = rng.uniform(0.8, 1.6)
    ang_z = 0.35 * np.sin(wave * t) + rng.uniform(-0.5, 0.5)
    ang_x = 0.2 * np.sin(0.6 * t) + rng.uniform(-0.3, 0.3)
    r = rot(np.array([0, 0, 1.0]), ang_z) @ rot(np.array([1.0, 0, 0]), ang_x)
    out = np.einsum("tij,tkj->tki", r, out)
    base = np.array([0.09, 0.07, 0.5]) + rng.normal(0, [0.05, 0.04, 0.08])
    drift = np.stack([0.03 * np.sin(0.7 * t), 0.02 * np.sin(0.9 * t + 1), 0.03 * np.sin(0.5 * t)], 1)
    return out + (base + drift)[:, None, :]


def make(count: int, seed: int, harmonics: int = 6, ridge: float = 1e-5):
    rng = np.random.default_rng(seed)
    truth = np.zeros((count, T, J, 3), np.float32)
    joints = np.zeros_like(truth)
    weights = np.zeros((count, T), np.float32)
    init = np.zeros((count, J, 3 * (2 * harmonics + 1)), np.float32)
    for i in range(count):
        g = hand_window(rng)
        jitter = rng.normal(0, 0.0025, (T, J, 3)) * np.array([1, 1, 1.5])
        depth = rng.normal(0, 0.006, (T, 1, 1)) * np.array([0, 0, 1.0])
        obs = g + jitter + depth
        w = rng.uniform(0.85, 1.0, T)
        if rng.random() < 0.5:  # a gap of 1-5 frames somewhere, plus random drop-outs
            s = rng.integers(0, T)
            w[s:s + rng.integers(1, 6)] = 0.0
        w[rng.random(T) < 0.05] = 0.0
        if (w > 0).sum() < 3:
            w[[0, T // 2, T - 1]] = 0.9
        obs[w == 0] = rng.normal(0, 5.0, ((w == 0).sum(), J, 3))  # garbage
        truth[i], joints[i], weights[i] = g, obs, w
        init[i] = fit_wls(obs, w, harmonics, ridge)
    return joints, weights, init, truth


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", required=True)
    ap.add_argument("--count", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--harmonics", type=int, default=6)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    joints, weights, init, truth = make(a.count, a.seed, a.harmonics)
    for name, arr in [("joints", joints), ("weights", weights), ("init", init), ("truth", truth)]:
        arr.astype("<f4").tofile(os.path.join(a.out, f"{name}.f32"))
    meta = {"count": a.count, "T": T, "J": J, "harmonics": a.harmonics, "seed": a.seed, "generator": "fake_data.py (development only)"}
    with open(os.path.join(a.out, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)
    print(f"wrote {a.count} windows to {a.out}")


if __name__ == "__main__":
    main()
