"""P(C ≤ τ) for a path cost C known by its first four cumulants: the Cornish–Fisher expansion.

FMA (Guo et al. 2022) scores a path by its first four moments. We approximate the distribution
of C with the fourth-order Cornish–Fisher expansion (Cornish & Fisher 1937; e.g. Kendall &
Stuart, *The Advanced Theory of Statistics*, §6.25), whose quantile at standard-normal level z is

    x(z) = μ + σ·[z + γ₁(z² − 1)/6 + γ₂(z³ − 3z)/24 − γ₁²(2z³ − 5z)/36],

with mean μ = κ₁, σ² = κ₂, skewness γ₁ = κ₃/κ₂^{3/2}, excess kurtosis γ₂ = κ₄/κ₂². Then
P(C ≤ τ) = Φ(z*) for the z* with x(z*) = τ. The expansion is monotone in z only for moderate
γ₁, γ₂: its cubic terms turn it back in the far tails (|z| ≳ 3 for a single cv-0.4 link). The
curve is therefore made monotone outward from the median: for z > 0 its running maximum, for
z < 0 its running minimum toward the left, so it equals the expansion wherever that is monotone
around the centre and the answer is always a proper CDF value. The inversion is vectorised over paths on a fixed z grid
with linear interpolation (grid step 0.025: the CDF error from the grid is below 1e-4).

Sums of independent link costs add cumulants (:mod:`marvel_sumo.policies.link_moments`), so a
path's four cumulants are four sums along the path.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

_Z = np.linspace(-8.0, 8.0, 641)


def cornish_fisher_quantile(kappa: np.ndarray, z: np.ndarray = _Z) -> np.ndarray:
    """x(z) per column of cumulants ``kappa`` (shape ``(4, n)``): shape ``(n, len(z))``, made
    monotone outward from z = 0 (``z`` must be sorted and hold 0)."""
    k1, k2, k3, k4 = (np.asarray(row, dtype=float) for row in kappa)
    sd = np.sqrt(np.maximum(k2, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        g1 = np.where(k2 > 0, k3 / np.maximum(k2, 1e-300) ** 1.5, 0.0)
        g2 = np.where(k2 > 0, k4 / np.maximum(k2, 1e-300) ** 2, 0.0)
    z = z[None, :]
    w = (z + g1[:, None] * (z ** 2 - 1) / 6 + g2[:, None] * (z ** 3 - 3 * z) / 24
         - g1[:, None] ** 2 * (2 * z ** 3 - 5 * z) / 36)
    x = k1[:, None] + sd[:, None] * w
    centre = int(np.searchsorted(z[0], 0.0))
    left = np.minimum.accumulate(x[:, centre::-1], axis=1)[:, ::-1]
    right = np.maximum.accumulate(x[:, centre:], axis=1)
    return np.concatenate([left[:, :-1], right], axis=1)


def on_time_probability(kappa: np.ndarray, tau: float | np.ndarray) -> np.ndarray:
    """P(C ≤ τ) per column of path cumulants ``kappa`` by Cornish–Fisher (module docstring)."""
    kappa = np.asarray(kappa, dtype=float)
    n = kappa.shape[1]
    tau = np.broadcast_to(np.asarray(tau, dtype=float), (n,))
    if n == 0:
        return np.zeros(0)
    x = cornish_fisher_quantile(kappa)
    below = (x <= tau[:, None]).sum(axis=1)  # x is non-decreasing: the bracket of τ
    inside = (below > 0) & (below < len(_Z))
    i = np.clip(below, 1, len(_Z) - 1)
    rows = np.arange(n)
    x0, x1 = x[rows, i - 1], x[rows, i]
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(x1 > x0, (tau - x0) / (x1 - x0), 1.0)
    z = _Z[i - 1] + np.clip(frac, 0.0, 1.0) * (_Z[i] - _Z[i - 1])
    out = np.where(inside, ndtr(z), np.where(below >= len(_Z), 1.0, 0.0))
    degenerate = kappa[1] <= 0  # a deterministic path
    return np.where(degenerate, (kappa[0] <= tau).astype(float), out)
