"""The missions of the suite: each `Case` is a picklable description that builds one `Scenario`.

Three kinds, one protocol (``definition`` for the cell key, ``build`` for the scenario):

- ``team``: the paper's 2-robot team (§V-A): robot A with λ = 0.7 and budget tf · t_LET,
  tf ∈ {0.95, 1.0, 1.05}; robot B with λ = 0.3 and budget 1.2 · t_LET. Case i is the same team
  (OD pairs) at every tf, with the same episode seeds, so only the budget changes along tf.
  Both OD pairs are drawn
  from the *held-out* 20 % of OD pairs (`marvel_sumo.scenario.split`), so no evaluated team was
  seen by a shipped MARVEL policy in training. The network's cost model and uncertain edges are
  the scenario-seed-0 ones every command and the training use.
- ``scout``: a mission where a teammate's detour can reveal a closure for the high-weight robot,
  and ``mirror``: the same geometry where it should not detour (`marvel_sumo.scenario.missions`,
  found through :func:`scout_generator`), held out of training by the edge they scout.
- ``illustrative``: the paper's Fig. 1 scenarios shipped in ``scenarios/``, whose exact
  Bayes-optimal and clairvoyant team values are known (`ILLUSTRATIVE_TARGETS`).
"""

from __future__ import annotations

import importlib
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np

from marvel_sumo.scenario.model import Scenario

TEAM, SCOUT, MIRROR, ILLUSTRATIVE = "team", "scout", "mirror", "illustrative"
TF_VALUES = (0.95, 1.0, 1.05)
HOLDOUT = 0.2  # the training split's held-out share of OD pairs (TrainConfig.holdout)

#: Where the mission generator lives: ``module:function(base, kind, seed, **options) -> Scenario``.
SCOUT_GENERATOR = "marvel_sumo.scenario.missions:mission"
#: Mission seeds of the suite start here (well away from the seeds training draws missions with).
MISSION_SEED = 900_000

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

#: Exact team values of the illustrative scenarios (issue 8: quadrature, computed independently).
ILLUSTRATIVE_TARGETS = {
    "illustrative_b_first": {"bayes_optimal": 0.7345, "clairvoyant": 0.8237},
    "illustrative_a_first": {"bayes_optimal": 0.8740, "clairvoyant": 0.9243},
}


@dataclass(frozen=True)
class Case:
    """One mission of the suite.

    Args:
        network: the network name (or the illustrative scenario's name for that kind).
        kind: ``team``, ``scout`` or ``illustrative``.
        tf: robot A's budget factor (team cases; None otherwise).
        index: the case's number among those of its network, kind and tf.
        seed: the suite seed the team or mission is drawn from.
    """

    network: str
    kind: str
    tf: float | None = None
    index: int = 0
    seed: int = 0

    def definition(self) -> dict:
        return asdict(self)

    @property
    def label(self) -> str:
        if self.kind == TEAM:
            return f"{self.network} team tf={self.tf:g} #{self.index}"
        if self.kind in (SCOUT, MIRROR):
            return f"{self.network} {self.kind} #{self.index}"
        return self.network

    def build(self) -> Scenario:
        return _build(self)


@lru_cache(maxsize=64)
def _build(case: Case) -> Scenario:
    if case.kind == TEAM:
        from marvel_sumo.scenario.split import HELD_OUT, split_team
        base = _base(case.network)
        rng = np.random.default_rng([case.seed, 4242, case.index])  # the same team at every tf
        team = split_team(base, 2, case.tf, rng, HELD_OUT, HOLDOUT)
        return base.with_robots(team, name=f"{case.network}_tf{case.tf:g}_{case.index}")
    if case.kind in (SCOUT, MIRROR):
        generator = scout_generator()
        if generator is None:
            raise LookupError(f"no scout-mission generator ({SCOUT_GENERATOR})")
        from marvel_sumo.scenario.split import HELD_OUT
        seed = MISSION_SEED + 1000 * case.seed + case.index
        return generator(_base(case.network), case.kind, seed, split=HELD_OUT, holdout=HOLDOUT)
    if case.kind == ILLUSTRATIVE:
        from marvel_sumo.scenario import load_scenario
        return load_scenario(SCENARIOS / f"{case.network}.toml")
    raise ValueError(f"unknown case kind {case.kind!r}")


@lru_cache(maxsize=8)
def _base(network: str) -> Scenario:
    """The network's scenario-seed-0 mission without robots (named after the network, so that
    `marvel` finds ``policy/<network>.pt``)."""
    from marvel_sumo.network import open_network
    net = open_network(network)
    return Scenario(name=net.name, network=net, robots=())


def scout_generator() -> Callable[..., Scenario] | None:
    """The scout-mission function named by `SCOUT_GENERATOR`, or None where it does not exist."""
    module, _, attribute = SCOUT_GENERATOR.partition(":")
    try:
        return getattr(importlib.import_module(module), attribute)
    except (ImportError, AttributeError):
        return None


def team_cases(network: str, per_tf: int, seed: int = 0,
               tfs: tuple[float, ...] = TF_VALUES) -> list[Case]:
    return [Case(network, TEAM, tf, i, seed) for tf in tfs for i in range(per_tf)]


def scout_cases(network: str, count: int, seed: int = 0, kind: str = SCOUT) -> list[Case]:
    """``count`` scout (or mirror) missions, or none where the generator is missing (the report
    says so)."""
    if count <= 0 or scout_generator() is None:
        return []
    return [Case(network, kind, None, i, seed) for i in range(count)]


def illustrative_cases() -> list[Case]:
    return [Case(name, ILLUSTRATIVE) for name in ILLUSTRATIVE_TARGETS]
