"""FMA — the fourth moment approach (Guo et al. 2022; BASELINES.md; ϑ = 0.05, K1 = K2 = 200).

A fixed path scored from the first four moments of its cost C, which come from the path's
cumulants, the sums of the link cumulants (:mod:`marvel_sumo.policies.link_moments`, the
engine's truncated-normal costs). With τ left, the path's lateness is

    g = 1 − P(C ≤ τ) · Π_{e on the path, unknown} p_e,

P(C ≤ τ) from the **Cornish–Fisher** four-moment approximation of C's distribution
(:mod:`marvel_sumo.policies.four_moment`, ``score = "cornish-fisher"``, the default), and the
product the chance that the path's unknown links are open (``p_aware``, default True; with
``--set p_aware=false`` unknown links count as open, as in the paper).

``score = "markov"`` keeps the earlier fourth-moment bound for comparison: with Z = C − τ and any
a > 0, Markov's inequality on (Z + a)⁴ gives P(Z ≥ 0) ≤ E[(Z + a)⁴]/a⁴, minimised over a log grid
of a. It is ≥ 1 whenever τ is at or below the path mean, so at tf ≤ 1 it ranks nothing and FMA
degenerates to LET; the Cornish–Fisher estimate ranks paths there too.

Search: start from the LET routing tree of the known graph (unknown edges assumed open); each of
at most K1 rounds scores up to K2 single-successor changes of nodes on the current path
(v → w with v not on w's tree path, so the tree stays acyclic and D reachable; a seeded sample
when there are more) and keeps the best if it lowers g by at least the fraction ϑ.

``fma``: re-plans from the current node with its remaining budget when a closure on the rest of
its path is revealed (by any robot). ``fma-path``: the paper's fixed path, re-planned only when
the robot finds its next edge closed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import UNKNOWN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.four_moment import on_time_probability
from marvel_sumo.policies.let import optimistic_table
from marvel_sumo.policies.link_moments import cumulants, moments_from_cumulants
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.routing_tree import TreeSums, let_tree, usable_edges
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import SEED_LIMIT, ranged

_A_GRID = np.exp(np.linspace(np.log(1e-3), np.log(1e3), 241))


def lateness_bound(kappa: np.ndarray, tau: float) -> np.ndarray:
    """g ≥ P(C ≥ τ) per column of path cumulants ``kappa`` (shape ``(4, n)``)."""
    shifted = kappa.copy()
    shifted[0] = shifted[0] - tau
    m1, m2, m3, m4 = moments_from_cumulants(shifted)
    scale = np.sqrt(np.maximum(m2, 1e-300))
    a = scale[:, None] * _A_GRID[None, :]
    g = (m4[:, None] + 4 * a * m3[:, None] + 6 * a ** 2 * m2[:, None] +
         4 * a ** 3 * m1[:, None]) / a ** 4 + 1.0
    return np.minimum(g.min(axis=1), 1.0)


def path_lateness(values: np.ndarray, tau: float, score: str) -> np.ndarray:
    """g per column of path sums ``values``: rows κ₁..κ₄ and Σ log p_e (module docstring)."""
    if score == "markov":
        on_time = 1.0 - lateness_bound(values[:4], tau)
    elif score == "cornish-fisher":
        on_time = on_time_probability(values[:4], tau)
    else:
        raise ValueError(f"fma: score must be 'cornish-fisher' or 'markov', not {score!r}")
    return 1.0 - on_time * np.exp(values[4])


@dataclass
class FmaPlan:
    path: tuple[int, ...]
    bound: float
    rounds: int


@register("fma", "FMA: fixed path minimising a fourth-moment lateness bound, re-planned on closure")
@dataclass
class FMA:
    theta: float = ranged(0.05, 0, 1)
    k1: int = ranged(200, 1)
    k2: int = ranged(200, 1)
    seed: int = ranged(0, 0, SEED_LIMIT)
    p_aware: bool = True
    score: str = "cornish-fisher"
    name: str = field(default="fma", init=False)
    replan_on_reveal: bool = field(default=True, init=False, repr=False)
    _let: CostToGoCache | None = field(default=None, init=False, repr=False)
    _plans: LRU | None = field(default=None, init=False, repr=False)
    _scenario: Scenario | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if not same_costs(self._scenario, scenario):
            self._plans = LRU(4096)
            self._kappa = cumulants(scenario.travel_time.raw_moments(scenario.mu,
                                                                     scenario.sigma, 4))
        self._scenario = scenario
        self._let = same_scenario_cache(self._let, scenario, scenario.mu)
        self._following: dict[int, list[int]] = {}

    def decide(self, obs: Observation) -> int:
        path = self._following.get(obs.robot)
        blocked = not path or int(path[0]) not in obs.choices
        if blocked or (self.replan_on_reveal and obs.knowledge.closed[path].any()):
            k = obs.knowledge
            key = (obs.node, obs.destination, round(obs.remaining, 9),
                   k.revealed_key if self.p_aware else k.closed_key)
            path = list(self._plans.get(key, lambda: self.plan(obs).path))
        self._following[obs.robot] = path[1:]
        return int(path[0])

    def plan(self, obs: Observation) -> FmaPlan:
        """Local search over routing trees from the LET tree (module docstring)."""
        net = obs.scenario.network
        mu = obs.scenario.mu
        closed = obs.knowledge.closed
        usable = usable_edges(net, obs.destination, closed)
        distance = optimistic_table(self._let, obs)
        succ = let_tree(net, mu, distance, usable)
        start = obs.node
        start_edges = obs.choices[np.isfinite(distance[net.head[obs.choices]])]
        if len(start_edges) == 0:
            return FmaPlan((int(obs.choices[0]),), 1.0, 0)
        succ[start] = self._let.best_choice(start_edges, distance)[0]
        rng = np.random.default_rng([self.seed, start, obs.destination])
        log_p = np.zeros(net.num_edges)
        if self.p_aware:
            unknown = obs.knowledge.state == UNKNOWN
            log_p[unknown] = np.log(obs.scenario.p[unknown])
        values = np.vstack([self._kappa, log_p])
        tree = TreeSums(net, succ, values)
        bound = float(path_lateness(tree.total[:, [start]], obs.remaining, self.score)[0])
        rounds = 0
        for rounds in range(1, self.k1 + 1):
            path_nodes = self._path_nodes(net, succ, start, obs.destination)
            v, e = self._moves(net, usable, start, obs.destination, start_edges, path_nodes, succ, tree)
            if len(e) > self.k2:
                pick = rng.choice(len(e), self.k2, replace=False)
                v, e = v[pick], e[pick]
            if len(e) == 0:
                break
            prefix = tree.total[:, [start]] - tree.total[:, v]
            kappa = prefix + values[:, e] + tree.total[:, net.head[e]]
            scores = path_lateness(kappa, obs.remaining, self.score)
            best = int(np.argmin(scores))
            if scores[best] > bound * (1.0 - self.theta) or scores[best] >= bound:
                break
            succ[v[best]] = e[best]
            bound = float(scores[best])
            tree = TreeSums(net, succ, values)
        path = self._path_edges(net, succ, start, obs.destination)
        return FmaPlan(tuple(path), bound, rounds)

    @staticmethod
    def _moves(net, usable: np.ndarray, start: int, destination: int, start_edges: np.ndarray,
               path_nodes: list[int], succ: np.ndarray, tree: TreeSums
               ) -> tuple[np.ndarray, np.ndarray]:
        """Every (v, e = v→w) with v on the path, e ≠ succ[v], w reaching D and v ∉ path(w)."""
        vs, es = [], []
        for v in path_nodes:
            out = start_edges if v == start else net.out_of(v)[usable[net.out_of(v)]]
            out = out[out != succ[v]]
            vs.append(np.full(len(out), v))
            es.append(out)
        v = np.concatenate(vs) if vs else np.zeros(0, dtype=np.int64)
        e = np.concatenate(es) if es else np.zeros(0, dtype=np.int64)
        w = net.head[e]
        ok = (tree.root[w] == destination) & ~tree.passes_through(w, v)
        return v[ok].astype(np.int64), e[ok].astype(np.int64)

    @staticmethod
    def _path_nodes(net, succ: np.ndarray, start: int, destination: int) -> list[int]:
        nodes, v = [], start
        while v != destination and succ[v] >= 0 and len(nodes) <= net.num_nodes:
            nodes.append(v)
            v = int(net.head[succ[v]])
        return nodes

    @staticmethod
    def _path_edges(net, succ: np.ndarray, start: int, destination: int) -> list[int]:
        return [int(succ[v]) for v in FMA._path_nodes(net, succ, start, destination)]


@register("fma-path", "FMA, the paper's fixed path: re-planned only when its next edge is closed")
@dataclass
class FMAPath(FMA):
    name: str = field(default="fma-path", init=False)
    replan_on_reveal: bool = field(default=False, init=False, repr=False)
