"""A time grid for the SOTA dynamic programs (DOT, PQL): bin widths and binned link costs.

The paper's grid is δ = 0.01 time units. The work of a table grows with L = T/δ (DOT is
O(|E|·L·K), K the bins a link's cost spans), so the grid is **budget-relative where 0.01 is too
fine**: δ = max(``delta``, T_max / ``max_bins``), T_max the largest budget of the scenario's team.
On the illustrative scenario (budgets 4.8 and 8.4) that is δ = 0.01; on a SiouxFalls team (budgets
≈ 40 in 0.01 h) δ ≈ 0.09; on a Winnipeg team (budgets ≈ 10–15) δ ≈ 0.03 (``max_bins = 500``).

A cost c is **split between its two neighbouring bins** in proportion to its position
(``binning="split"``, the default): c = (k + f)·δ with 0 ≤ f < 1 puts mass 1 − f on bin k and f on
bin k + 1, i.e. q_e[k] = E[max(0, 1 − |c_e/δ − k|)], computed exactly from the cost model's CDF
and partial mean. Every link's binned mean is then its true mean, so a path's binned time is
unbiased *for every path*. Rounding to the nearest bin (``binning="nearest"``, q_e[k] =
P(c_e ∈ ((k − ½)δ, (k + ½)δ]), the first landing's rule) has a zero-mean error over links but
not over the paths a maximisation picks: the DP prefers paths whose links round down, and on
Winnipeg (δ ≈ 0.04, 22 % of links at μ = 0.01 round to zero) DOT scored 0.417 against LET's
0.450 (tf 1.05, 12 held-out teams × 30); split, 0.518 (README, "The time grid keeps every
link's mean").
c_e ~ N(μ_e, σ_e) truncated below at floor·μ_e is the engine's cost model. Mass beyond ``max_bin``
is dropped: such a traversal is late anyway.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from marvel_sumo.scenario.model import Scenario

_TAIL_SIGMAS = 8.0  # the pmf is cut where the normal's upper tail is below ~1e-15
BINNINGS = ("split", "nearest")


@dataclass(frozen=True)
class TimeGrid:
    """Bin width ``delta``; budgets and costs are counted in bins."""

    delta: float

    @classmethod
    def for_scenario(cls, scenario: Scenario, delta: float, max_bins: int) -> "TimeGrid":
        """δ = max(delta, T_max / max_bins) over the team's budgets (see the module docstring)."""
        t_max = max((r.budget for r in scenario.robots), default=0.0)
        return cls(max(float(delta), t_max / max(int(max_bins), 1)))

    def bins(self, tau: float) -> int:
        """The remaining-budget index of τ: the largest r with r·δ ≤ τ (−1 when τ < 0)."""
        if tau < 0:
            return -1
        return int(math.floor(tau / self.delta + 1e-9))


def horizons(scenario: Scenario, grid: TimeGrid) -> dict[int, tuple[int, tuple[int, ...]]]:
    """Destination -> (bins of the largest budget heading there, sorted origins heading there)."""
    found: dict[int, tuple[int, tuple[int, ...]]] = {}
    for robot in scenario.robots:
        bins, origins = found.get(robot.destination, (0, ()))
        found[robot.destination] = (max(bins, grid.bins(robot.budget)),
                                    tuple(sorted(set(origins) | {robot.origin})))
    return found


class BinnedCosts:
    """Every edge's binned cost distribution, stored flat by edge: entries ``ptr[e]:ptr[e+1]``.

    Attributes:
        k: the bin of each entry; q: its probability; edge: its edge.
        min_bin: per edge, the smallest bin with mass (the cost floor, binned).
    """

    def __init__(self, scenario: Scenario, grid: TimeGrid, max_bin: int,
                 binning: str = "split") -> None:
        if binning not in BINNINGS:
            raise ValueError(f"binning must be one of {', '.join(BINNINGS)}, got {binning!r}")
        mu, sigma, floor = scenario.mu, scenario.sigma, scenario.cost.floor
        delta = grid.delta
        low_cost = np.where(sigma > 0, floor * mu, mu) / delta  # in bins
        high_cost = (mu + _TAIL_SIGMAS * sigma) / delta
        if binning == "split":
            lo, hi = np.floor(low_cost), np.ceil(high_cost + 1e-9)
        else:
            lo = np.rint(low_cost)
            hi = np.where(sigma > 0, np.ceil(high_cost + 0.5), lo)
        lo, hi = lo.astype(np.int64), np.minimum(hi.astype(np.int64), max_bin)
        count = np.maximum(hi - lo + 1, 0)
        self.ptr = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
        self.edge = np.repeat(np.arange(len(mu)), count)
        self.k = lo[self.edge] + (np.arange(len(self.edge)) - self.ptr[self.edge])
        model = scenario.travel_time
        if binning == "split":
            self.q = _split_mass(model, mu, sigma, lo, count, self.edge, self.k, delta)
        else:
            m, s = mu[self.edge], sigma[self.edge]
            self.q = model.cdf(m, s, (self.k + 0.5) * delta) - model.cdf(m, s, (self.k - 0.5) * delta)
        self.q = np.clip(self.q, 0.0, 1.0)
        self.min_bin = np.minimum(lo, max_bin + 1)
        self.grid = grid
        self.max_bin = max_bin
        self.binning = binning

    def of(self, e: int) -> tuple[np.ndarray, np.ndarray]:
        """``(k, q)`` of edge ``e``."""
        s = slice(self.ptr[e], self.ptr[e + 1])
        return self.k[s], self.q[s]


def _split_mass(model, mu: np.ndarray, sigma: np.ndarray, lo: np.ndarray, count: np.ndarray,
                edge: np.ndarray, k: np.ndarray, delta: float) -> np.ndarray:
    """q[k] = E[max(0, 1 − |c/δ − k|)] for every entry (edge, k): the mass of ((k − 1)δ, kδ]
    weighted by its distance from (k − 1)δ, plus that of (kδ, (k + 1)δ] weighted by its distance
    from (k + 1)δ, from the model's CDF F and partial mean M(x) = E[c·1{c ≤ x}] at the grid
    points (lo − 1)δ .. (hi + 1)δ of each edge, each evaluated once."""
    points = count + 2
    start = np.concatenate([[0], np.cumsum(points)])[:-1]
    owner = np.repeat(np.arange(len(mu)), points)
    x = (lo[owner] - 1 + np.arange(len(owner)) - start[owner]) * delta
    cdf = model.cdf(mu[owner], sigma[owner], x)
    part = model.partial_mean(mu[owner], sigma[owner], x)
    at = start[edge] + (k - lo[edge]) + 1  # the point kδ of each entry
    # E[(c/δ − k + 1)·1{c ∈ ((k − 1)δ, kδ]}] and E[(k + 1 − c/δ)·1{c ∈ (kδ, (k + 1)δ]}]
    rising = (part[at] - part[at - 1]) / delta - (k - 1) * (cdf[at] - cdf[at - 1])
    falling = (k + 1) * (cdf[at + 1] - cdf[at]) - (part[at + 1] - part[at]) / delta
    return rising + falling
