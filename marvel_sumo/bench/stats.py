"""Estimates from stored cells: team SOTA over cases, paired differences, the share of the gap.

A network × tf estimate averages the per-case means of its team cases (each case the same number
of episodes). Its 95 % interval treats the cases as a sample of teams: a Student-t interval on the
per-case values (so it includes how much teams differ), and, with a single case, the episode-level
interval of that case. Paired differences between two policies use common random numbers: the
per-episode difference of team scores within each case, then the same t interval over cases.
The *episode-level* half-width (cases held fixed) is reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import t as student_t

from marvel_sumo.bench.cells import OK
from marvel_sumo.bench.store import CellStore


@dataclass
class CellScores:
    """One stored cell, with its per-episode team scores (empty when unavailable)."""

    record: dict
    scores: np.ndarray
    on_time: np.ndarray

    @property
    def case(self) -> dict:
        return self.record["definition"]["case"]

    @property
    def policy(self) -> str:
        return self.record["definition"]["policy"]

    @property
    def engine(self) -> str:
        return self.record["definition"]["engine"]

    @property
    def ok(self) -> bool:
        return self.record["status"] == OK


def load_cells(store: CellStore) -> list[CellScores]:
    cells = []
    for record in store.records():
        on_time = store.on_time(record["key"])
        weights = np.asarray(record.get("weights", []), dtype=float)
        scores = on_time @ weights if on_time.size else np.zeros(0)
        cells.append(CellScores(record, scores, on_time))
    return cells


@dataclass
class Estimate:
    mean: float
    half: float          # 95 % half-width, cases as a sample of teams
    half_episode: float  # 95 % half-width with the cases held fixed
    cases: int
    episodes: int

    @property
    def interval(self) -> tuple[float, float]:
        return self.mean - self.half, self.mean + self.half


def _t_half(values: np.ndarray) -> float:
    n = len(values)
    if n < 2:
        return math.nan
    return float(student_t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n))


def _episode_half(per_case: list[np.ndarray]) -> float:
    """Half-width of the mean of case means when only the episodes are random."""
    n = len(per_case)
    variance = sum(x.var(ddof=1) / len(x) for x in per_case if len(x) > 1) / n**2
    return 1.959964 * math.sqrt(variance)


def estimate(per_case: list[np.ndarray]) -> Estimate:
    """The mean over cases of per-case mean scores (or differences), with both half-widths."""
    per_case = [x for x in per_case if len(x)]
    if not per_case:
        return Estimate(math.nan, math.nan, math.nan, 0, 0)
    means = np.array([x.mean() for x in per_case])
    episode_half = _episode_half(per_case)
    half = _t_half(means) if len(per_case) > 1 else episode_half
    return Estimate(float(means.mean()), float(half), float(episode_half), len(per_case),
                    int(sum(map(len, per_case))))


def paired(a: dict, b: dict) -> Estimate:
    """A − B over the cases both have, episode by episode (common random numbers).

    ``a`` and ``b`` map a case key to that case's per-episode scores. Cells of one case with
    different episode counts are paired on their common first episodes (episode k has the same
    seed in both).
    """
    common = [k for k in a if k in b and min(len(a[k]), len(b[k]))]
    return estimate([a[k][:len(b[k])] - b[k][:len(a[k])] for k in common])


def gap_share(method: float, best_baseline: float, bound: float) -> float:
    """The share of the gap between the best baseline and the clairvoyant bound a method closes."""
    gap = bound - best_baseline
    return (method - best_baseline) / gap if gap > 1e-12 else math.nan
