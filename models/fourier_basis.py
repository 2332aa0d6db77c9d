"""The Fourier basis of Eq. (1), shared by the joint flow and shape flow networks (models/*/model.py).

Values [len(taus), 2N+1] laid out [1, cos(n pi z) n=1..N, sin(n pi z) n=1..N] with z = tau - 1/2: a window's
normalised times tau in [0, 1] sit in the middle half of the period-2 domain, as in crate/src/fourier.rs.
"""
from __future__ import annotations

import math

import torch


def fourier_basis(taus: torch.Tensor, harmonics: int) -> torch.Tensor:
    """Basis values [len(taus), 2N+1] laid out [1, cos(n pi z) n=1..N, sin(n pi z) n=1..N], z = tau - 1/2."""
    z = taus.to(torch.float64).reshape(-1, 1) - 0.5
    n = torch.arange(1, harmonics + 1, dtype=torch.float64).reshape(1, -1)
    ones = torch.ones_like(z)
    return torch.cat([ones, torch.cos(n * math.pi * z), torch.sin(n * math.pi * z)], dim=1).to(torch.float32)
