"""ShapeFlowNet: the Fourier shape flow network (our re-implementation of the paper's design).

Per query point (a template vertex) and window of T = 17 samples at tau = k / 16, the network predicts
39 Fourier coefficients of a displacement flow that is added to the pose flow (the LBS-skinned
template driven by the frozen joint flow). Layout per point x[13], y[13], z[13], each
[a0, a1..aN, b1..bN] of f(tau) = a0 + sum_n a_n cos(n pi (tau - 1/2)) + b_n sin(n pi (tau - 1/2))
(crate/src/fourier.rs). Everything is in the right-hand frame (Rust mirrors left hands in x first).

    inputs  query   [V, 23]          canonical position (m) + dense skinning weights over the 20 bones
            posed   [B, 17, V, 3]    pose-flowed vertex positions (m, camera frame)
            normals [B, 17, V, 3]    their unit normals
            joints  [B, 17, 21, 3]   joint flow at the 17 sample times
            side    [B]              1 = left hand (mirrored), 0 = right
    output  coeffs  [B, V, 39]       displacement coefficients (m)

Per frame t the query descriptor is the paper's [p, Phi_pose(p, t), pixel-aligned feature, w(p)], with
the pixel-aligned feature replaced by a pose code (no image encoder here, as in the shipped joint flow
network "without image features"): an MLP of the window's root-relative joints at t. Descriptor:
[10 p, w(p), 10 (Phi_pose - c), 10 (Phi_pose - wrist_t), normal, side one-hot, pose code(64)] with
c = mean wrist position over the window (so positions are in decimetres, window-centred).
Query encoder: 2 fully-connected layers of H = 128 + ReLU (the paper). Temporal encoder (the paper's
table): Conv1d H->H (k 3, stride 2) -> H (k 3, stride 2) -> 39 (k 3), 17 -> 8 -> 3 -> 1 steps,
ReLU between. H (`hidden`) is 128 by default; a narrower one is issue #14's lever for speed. The last layer starts at zero: an untrained network adds no displacement.
"""

from __future__ import annotations


import os
import sys

import torch
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from fourier_basis import fourier_basis  # noqa: E402  (models/fourier_basis.py, shared by both networks)

T_FRAMES = 17
NUM_JOINTS = 21
NUM_BONES = 20
QUERY_FEATURES = 3 + NUM_BONES
SCALE = 10.0  # metres -> decimetres inside the network


class ShapeFlowNet(nn.Module):
    def __init__(self, harmonics: int = 6, frames: int = T_FRAMES, hidden: int = 128, pose_code: int = 64,
                 pose_flow: bool = True):
        super().__init__()
        if frames != T_FRAMES:
            raise ValueError("the temporal encoder is laid out for T = 17 (17 -> 8 -> 3 -> 1)")
        self.config = {"harmonics": harmonics, "frames": frames, "hidden": hidden, "pose_code": pose_code,
                       "pose_flow": pose_flow}
        self.pose_flow = pose_flow
        self.per_coord = 2 * harmonics + 1
        self.per_point = 3 * self.per_coord
        taus = torch.arange(frames, dtype=torch.float64) / (frames - 1)
        self.register_buffer("basis", fourier_basis(taus, harmonics), persistent=False)  # [T, 2N+1]
        self.pose = nn.Sequential(nn.Linear(3 * NUM_JOINTS, 128), nn.ReLU(), nn.Linear(128, pose_code), nn.ReLU())
        # the first query-encoder layer on the concatenated descriptor, split by input so that the
        # per-vertex, per-frame and per-window parts are projected apart and summed by broadcasting
        # (the same linear map as Linear(concat), without materialising [B, T, V, 98])
        self.enc_query = nn.Linear(QUERY_FEATURES, hidden)
        self.enc_posed = nn.Linear(9, hidden, bias=False)
        self.enc_side = nn.Linear(2, hidden, bias=False)
        self.enc_code = nn.Linear(pose_code, hidden, bias=False)
        self.encoder = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        # the temporal encoder is as wide as the query encoder (128 in the paper; `--hidden` in train.py)
        self.temporal = nn.Sequential(
            nn.Conv1d(hidden, hidden, 3, stride=2), nn.ReLU(),
            nn.Conv1d(hidden, hidden, 3, stride=2), nn.ReLU(),
            nn.Conv1d(hidden, self.per_point, 3),
        )
        nn.init.zeros_(self.temporal[-1].weight)
        nn.init.zeros_(self.temporal[-1].bias)

    def forward(self, query, posed, normals, joints, side):
        b, t, v, _ = posed.shape
        c = joints[:, :, 0, :].mean(dim=1)  # [B, 3] window centre
        wrist = joints[:, :, 0, :]  # [B, T, 3]
        code = self.pose(((joints - wrist.unsqueeze(2)) * SCALE).reshape(b, t, 3 * NUM_JOINTS))  # [B, T, P]
        # query [V, 23] (shared, as exported) or [B, V, 23] (training: each window its own queries)
        q = torch.cat([query[..., :3] * SCALE, query[..., 3:]], dim=-1)
        q = q[None, None] if q.dim() == 2 else q[:, None]
        pos_c = (posed - c[:, None, None, :]) * SCALE
        pos_w = (posed - wrist[:, :, None, :]) * SCALE
        if not self.pose_flow:
            pos_c, pos_w, normals = pos_c * 0.0, pos_w * 0.0, normals * 0.0
        onehot = torch.stack([side, 1.0 - side], dim=-1)  # [B, 2]: [1, 0] left, [0, 1] right (the paper)
        h = (self.enc_query(q)  # [1 or B, 1, V, H]
             + self.enc_posed(torch.cat([pos_c, pos_w, normals], dim=-1))  # [B, T, V, H]
             + self.enc_code(code)[:, :, None, :]  # [B, T, 1, H]
             + self.enc_side(onehot)[:, None, None, :])  # [B, 1, 1, H]
        h = self.encoder(h)  # [B, T, V, H]
        h = h.permute(0, 2, 3, 1).reshape(b * v, h.shape[-1], t)  # [B V, H, T]
        out = self.temporal(h).reshape(b, v, self.per_point) / SCALE  # metres
        if not self.pose_flow:
            # without pose flow the "displacement" is the whole trajectory: add the window centre to a0
            a0 = torch.zeros(3, self.per_coord, dtype=out.dtype)
            a0[:, 0] = 1.0
            out = out + (c[:, :, None] * a0[None]).reshape(b, 1, self.per_point)
        return out

    def forward_channels_last(self, query, posed, normals, joints, side):
        """forward(), the same function computed channels last in the inputs' own [B, T, V, C] order: the form
        exported to ONNX (train.py's export_onnx), the one tract runs without moving axes or broadcasting over a
        middle axis, which it does element by element (`FHF_PROFILE_FLOW=1 cargo bench --bench flow`):
        - the posed-vertex Linear, enc_posed([10 (p - c), 10 (p - wrist_t), n]) = p 10 (Wc + Ww) + n Wn - 10 c Wc
          - 10 wrist_t Ww, and the per-frame terms (those two and the pose code's) are one MatMul batched over
          the frames: [p, n, 1] [B, T, V, 7] x [10 (Wc + Ww); Wn; per-frame term] [B, T, 7, H];
        - the per-vertex query term (and the side's) is [1, 1, V, H], added over the leading axes;
        - each temporal Conv1d (kernel 3, no padding) is three strided slices along T concatenated on the
          channels times one [3H, H'] matrix.
        The frame-major export (forward, permuted to the Conv1d's [B V, H, T]) made tract move the axes to
        [V, H, T] all through the graph, where each bias and the query term are broadcasts over a middle axis."""
        t = T_FRAMES
        c = joints[:, :, 0, :].mean(dim=1)  # [B, 3]
        wrist = joints[:, :, 0, :]  # [B, T, 3]
        code = self.pose(((joints - wrist.unsqueeze(2)) * SCALE).flatten(2))  # [B, T, P]
        q = torch.cat([query[..., :3] * SCALE, query[..., 3:]], dim=-1)
        q = q[None, None] if q.dim() == 2 else q[:, None]  # [1 or B, 1, V, 23]
        onehot = torch.stack([side, 1.0 - side], dim=-1)  # [B, 2]
        per_vertex = self.enc_query(q) + self.enc_side(onehot)[:, None, None, :]  # [1 or B, 1, V, H]
        per_frame = self.enc_code(code)  # [B, T, H]
        w = self.enc_posed.weight  # [H, 9]: the columns of 10 (p - c), 10 (p - wrist), n
        wc, ww, wn = w[:, 0:3].T, w[:, 3:6].T, w[:, 6:9].T  # [3, H] each
        if not self.pose_flow:
            wc, ww, wn = wc * 0.0, ww * 0.0, wn * 0.0
        per_frame = per_frame - torch.matmul(wrist, ww * SCALE) - torch.matmul(c, wc * SCALE)[:, None, :]
        b = per_frame.shape[0]
        x = torch.cat([posed, normals, torch.ones_like(posed[..., :1])], dim=-1)  # [B, T, V, 7]
        wt = torch.cat([((wc + ww) * SCALE).expand(b, t, 3, -1), wn.expand(b, t, 3, -1), per_frame[:, :, None, :]], dim=2)  # [B, T, 7, H]
        h = self.encoder(torch.matmul(x, wt) + per_vertex)  # [B, T, V, H]
        for layer in self.temporal:
            if isinstance(layer, nn.Conv1d):
                h, t = _conv1d_channels_last(layer, h, t)
            else:
                h = layer(h)
        out = h[:, 0] / SCALE  # [B, V, 39] (T = 1 after the encoder), metres
        if not self.pose_flow:
            a0 = torch.zeros(3, self.per_coord, dtype=out.dtype)
            a0[:, 0] = 1.0
            out = out + (c[:, :, None] * a0[None]).reshape(-1, 1, self.per_point)
        return out

    def displacements(self, coeffs: torch.Tensor) -> torch.Tensor:
        """Displacements at the T sample times, [B, T, V, 3], from coefficients [B, V, 39]."""
        b, v, _ = coeffs.shape
        c = coeffs.reshape(b, v, 3, self.per_coord)
        return torch.einsum("bvdm,tm->btvd", c, self.basis)


def _conv1d_channels_last(conv: nn.Conv1d, x: torch.Tensor, t: int) -> tuple[torch.Tensor, int]:
    """Conv1d (kernel 3, no padding, any stride) over axis 1 (T = t) of x [B, T, V, C], channels last: the
    kernel's three taps as strided slices along T, concatenated on the channels (tap-major), times the weight
    reordered to [3C, C']. Returns it and its T."""
    k, s = conv.kernel_size[0], conv.stride[0]
    assert k == 3 and conv.padding[0] == 0 and conv.dilation[0] == 1 and conv.groups == 1
    t_out = (t - k) // s + 1
    taps = torch.cat([x[:, i:i + s * (t_out - 1) + 1:s] for i in range(k)], dim=-1)  # [B, T', V, 3C]
    w = conv.weight.permute(2, 1, 0).reshape(k * conv.in_channels, conv.out_channels)
    return torch.matmul(taps, w) + conv.bias, t_out


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
