"""A cell of the suite: (case, policy, engine, episodes), and the pure function that runs it.

A cell is keyed by a hash of its definition (the case, the policy with its options and the
checkpoint file's digest, the engine, the episodes and the episode seed), so a finished cell is
never recomputed and a changed definition (a retrained checkpoint, more episodes) is a new cell.

Common random numbers (DESIGN §1): every cell of a case uses the case's evaluation seed, so
episode k of every policy of a case meets the same closures and travel-time draws, and paired
differences between policies are computed episode by episode.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from marvel_sumo.bench.cases import Case
from marvel_sumo.errors import MarvelError
from marvel_sumo.evaluate import episode_seeds, mean_interval, run_episodes
from marvel_sumo.policies.base import PolicySpec

CELL_FORMAT = 1
GRAPH, SUMO = "graph", "sumo"
OK, UNAVAILABLE = "ok", "unavailable"


def digest(document) -> str:
    """A short stable hash of a JSON-able document (sorted keys)."""
    text = json.dumps(document, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def file_digest(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def case_seed(case: Case) -> int:
    """The evaluation seed every policy of ``case`` uses (episode k: ``(seed << 32) | k``).

    It does not depend on tf: a team meets the same episodes at every budget factor.
    """
    return int(digest({**case.definition(), "tf": None})[:7], 16)


@dataclass(frozen=True)
class Cell:
    """One (case, policy, engine) evaluation of ``episodes`` common-random-number episodes.

    Args:
        case: the mission.
        policy: the name the report shows (``marvel:no_entropy`` for an ablation).
        spec: the policy to build (its options include a resolved checkpoint where it has one).
        episodes: episodes to run.
        engine: ``graph`` or ``sumo``.
        engine_options: `SumoEngine` fields for SUMO cells.
        policy_file: digest of the checkpoint the policy reads ("" for non-learned policies).
        unavailable: why the cell cannot run (e.g. no checkpoint for this network), or "".
    """

    case: Case
    policy: str
    spec: PolicySpec
    episodes: int
    engine: str = GRAPH
    engine_options: tuple[tuple[str, object], ...] = ()
    policy_file: str = ""
    unavailable: str = ""
    seed: int = field(default=-1)

    def __post_init__(self) -> None:
        if self.seed < 0:
            object.__setattr__(self, "seed", case_seed(self.case))

    def definition(self) -> dict:
        options = {k: v for k, v in self.spec.options.items() if k != "checkpoint"}
        return {"format": CELL_FORMAT, "case": self.case.definition(), "policy": self.policy,
                "spec": {"name": self.spec.name, "options": options},
                "policy_file": self.policy_file, "episodes": self.episodes,
                "engine": self.engine, "engine_options": dict(self.engine_options),
                "seed": self.seed, "unavailable": self.unavailable}

    @property
    def key(self) -> str:
        return digest(self.definition())


def run_cell(cell: Cell, replays: str | None = None) -> tuple[dict, np.ndarray]:
    """Run ``cell``: its record (plain data) and its on-time matrix (episodes × robots, uint8).

    A policy that cannot be built for the case (a `MarvelError`, such as a missing checkpoint)
    gives an ``unavailable`` record with the reason and an empty matrix; anything else raises.
    ``replays``: a folder where SUMO cells record their episodes and reuse those another policy
    recorded (:mod:`marvel_sumo.engine.replay`: the same results, fewer simulations); the
    record counts the reused episodes (``replayed``).
    """
    record = {"key": cell.key, "definition": cell.definition(), "status": OK}
    if cell.unavailable:
        return {**record, "status": UNAVAILABLE, "reason": cell.unavailable}, _empty()
    scenario = cell.case.build()
    engine = _engine(cell, replays)
    replayed = engine.replayed if cell.engine == SUMO else None
    replayed_before = replayed(scenario) if replayed else 0
    seeds = list(episode_seeds(cell.seed, cell.episodes))
    on_time = np.zeros((cell.episodes, len(scenario.robots)), dtype=np.uint8)
    decisions, failures = 0, Counter()
    started = time.perf_counter()
    first = 0.0
    try:
        for k, result in enumerate(run_episodes(scenario, cell.spec, seeds, engine)):
            first = first or time.perf_counter() - started
            on_time[k] = [o.on_time for o in result.robots]
            decisions += sum(o.decisions for o in result.robots)
            failures.update(o.failure for o in result.robots if o.failure)
    except MarvelError as exc:
        return {**record, "status": UNAVAILABLE, "reason": str(exc)}, _empty()
    wall = time.perf_counter() - started
    weights = scenario.weights
    scores = on_time @ weights
    variance = float(scores.var(ddof=1)) if len(scores) > 1 else 0.0
    return {**record, "scenario": scenario.name, "robots": [r.id for r in scenario.robots],
            "weights": weights.tolist(), "budgets": [r.budget for r in scenario.robots],
            "team_sota": float(scores.mean()),
            "team_sota_ci95": list(mean_interval(float(scores.mean()), variance, len(scores))),
            "robot_sota": on_time.mean(axis=0).tolist(),
            "all_on_time": float(on_time.all(axis=1).mean()),
            "failures": dict(failures), "decisions": int(decisions), "wall_s": wall,
            **({"replayed": replayed(scenario) - replayed_before} if replayed else {}),
            "first_episode_s": first,
            "decisions_per_s": decisions / wall if wall > 0 else None}, on_time


def _empty() -> np.ndarray:
    return np.zeros((0, 0), dtype=np.uint8)


def _engine(cell: Cell, replays: str | None = None):
    if cell.engine == SUMO:
        from marvel_sumo.engine.sumo import SumoEngine
        return SumoEngine(**dict(cell.engine_options), replays=replays)
    from marvel_sumo.engine.graph import GraphEngine
    return GraphEngine()
