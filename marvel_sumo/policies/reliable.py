"""Reliable (mean–std) path: the best of the k shortest paths by on-time probability (BASELINES.md).

Among the k shortest (by μ) loopless paths of the known graph (Yen's algorithm, networkx
``shortest_simple_paths``), choose the one maximising

    Φ((τ − Σμ) / √Σσ²) · Π_{e unknown on the path} p_e

with τ the robot's remaining budget, and take its first edge; re-plan at every node.

Yen's algorithm is the expensive part (tens of ms on Winnipeg), so the candidate set is computed
when a robot starts and again only when a revealed closure lies on a candidate (a closure off all
k paths leaves them the k shortest) or the robot leaves every candidate; in between, each node
re-scores the remaining suffixes of the candidates with the remaining budget. Candidate sets depend only on (node, destination, known-closed set) and are
cached across episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import islice

import networkx as nx
import numpy as np
from scipy.special import ndtr

from marvel_sumo.engine.knowledge import UNKNOWN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import LRU
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged


def path_on_time(tau: float, mu_sum: float, var_sum: float) -> float:
    """Gaussian on-time probability Φ((τ − Σμ)/√Σσ²) (a step function when Σσ² = 0)."""
    if var_sum <= 0:
        return float(mu_sum <= tau)
    return float(ndtr((tau - mu_sum) / np.sqrt(var_sum)))


def k_shortest_edge_paths(scenario: Scenario, graph: nx.DiGraph, source: int, target: int,
                          blocked: np.ndarray, k: int) -> list[np.ndarray]:
    """Up to ``k`` loopless least-μ paths as edge-index arrays, under the zone rule."""
    net = scenario.network
    mu = scenario.mu

    def weight(u, v, data):
        e = data["edge"]
        if blocked[e] or (u != source and net.is_zone[u]):
            return None
        return mu[e]

    try:
        paths = list(islice(nx.shortest_simple_paths(graph, source, target, weight=weight), k))
    except nx.NetworkXNoPath:
        return []
    return [np.array([graph[u][v]["edge"] for u, v in zip(p[:-1], p[1:])]) for p in paths]


@register("reliable", "best of k shortest paths by Gaussian on-time probability, re-planned")
@dataclass
class Reliable:
    k: int = ranged(5, 1)
    name: str = field(default="reliable", init=False)
    _graph: nx.DiGraph | None = field(default=None, init=False, repr=False)
    _network: object = field(default=None, init=False, repr=False)
    _paths: LRU = field(default_factory=lambda: LRU(4096), init=False, repr=False)
    _plans: dict = field(default_factory=dict, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if self._network is not scenario.network:
            self._graph = scenario.network.to_networkx(scenario.mu)
            self._network = scenario.network
            self._paths = LRU(4096)
        self._var = scenario.sigma ** 2
        self._plans = {}

    def _k_paths(self, obs: Observation) -> list[np.ndarray]:
        key = (obs.node, obs.destination, obs.knowledge.closed_key)
        return self._paths.get(key, lambda: k_shortest_edge_paths(
            obs.scenario, self._graph, obs.node, obs.destination, obs.knowledge.closed, self.k))

    def candidates(self, obs: Observation) -> list[np.ndarray]:
        """The candidate paths from ``obs.node``: suffixes of the robot's current plan, if any."""
        net = obs.scenario.network
        closed_key, plan = self._plans.get(obs.robot, (None, []))
        if closed_key is not None and closed_key != obs.knowledge.closed_key and not any(
                obs.knowledge.closed[path].any() for path in plan):
            closed_key = obs.knowledge.closed_key
        if closed_key == obs.knowledge.closed_key:
            suffixes = []
            for path in plan:
                starts = np.flatnonzero(net.tail[path] == obs.node)
                if len(starts):
                    suffixes.append(path[starts[0]:])
            if suffixes:
                return suffixes
        plan = self._k_paths(obs)
        self._plans[obs.robot] = (obs.knowledge.closed_key, plan)
        return plan

    def decide(self, obs: Observation) -> int:
        s = obs.scenario
        state = obs.knowledge.state
        best_edge, best_score = int(obs.choices[0]), -1.0
        for path in self.candidates(obs):
            unknown = path[state[path] == UNKNOWN]
            score = path_on_time(obs.remaining, float(s.mu[path].sum()),
                                 float(self._var[path].sum())) * float(np.prod(s.p[unknown]))
            if score > best_score and int(path[0]) in obs.choices:
                best_edge, best_score = int(path[0]), score
        return best_edge
