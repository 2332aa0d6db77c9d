"""JointFlowNet: the Fourier joint flow network (our re-implementation of the paper's design).

A window holds T = 17 frames of J = 21 joints (MediaPipe order) at clip times tau = k / 16. Each joint
coordinate follows

    f(tau) = a0 + sum_n a_n cos(n pi (tau - 1/2)) + b_n sin(n pi (tau - 1/2)),  n = 1..N (N = 6)

with coefficients laid out per joint as x[13], y[13], z[13], each [a0, a1..aN, b1..bN] (the layout of
crate/src/fourier.rs). The network refines the weighted-least-squares ("LPF") coefficients `init`:

    inputs  joints  [B, 17, 21, 3]  noisy per-frame joints (m, camera frame); garbage where weight 0
            weights [B, 17]         per-frame confidence in [0, 1]; 0 = frame missing
            init    [B, 21, 39]     WLS baseline coefficients
    output  coeffs  [B, 21, 39]     refined coefficients (m), init + a learned residual

Pipeline (everything inside the exported graph):
  1. normalise: centre c = weighted mean of joint 0 over the window; joints and the a0 terms of init are
     shifted by -c and everything is scaled by 10 (decimetres). Frames with weight 0 are zeroed (Where),
     so whatever they hold, even NaN, cannot reach the output.
  2. (channel counts for hidden = 128, the default; the network shipped since 2026-12-24 is trained with
     train.py --hidden 64, each 128 here then 64) per frame, node features = [Linear(3->128)(xyz), xyz, weight] (132 ch; with residual_input the
     frame's misfit to the WLS fit, xyz - init(tau_k) in cm, joins xyz: [Linear(6->128), xyz, misfit,
     weight], 138 ch, so the network sees how noisy the window is instead of inferring it), then a Chebyshev graph
     convolution (K = 2) to 128 channels and 3 residual blocks of two Chebyshev convolutions each over
     the 21-joint skeleton. The graph operator is the symmetric-normalised adjacency with self loops,
     D^-1/2 (A + I) D^-1/2 (the authors' code feeds the raw adjacency).
  3. per joint, a temporal encoder: Conv1d 128->96 (stride 2) -> 64 (stride 2) -> 64 (kernel 3, pad 1,
     ReLU) over the 17 frames (17 -> 9 -> 5 -> 5 steps), then mean pooling to one 64-vector.
  4. (with global_context, also the mean of these vectors over the 21 joints, so that every joint sees
     one shared estimate of the whole hand's motion), concatenated with the normalised init
     coefficients (39) and refined by an MLP 103 (167)->256->256->39
     whose output is a residual added to the normalised init (its last layer starts at zero, so an
     untrained network returns init exactly).
  5. undo the normalisation (divide by 10, add c back to the a0 terms).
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
# parent of joint j in the MediaPipe skeleton (joint 0, the wrist, is the root)
PARENTS = [0, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19]
ROOT_JOINT = 9  # middle MCP: the paper's root-relative loss and MPJPE are relative to it
SCALE = 10.0  # metres -> decimetres inside the network
RESIDUAL_SCALE = 10.0  # the per-frame misfit to the fit (--residual-input): decimetres -> centimetres


def normalized_adjacency() -> torch.Tensor:
    """D^-1/2 (A + I) D^-1/2 of the 21-joint skeleton graph (undirected bone edges)."""
    a = torch.eye(NUM_JOINTS, dtype=torch.float64)
    for j, p in enumerate(PARENTS):
        if j != p:
            a[j, p] = 1.0
            a[p, j] = 1.0
    d = a.sum(1).rsqrt()
    return (d[:, None] * a * d[None, :]).to(torch.float32)


class ChebConv(nn.Module):
    """Chebyshev graph convolution with K = 2: y = x W0 + (G x) W1 + b, G a fixed [J, J] operator."""

    def __init__(self, c_in: int, c_out: int, graph: torch.Tensor):
        super().__init__()
        self.register_buffer("graph", graph.clone(), persistent=False)
        self.w0 = nn.Linear(c_in, c_out)
        self.w1 = nn.Linear(c_in, c_out, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # x [..., J, C]
        return self.w0(x) + self.w1(torch.matmul(self.graph, x))


class GraphResBlock(nn.Module):
    """relu(x + conv2(relu(conv1(x)))) with two convolutions, relu(x + conv1(x)) with one."""

    def __init__(self, c: int, graph: torch.Tensor, convs: int = 2):
        super().__init__()
        self.convs = nn.ModuleList([ChebConv(c, c, graph) for _ in range(convs)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x
        for k, conv in enumerate(self.convs):
            h = conv(h) if k == 0 else conv(torch.relu(h))
        return torch.relu(x + h)


def frame_basis(harmonics: int = 6, frames: int = T_FRAMES) -> torch.Tensor:
    """[frames, 2N+1] Fourier basis at a window's frame times τ = 0, 1/(T-1), …, 1."""
    return fourier_basis(torch.arange(frames, dtype=torch.float64) / (frames - 1), harmonics)


def positions_in_basis(coeffs: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
    """Joint positions [B, T, J, 3] of coefficients [B, J, 3(2N+1)] in a [T, 2N+1] basis, with MatMul
    only (the form exported inside the network's graph)."""
    c = coeffs.reshape(-1, NUM_JOINTS, 3, basis.shape[1])
    return torch.matmul(c, basis.to(c.dtype).transpose(0, 1)).permute(0, 3, 1, 2)  # [B, J, 3, T] -> [B, T, J, 3]


def frame_positions(coeffs: torch.Tensor, harmonics: int = 6, frames: int = T_FRAMES) -> torch.Tensor:
    """Joint positions at a window's frame times without a network (e.g. of the WLS fit's coefficients)."""
    return positions_in_basis(coeffs, frame_basis(harmonics, frames))


class JointFlowNet(nn.Module):
    def __init__(self, harmonics: int = 6, frames: int = T_FRAMES, hidden: int = 128, blocks: int = 3,
                 mlp: int = 256, convs_per_block: int = 1, global_context: bool = False, residual_input: bool = False,
                 hints: int = 0):
        super().__init__()
        self.harmonics = harmonics
        self.config = {"harmonics": harmonics, "frames": frames, "hidden": hidden, "blocks": blocks, "mlp": mlp,
                       "convs_per_block": convs_per_block, "global_context": global_context,
                       "residual_input": residual_input, "hints": hints}
        self.global_context = global_context
        self.residual_input = residual_input
        self.frames = frames
        self.per_coord = 2 * harmonics + 1
        self.per_point = 3 * self.per_coord
        self.hidden = hidden
        # [T, 2N+1] basis at the frame times: positions = coeffs @ basis^T
        self.register_buffer("basis", frame_basis(harmonics, frames), persistent=False)
        # mask selecting the a0 entries of a [39] coefficient vector, shaped [3, 2N+1]
        a0 = torch.zeros(3, self.per_coord)
        a0[:, 0] = 1.0
        self.register_buffer("a0_mask", a0, persistent=False)
        self.register_buffer("joint_ones", torch.ones(1, 1, NUM_JOINTS, 1), persistent=False)
        graph = normalized_adjacency()
        extra = 3 if residual_input else 0
        self.embed = nn.Linear(3 + extra, hidden)
        self.graph_in = ChebConv(hidden + 4 + extra, hidden, graph)
        self.blocks = nn.ModuleList([GraphResBlock(hidden, graph, convs_per_block) for _ in range(blocks)])
        self.hints = hints
        if hints:
            # image hints (models/joint_flow/hint_train.py): per frame and joint, a vector of the landmark
            # model's own features, added to the joint embedding; zero at the start, so a network given
            # hints starts as the one it was fine-tuned from
            self.hint_embed = nn.Linear(hints, hidden)
            nn.init.zeros_(self.hint_embed.weight)
            nn.init.zeros_(self.hint_embed.bias)
        self.temporal = nn.Sequential(
            nn.Conv1d(hidden, 96, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv1d(96, 64, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv1d(64, 64, 3, stride=1, padding=1), nn.ReLU(),
        )
        self.refine = nn.Sequential(
            nn.Linear(64 * (2 if global_context else 1) + self.per_point, mlp), nn.ReLU(),
            nn.Linear(mlp, mlp), nn.ReLU(),
            nn.Linear(mlp, self.per_point),
        )
        nn.init.zeros_(self.refine[-1].weight)
        nn.init.zeros_(self.refine[-1].bias)

    # ---- normalisation -------------------------------------------------------------------------------
    def centre(self, joints: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
        """Weighted mean of joint 0 over the window [B, 3] (weight-0 frames ignored)."""
        w = weights.unsqueeze(-1)  # [B, T, 1]
        root = torch.where(w > 0, joints[:, :, 0, :], 0.0)
        return (root * w).sum(1) / w.sum(1).clamp(1e-6, 1e6)  # Clip with both bounds (tract-friendly)

    def shift_a0(self, coeffs: torch.Tensor, c: torch.Tensor, sign: float) -> torch.Tensor:
        """coeffs [B, J, 39] with sign * c added to the a0 term of each coordinate."""
        shift = (c.unsqueeze(-1) * self.a0_mask).reshape(-1, 1, self.per_point)  # [B, 1, 39]
        return coeffs + sign * shift

    # ---- forward -------------------------------------------------------------------------------------
    def forward(self, joints: torch.Tensor, weights: torch.Tensor, init: torch.Tensor,
                hints: torch.Tensor | None = None) -> torch.Tensor:
        weights = weights.clamp(0.0, 1.0)
        c = self.centre(joints, weights)  # [B, 3]
        valid = (weights > 0).reshape(-1, self.frames, 1, 1)  # [B, T, 1, 1]
        x = (joints - c.reshape(-1, 1, 1, 3)) * SCALE
        x = torch.where(valid, x, 0.0)  # garbage (even NaN) of missing frames cannot leak
        w = weights.reshape(-1, self.frames, 1, 1) * self.joint_ones  # [B, T, J, 1]
        init_n = self.shift_a0(init, c, -1.0) * SCALE  # [B, J, 39]

        if self.residual_input:
            # each frame's misfit to the WLS fit (cm): how noisy this window is, which the network
            # otherwise has to infer; a clean window (misfit ~0) should leave the fit as it is
            fit = self.frame_positions(init_n)  # [B, T, J, 3], normalised units
            r = torch.where(valid, (x - fit) * RESIDUAL_SCALE, 0.0)
            x = torch.cat([x, r], dim=-1)
        e = self.embed(x)
        if self.hints:  # [B, T, J, H], zero where the frame is missing
            e = e + self.hint_embed(torch.where(valid, hints, 0.0))
        h = torch.cat([e, x, w], dim=-1)  # [B, T, J, 132] (138 with the misfit)
        h = torch.relu(self.graph_in(h))
        for blk in self.blocks:
            h = blk(h)  # [B, T, J, C]
        # temporal encoder per joint: [B*J, C, T]
        h = h.permute(0, 2, 3, 1).reshape(-1, self.hidden, self.frames)
        h = self.temporal(h).mean(dim=2)  # [B*J, 64]
        h = h.reshape(-1, NUM_JOINTS, 64)
        if self.global_context:  # every joint also sees the hand's mean feature (one shared motion estimate)
            h = torch.cat([h, h.mean(dim=1, keepdim=True) * self.joint_ones[0]], dim=-1)
        out_n = init_n + self.refine(torch.cat([h, init_n], dim=-1))
        return self.shift_a0(out_n / SCALE, c, 1.0)

    def forward_joint_major(self, joints: torch.Tensor, weights: torch.Tensor, init: torch.Tensor,
                            hints: torch.Tensor | None = None) -> torch.Tensor:
        """forward(), the same function computed joint-major ([B, J, T, C] inside): the form exported to ONNX
        (train.py's export_onnx). In that layout every step is a MatMul on contiguous data: a Linear is [B·J·T, C] x
        [C, C'], the graph operator is [J, J] x [B, J, T·C], and each temporal Conv1d (kernel 3, padding 1) is
        its three time-shifted (strided) slices concatenated on the channels times one [3C, C'] matrix. The
        frame-major form made tract move the axes to [J, C, T] (the Conv1d's layout) all through the graph,
        where each Linear's bias is a broadcast over a middle axis that tract adds element by element
        (`FHF_PROFILE_FLOW=1 cargo bench --bench flow`: 4 of those adds were a quarter of the network's time)."""
        weights = weights.clamp(0.0, 1.0)
        c = self.centre(joints, weights)  # [B, 3]
        valid = (weights > 0).reshape(-1, 1, self.frames, 1)  # [B, 1, T, 1]
        x = ((joints - c.reshape(-1, 1, 1, 3)) * SCALE).transpose(1, 2)  # [B, J, T, 3]
        x = torch.where(valid, x, 0.0)
        w = weights.reshape(-1, 1, self.frames, 1) * self.joint_ones.reshape(1, NUM_JOINTS, 1, 1)  # [B, J, T, 1]
        init_n = self.shift_a0(init, c, -1.0) * SCALE  # [B, J, 39]
        if self.residual_input:
            coeffs = init_n.reshape(-1, NUM_JOINTS, 3, self.per_coord).transpose(2, 3)  # [B, J, 2N+1, 3]
            fit = torch.matmul(self.basis.to(coeffs.dtype), coeffs)  # [T, 2N+1] x [B, J, 2N+1, 3] -> [B, J, T, 3]
            r = torch.where(valid, (x - fit) * RESIDUAL_SCALE, 0.0)
            x = torch.cat([x, r], dim=-1)
        e = self.embed(x)
        if self.hints:
            e = e + self.hint_embed(torch.where(valid, hints.transpose(1, 2), 0.0))
        h = torch.cat([e, x, w], dim=-1)  # [B, J, T, C0]
        t = self.frames  # shapes as Python numbers, so that the exported graph has no Shape arithmetic
        h = torch.relu(_cheb_joint_major(self.graph_in, h, t))
        for blk in self.blocks:
            y = h
            for k, conv in enumerate(blk.convs):
                y = _cheb_joint_major(conv, y if k == 0 else torch.relu(y), t)
            h = torch.relu(h + y)
        for layer in self.temporal:
            if isinstance(layer, nn.Conv1d):
                h, t = _conv1d_joint_major(layer, h, t)
            else:
                h = layer(h)
        h = h.mean(dim=2)  # [B, J, 64]
        if self.global_context:
            h = torch.cat([h, h.mean(dim=1, keepdim=True) * self.joint_ones[0]], dim=-1)
        out_n = init_n + self.refine(torch.cat([h, init_n], dim=-1))
        return self.shift_a0(out_n / SCALE, c, 1.0)

    def frame_positions(self, coeffs: torch.Tensor) -> torch.Tensor:
        """positions() at the frame times with MatMul only (exported inside the graph)."""
        return positions_in_basis(coeffs, self.basis)

    # ---- evaluation of coefficients ------------------------------------------------------------------
    def positions(self, coeffs: torch.Tensor, taus: torch.Tensor | None = None) -> torch.Tensor:
        """Joint positions [B, len(taus), J, 3] of coefficients [B, J, 39] (default: the frame times)."""
        if taus is None:
            return self.frame_positions(coeffs)  # one implementation at the frame times (the graph's)
        basis = fourier_basis(taus, self.harmonics).to(coeffs.device)
        c = coeffs.reshape(coeffs.shape[0], coeffs.shape[1], 3, self.per_coord)
        return torch.einsum("bjdm,tm->btjd", c, basis)


def _cheb_joint_major(conv: ChebConv, x: torch.Tensor, t: int) -> torch.Tensor:
    """ChebConv on joint-major x [B, J, T, C] (T = t): x W0 + b + (G x) W1, G applied to [B, J, T·C]."""
    ch = conv.w0.in_features
    gx = torch.matmul(conv.graph, x.reshape(-1, NUM_JOINTS, t * ch)).reshape(-1, NUM_JOINTS, t, ch)
    return conv.w0(x) + conv.w1(gx)


def _conv1d_joint_major(conv: nn.Conv1d, x: torch.Tensor, t: int) -> tuple[torch.Tensor, int]:
    """Conv1d (kernel 3, padding 1, any stride) over the T axis (T = t) of joint-major x [B, J, T, C], channels
    last: the kernel's three taps are strided slices of the zero-padded input, concatenated on the channels
    (tap-major) and multiplied by the weight reordered to [3·C, C']. Returns it and its T."""
    k, s = conv.kernel_size[0], conv.stride[0]
    assert k == 3 and conv.padding[0] == 1 and conv.dilation[0] == 1 and conv.groups == 1
    t_out = (t + 2 - k) // s + 1
    xp = nn.functional.pad(x, (0, 0, 1, 1))  # [B, J, T + 2, C]
    taps = torch.cat([xp[:, :, i:i + s * (t_out - 1) + 1:s, :] for i in range(k)], dim=-1)  # [B, J, T', 3C]
    w = conv.weight.permute(2, 1, 0).reshape(k * conv.in_channels, conv.out_channels)  # [3C, C']
    return torch.matmul(taps, w) + conv.bias, t_out


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
