"""Training and held-out teams: a deterministic split of origin–destination pairs.

An OD pair (o, d) is *held out* when CRC-32 of "o-d" (TNTP ids) falls in the lowest ``holdout``
fraction of its range. Training draws only teams whose every robot has a training pair; held-out
evaluation uses only teams whose every robot has a held-out pair, so no evaluated team — nor any
of its robots' trips — was seen in training. Scout missions are split by the edge they are built
around instead (`held_out_edge`): held-out scout missions scout edges no training mission did.
"""

from __future__ import annotations

import zlib

import numpy as np

from marvel_sumo.scenario.model import Robot, Scenario
from marvel_sumo.scenario.team import random_team

TRAIN, HELD_OUT = "train", "held_out"


def held_out(scenario: Scenario, origin: int, destination: int, holdout: float) -> bool:
    ids = scenario.network.node_ids
    key = f"{int(ids[origin])}-{int(ids[destination])}".encode()
    return zlib.crc32(key) < holdout * 2 ** 32


def held_out_edge(scenario: Scenario, edge: int, holdout: float) -> bool:
    """Like `held_out` for a link "u-v" (TNTP ids): scout missions are split by the edge they
    are built around, so a held-out scout mission reveals an edge no training mission did."""
    key = f"edge {scenario.network.edge_label(edge)}".encode()
    return zlib.crc32(key) < holdout * 2 ** 32


def split_team(scenario: Scenario, k: int, tf: float, rng: np.random.Generator, split: str,
               holdout: float, max_tries: int = 10_000) -> tuple[Robot, ...]:
    """A random team (`random_team`) all of whose OD pairs belong to ``split``."""
    want = split == HELD_OUT
    for _ in range(max_tries):
        team = random_team(scenario, k, tf, rng)
        if all(held_out(scenario, r.origin, r.destination, holdout) == want for r in team):
            return team
    raise ValueError(f"no {split} team of {k} robots on {scenario.network.name!r} "
                     f"with holdout {holdout}")
