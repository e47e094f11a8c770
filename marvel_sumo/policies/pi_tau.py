"""π(τ) — the threshold policy (BASELINES.md; τ = 0.7).

Unknown edges with p_e < τ are treated as closed, known-closed edges are removed, known-open edges
stay whatever their p; Dijkstra on μ; re-plan on reveal; when that leaves no path, fall back to the
optimistic (LET) graph. Unlike the authors' script: weighted by μ, not hops, and edges are
restored as soon as they are revealed open.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import UNKNOWN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.let import optimistic_table
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged


@register("pi_tau", "threshold policy: avoid unknown edges with p < tau, re-plan on reveal")
@dataclass
class PiTau:
    tau: float = ranged(0.7, 0, 1)
    name: str = field(default="pi_tau", init=False)
    _cache: CostToGoCache | None = field(default=None, init=False, repr=False)
    _risky: np.ndarray = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        self._cache = same_scenario_cache(self._cache, scenario, scenario.mu)
        edges = scenario.uncertain_edges
        self._risky = edges[scenario.p[edges] < self.tau]

    def decide(self, obs: Observation) -> int:
        k = obs.knowledge
        risky = self._risky[k.state[self._risky] == UNKNOWN]
        blocked = k.closed.copy()
        blocked[risky] = True
        table = self._cache.table(obs.destination, ("tau", k.closed_key, tuple(risky.tolist())),
                                  blocked)
        edge, total = self._cache.best_choice(obs.choices, table)
        if np.isfinite(total):
            return edge
        return self._cache.best_choice(obs.choices, optimistic_table(self._cache, obs))[0]
