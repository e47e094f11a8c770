"""DOT — the exact single-robot SOTA policy on a time grid (Prakash 2020; BASELINES.md).

``dot``: the adaptive policy. At node i with τ left (r = ⌊τ/δ⌋ bins), take the open out-edge
maximising Σ_k q_e[k]·J[j, r − k] (see :mod:`marvel_sumo.policies.sota_table`); the table of the
robot's destination serves every robot heading there and is re-solved only when a revealed
state changes it. Ties, and hopeless states (every value 0, e.g. already late), go to the least
expected time.

``p_aware`` (default True): J is the expected best open out-edge of a node whose unknown
out-edges are revealed on arrival (the p_e of the scenario; exact for one robot without
revisits). ``--set p_aware=false`` is the paper's DOT, where unknown edges count as open.
A p-aware table is solved from the robot's node for its remaining bins (rounded up to an eighth
of the horizon, so tables are shared across episodes), on the states it can still reach in
time, and kept while no revealed state it relies on changes
(:func:`marvel_sumo.policies.sota_table.relied_on`): a teammate's reveal ahead, or a closure.

``dot-path``: the paper's fixed-path form. At the origin, follow the policy U from (O, r) with
each link's *mean* cost (r ← r − round(E[c_e]/δ)) to get a path, then drive it; re-plan the same
way from the current node only when a closure on the rest of the path is revealed.

Costs are split between neighbouring bins so that every link keeps its mean
(``binning="split"``; ``"nearest"``, the first landing's rounding, biases the maximisation
towards links that round down: :mod:`marvel_sumo.policies.time_grid`).

Grid: δ = max(0.01, T_max/500) — the paper's 0.01 time units where that stays under 500 bins,
budget-relative otherwise (:mod:`marvel_sumo.policies.time_grid`): illustrative δ = 0.01,
SiouxFalls ≈ 0.09 (budgets ≈ 40 in 0.01 h), Winnipeg ≈ 0.03. A table is |V|·(L + 1) float32
values: 0.05 MB on SiouxFalls, 4 MB on Winnipeg; at most ``cache_tables`` are kept (p-blind), or
as many as fit in ``cache_mb`` (p-aware, which keys tables by node and knowledge ahead).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.observation import Observation
from marvel_sumo.network.paths import follow_path
from marvel_sumo.policies.base import register
from marvel_sumo.policies.let import optimistic_table
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.sota_table import AwarePlan, SotaTable, SotaTables
from marvel_sumo.policies.time_grid import BINNINGS, BinnedCosts, TimeGrid, horizons
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_TIE = 1e-12
_HORIZON_STEPS = 8  # p-aware tables are solved for the remaining bins rounded up to H/8


@register("dot", "DOT: exact SOTA dynamic program on a time grid, adaptive, re-solved on closure")
@dataclass
class DOT:
    delta: float = ranged(0.01, 0, low_open=True)
    max_bins: int = ranged(500, 1)
    cache_tables: int = ranged(32, 1)
    p_aware: bool = True
    cache_mb: float = ranged(256.0, 0, low_open=True)
    binning: str = ranged("split", choices=BINNINGS)
    name: str = field(default="dot", init=False)
    _tables: SotaTables | None = field(default=None, init=False, repr=False)
    _let: CostToGoCache | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        grid = TimeGrid.for_scenario(scenario, self.delta, self.max_bins)
        self._horizon = horizons(scenario, grid)
        old = self._tables
        if old is None or not same_costs(old.scenario, scenario) or old.costs.grid != grid or \
                old.costs.max_bin < max(h for h, _ in self._horizon.values()) or \
                old.p_aware != self.p_aware or old.scenario.p is not scenario.p or \
                old.costs.binning != self.binning:
            costs = BinnedCosts(scenario, grid, max(h for h, _ in self._horizon.values()),
                                self.binning)
            table_mb = scenario.network.num_nodes * (costs.max_bin + 1) * 4 / 2 ** 20
            capacity = self.cache_tables
            if self.p_aware:  # one table per (node, bins, knowledge ahead): keep many
                capacity = max(capacity, int(self.cache_mb / max(table_mb, 1e-6)))
            self._tables = SotaTables(scenario, costs, capacity, self.p_aware)
        self._grid = grid
        self._let = same_scenario_cache(self._let, scenario, scenario.mu)
        self._current: dict[int, AwarePlan] = {}

    def table(self, obs: Observation) -> SotaTable:
        horizon, origins = self._horizon[obs.destination]
        if not self.p_aware:
            return self._tables.get(obs.destination, horizon, origins, obs.knowledge)
        visited = set(obs.path)
        plan = self._current.get(obs.robot)
        if plan is not None and plan.still_valid(obs.scenario, obs.knowledge, visited):
            return plan.table
        plan = self.plan(obs.destination, obs.node, self._grid.bins(obs.remaining),
                         obs.knowledge, visited)
        self._current[obs.robot] = plan
        return plan.table

    def prepare(self, scenario: Scenario) -> None:
        """Solve every robot's plan from its origin now, before the episode's first decision
        (p-aware only; the same plan the first decision would solve, so decisions do not
        change: it moves the largest table solve out of the decision's latency)."""
        if not self.p_aware:
            return
        knowledge = Knowledge(scenario.p)
        for j, robot in enumerate(scenario.robots):
            self._current[j] = self.plan(robot.destination, robot.origin,
                                         self._grid.bins(robot.budget), knowledge,
                                         {robot.origin})

    def plan(self, destination: int, node: int, r: int, knowledge, visited: set[int]
             ) -> AwarePlan:
        """The p-aware plan of a robot at ``node`` heading to ``destination`` with r ≥ 0 bins
        left (solved for r rounded up to an eighth of the horizon, so plans are shared)."""
        horizon, _ = self._horizon[destination]
        step = max(1, horizon // _HORIZON_STEPS)
        bins = min(horizon, step * max(1, -(-(r + 1) // step)))
        return self._tables.aware(destination, bins, node, knowledge, visited)

    @property
    def grid(self) -> TimeGrid:
        return self._grid

    @property
    def costs(self) -> BinnedCosts:
        return self._tables.costs

    def edge_values(self, obs: Observation, edges: np.ndarray, r: int) -> np.ndarray:
        """The on-time probability of each of ``edges`` (out-edges of ``obs.node``) with r bins."""
        return self.table_values(self.table(obs), edges, r)

    def table_values(self, table: SotaTable, edges: np.ndarray, r: int) -> np.ndarray:
        """Σ_k q_e[k]·J[head(e), r − k] of each of ``edges`` by ``table`` with r bins left."""
        head = self._tables.scenario.network.head
        r = min(r, table.horizon)
        return np.array([table.edge_value(self._tables.costs, int(e), int(head[e]), r)
                         for e in edges])

    def best_edge(self, obs: Observation, edges: np.ndarray, r: int,
                  values: np.ndarray | None = None) -> int:
        """The edge of ``edges`` with the highest value (``values``, when already computed);
        ties and all-zero go to the LET choice."""
        if values is None:
            values = self.edge_values(obs, edges, r)
        best = values.max()
        top = edges[values >= best - _TIE] if best > 0 else edges
        return self._let.best_choice(top, optimistic_table(self._let, obs))[0]

    def choose(self, obs: Observation) -> tuple[np.ndarray, int]:
        """The on-time probability of each of ``obs.choices`` and the edge DOT takes."""
        r = self._grid.bins(obs.remaining)
        values = self.edge_values(obs, obs.choices, r)
        return values, self.best_edge(obs, obs.choices, r, values)

    def decide(self, obs: Observation) -> int:
        if len(obs.choices) == 1:
            return int(obs.choices[0])
        return self.choose(obs)[1]


@register("dot-path", "DOT, the paper's fixed-path form: follow U with mean costs, re-plan on closure")
@dataclass
class DOTPath(DOT):
    name: str = field(default="dot-path", init=False)
    _plans: LRU | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        old = self._tables
        super().reset(scenario, seed)
        if self._plans is None or self._tables is not old:
            self._plans = LRU(4096)
            self._mean = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 1)[1]
        self._following: dict[int, list[int]] = {}

    def decide(self, obs: Observation) -> int:
        path = self._following.get(obs.robot)
        closed = obs.knowledge.closed
        if not path or int(path[0]) not in obs.choices or closed[path].any():
            r = self._grid.bins(obs.remaining)
            k = obs.knowledge
            key = (obs.node, obs.destination, r, k.revealed_key if self.p_aware else k.closed_key)
            path = list(self._plans.get(key, lambda: self._plan(obs, r)))
        self._following[obs.robot] = path[1:]
        return int(path[0])

    def _plan(self, obs: Observation, r: int) -> tuple[int, ...]:
        """U followed from (node, r) with mean link costs; LET once the table says hopeless."""
        net = obs.scenario.network
        closed = obs.knowledge.closed
        node, edges, path = obs.node, obs.choices, []
        while node != obs.destination and len(path) <= net.num_nodes:
            values = self.edge_values(obs, edges, r) if len(edges) else np.zeros(0)
            if not len(values) or values.max() <= 0:
                rest = follow_path(net, obs.scenario.mu, optimistic_table(self._let, obs), node,
                                   obs.destination, closed)
                path.extend(rest if rest or node != obs.node else [self.best_edge(obs, edges, r)])
                break
            e = self.best_edge(obs, edges, r)
            path.append(e)
            r -= int(np.rint(self._mean[e] / self._grid.delta))
            node = int(net.head[e])
            edges = net.out_of(node)
            edges = edges[~closed[edges]]
        return tuple(path)
