"""The link travel-time distribution of the cost model: N(μ, σ) kept at or above floor·μ.

One family, two small implementations chosen by the scenario's ``[cost] truncation``:

- ``"reject"`` (DESIGN §1, the default): N(μ, σ) truncated below at floor·μ, as rejection
  sampling gives it. Drawn by inverse CDF, ``z = Φ⁻¹(Φ(α) + u·(1 − Φ(α)))`` with
  ``α = (floor − 1)·μ/σ``: the same distribution with one uniform per draw, so a draw depends on
  its key only (common random numbers).
- ``"clip"``: max(N(μ, σ), floor·μ), a point mass at the floor. It raises the mean far less
  (about 0.05·μ instead of 0.16·μ at cv = 0.4); it is the rule behind BASELINES.md's SiouxFalls
  sanity figures.

The engine draws with ``quantile``; model-based policies use the same object's ``cdf`` and
``partial_mean`` (DOT's bins) and ``raw_moments`` (FMA, DDP), so a policy's model is always the
engine's. With σ = 0 a
link takes exactly μ.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
from scipy.special import ndtr, ndtri

_INV_SQRT_2PI = 1.0 / np.sqrt(2.0 * np.pi)


def _normal_partial_mean(mu: np.ndarray, sigma: np.ndarray, a: np.ndarray, x: np.ndarray
                         ) -> np.ndarray:
    """∫_a^x c dN(μ, σ)(c) for x ≥ a: μ·(Φ(z_x) − Φ(z_a)) − σ·(φ(z_x) − φ(z_a)) (σ > 0)."""
    safe = np.where(sigma > 0, sigma, 1.0)
    zx, za = (np.maximum(x, a) - mu) / safe, (a - mu) / safe
    return mu * (ndtr(zx) - ndtr(za)) - safe * _INV_SQRT_2PI * (np.exp(-0.5 * zx ** 2)
                                                                - np.exp(-0.5 * za ** 2))


def _alpha(mu: np.ndarray, sigma: np.ndarray, floor: float) -> np.ndarray:
    """The floor in standard units, α = (floor − 1)·μ/σ (−inf where σ = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sigma > 0, (floor - 1.0) * mu / np.where(sigma > 0, sigma, 1.0), -np.inf)


@dataclass(frozen=True)
class Truncated:
    """N(μ, σ) truncated below at ``floor · μ`` (redrawn until at or above the floor)."""

    floor: float = 0.7

    def quantile(self, mu: np.ndarray, sigma: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The travel time at quantile ``u`` (elementwise, broadcasting)."""
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        lower = ndtr(_alpha(mu, sigma, self.floor))
        with np.errstate(invalid="ignore"):
            z = ndtri(lower + u * (1.0 - lower))
        return np.where(sigma > 0, mu + sigma * z, mu)

    def cdf(self, mu: np.ndarray, sigma: np.ndarray, x: np.ndarray) -> np.ndarray:
        """P(c ≤ x) (elementwise; a step at μ where σ = 0)."""
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        safe = np.where(sigma > 0, sigma, 1.0)
        lower = ndtr(_alpha(mu, sigma, self.floor))
        cdf = (ndtr((x - mu) / safe) - lower) / (1.0 - lower)
        cdf = np.where(x < self.floor * mu, 0.0, np.clip(cdf, 0.0, 1.0))
        return np.where(sigma > 0, cdf, (x >= mu).astype(float))

    def partial_mean(self, mu: np.ndarray, sigma: np.ndarray, x: np.ndarray) -> np.ndarray:
        """E[c · 1{c ≤ x}] (elementwise; μ·1{x ≥ μ} where σ = 0)."""
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        lower = ndtr(_alpha(mu, sigma, self.floor))
        part = _normal_partial_mean(mu, sigma, self.floor * mu, x) / (1.0 - lower)
        part = np.where(x < self.floor * mu, 0.0, part)
        return np.where(sigma > 0, part, mu * (x >= mu))

    def raw_moments(self, mu: np.ndarray, sigma: np.ndarray, order: int = 4) -> np.ndarray:
        """``m[n, e] = E[c_e^n]`` for n = 0..order (shape ``(order + 1, E)``).

        With λ = φ(α)/(1 − Φ(α)) the standard normal truncated below at α has raw moments
        z_0 = 1, z_1 = λ, z_k = (k − 1)·z_{k−2} + α^{k−1}·λ; then E[c^n] = Σ_k C(n, k) μ^{n−k} σ^k z_k.
        """
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        alpha = _alpha(mu, sigma, self.floor)
        finite = np.isfinite(alpha)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(finite, np.exp(-0.5 * alpha ** 2) * _INV_SQRT_2PI / (1 - ndtr(alpha)),
                           0.0)
        alpha = np.where(finite, alpha, 0.0)
        z = [np.ones_like(mu), lam]
        for k in range(2, order + 1):
            z.append((k - 1) * z[k - 2] + alpha ** (k - 1) * lam)
        moments = np.empty((order + 1, len(mu)))
        for n in range(order + 1):
            moments[n] = sum(comb(n, k) * mu ** (n - k) * sigma ** k * z[k] for k in range(n + 1))
        return moments


@dataclass(frozen=True)
class Clipped:
    """max(N(μ, σ), ``floor · μ``): draws below the floor take the floor."""

    floor: float = 0.7

    def quantile(self, mu: np.ndarray, sigma: np.ndarray, u: np.ndarray) -> np.ndarray:
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        with np.errstate(invalid="ignore"):
            x = np.maximum(mu + sigma * ndtri(u), self.floor * mu)
        return np.where(sigma > 0, x, mu)

    def cdf(self, mu: np.ndarray, sigma: np.ndarray, x: np.ndarray) -> np.ndarray:
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        safe = np.where(sigma > 0, sigma, 1.0)
        cdf = np.where(x < self.floor * mu, 0.0, ndtr((x - mu) / safe))
        return np.where(sigma > 0, cdf, (x >= mu).astype(float))

    def partial_mean(self, mu: np.ndarray, sigma: np.ndarray, x: np.ndarray) -> np.ndarray:
        """E[c · 1{c ≤ x}]: the floor's mass Φ(α)·floor·μ, then the normal above the floor."""
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        a = self.floor * mu
        part = ndtr(_alpha(mu, sigma, self.floor)) * a + _normal_partial_mean(mu, sigma, a, x)
        part = np.where(x < a, 0.0, part)
        return np.where(sigma > 0, part, mu * (x >= mu))

    def raw_moments(self, mu: np.ndarray, sigma: np.ndarray, order: int = 4) -> np.ndarray:
        """E[c^n] = Φ(α)·(floor·μ)^n + (1 − Φ(α))·E[X^n | X ≥ floor·μ] (the mass at the floor)."""
        mu, sigma = np.asarray(mu, dtype=float), np.asarray(sigma, dtype=float)
        below = ndtr(_alpha(mu, sigma, self.floor))
        above = Truncated(self.floor).raw_moments(mu, sigma, order)
        at_floor = (self.floor * mu)[None, :] ** np.arange(order + 1)[:, None]
        return below * at_floor + (1.0 - below) * above


TravelTime = Truncated | Clipped
TRUNCATIONS: dict[str, type] = {"reject": Truncated, "clip": Clipped}
