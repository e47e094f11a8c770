"""DDP — dual dynamic programming for the mean–std CTP (Guo et al. 2022; ϑ = 0.1, MaxIt = 200).

Every node keeps an ordered decision list of its out-edges; at a node the robot takes the first
listed edge that is open. Under the lists, the cost-to-go C_i has moments

    E[C_i]  = Σ_k w_k·(E[c_k] + E[C_{j_k}]) + w_∅·P,
    E[C_i²] = Σ_k w_k·(E[c_k²] + 2·E[c_k]·E[C_{j_k}] + E[C_{j_k}²]) + w_∅·P²,

with w_k = p_k·Π_{l<k}(1 − p_l) the chance that entry k is the first open one, w_∅ = Π_l (1 − p_l)
the chance that all are closed (penalty P), and link moments from the engine's truncated-normal
costs. Each entry is scored by mean + ζ·std of c_k + C_{j_k}; lists are re-sorted by score and the
moments re-evaluated, until the lists stop changing and no mean moves by more than ϑ time units,
or MaxIt rounds. Known edge states enter as p ∈ {0, 1}: the lists are re-solved on every reveal
(keyed by the revealed states; cached across episodes).

ζ is **tied to the budget** (``zeta_from_budget``, default True): the mean–std score is the
normal-approximation quantile, and the route maximising P(C ≤ τ) ≈ Φ((τ − m)/s) is the one
minimising m + ζ·s at ζ = (τ − m)/s of that route itself (the budget's z-score). So at a
robot's decision ζ is found by fixed-point iteration ζ ← (τ − E[C_i])/std(C_i) under the lists
solved with ζ (from ζ = ``zeta``, at most 4 steps, rounded to 0.25 so lists are shared across
episodes), once per robot and episode, at its first decision (its budget at its origin: the
robot's risk attitude; re-finding it at every reveal would cost four list solves per reveal). ζ is kept in [0, 3]: below the mean the
z-score is negative, and with ζ < 0 the score rewards spread, which a loop adds — on Winnipeg
the lists then cycle and the robots wander until the time bound (measured: J 0.00 against
0.44 at ζ = 1), so a budget at or below the mean gets the risk-neutral ζ = 0.
``--set zeta_from_budget=false`` keeps the fixed ``zeta`` (1).

Other choices of ours (BASELINES.md leaves them open): P = 2 × the largest finite LET cost-to-go
to D on the known graph (a stranded robot costs more than any route); initial moments from the
LET cost-to-go. The rounds are Jacobi sweeps (every list re-sorted against the previous moments);
on small networks they settle in a few rounds, on Winnipeg about 20 of 1040 nodes keep swapping
entries through cycles and the search stops at MaxIt. Every solve that stops at MaxIt without
settling is counted in ``DDP.unsettled`` (and logged once per scenario as a warning).

With numba installed (the ``fast`` extra) the rounds of solves over 256 edges or more run
compiled (`ddp_rounds.iterate`: the same floating-point operations in the same order, identical
lists and moments; ~4× faster on Winnipeg); smaller solves run the numpy loop `_rounds`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from marvel_sumo.engine.knowledge import CLOSED, OPEN, Knowledge
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.compiled import kernel
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.routing_tree import dead_end_penalty, usable_edges
from marvel_sumo.policies.sota_table import relied_on
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_LOG = logging.getLogger(__name__)
_ZETA_STEP = 0.25
_ZETA_RANGE = (0.0, 3.0)
_ZETA_ROUNDS = 4
_COMPILED_FROM = 256  # edges: smaller solves run the numpy rounds (no numba import)


@dataclass(frozen=True)
class DecisionLists:
    """Per node, its out-edges in list order (``lists[i]``), the moments, and convergence."""

    lists: dict[int, np.ndarray]
    mean: np.ndarray
    second: np.ndarray
    rounds: int
    converged: bool


def solve_lists(scenario: Scenario, destination: int, knowledge: Knowledge, distance: np.ndarray,
                zeta: float, theta: float, max_it: int, window: np.ndarray | None = None,
                p: np.ndarray | None = None) -> DecisionLists:
    """Iterate list sorting and moment evaluation (module docstring) for one destination;
    with ``window`` (an edge mask) only the lists of those edges are solved; ``p`` overrides
    the open probabilities the knowledge gives."""
    net = scenario.network
    m = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 2)
    c1, c2 = m[1], m[2]
    if p is None:
        p = np.where(knowledge.state == OPEN, 1.0,
                     np.where(knowledge.state == CLOSED, 0.0, scenario.p))
    usable = usable_edges(net, destination, knowledge.closed)
    edges = np.flatnonzero(usable if window is None else usable & window)
    penalty = dead_end_penalty(distance)
    mean = np.where(np.isfinite(distance), distance, penalty)
    second = mean ** 2
    mean[destination] = second[destination] = 0.0
    tails, head = net.tail[edges], net.head[edges]
    link_c1, link_c2 = c1[edges], c2[edges]
    link_var = link_c2 - link_c1 ** 2
    rounds_of = _compiled_rounds() if len(edges) >= _COMPILED_FROM else None
    order, mean, second, rounds, converged = (rounds_of or _rounds)(
        edges, tails, head, link_c1, link_c2, link_var, p[edges], mean, second, penalty,
        destination, zeta, theta, max_it)
    e, t = edges[order], tails[order]
    starts = np.flatnonzero(np.r_[True, t[1:] != t[:-1]]) if len(e) else np.zeros(0, dtype=int)
    lists = {int(t[s]): e[s:end] for s, end in zip(starts, np.r_[starts[1:], len(e)])}
    return DecisionLists(lists, mean, second, rounds, converged)



def _rounds(edges: np.ndarray, tails: np.ndarray, head: np.ndarray, c1: np.ndarray,
            c2: np.ndarray, link_var: np.ndarray, p_edge: np.ndarray, mean: np.ndarray,
            second: np.ndarray, penalty: float, destination: int, zeta: float, theta: float,
            max_it: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, bool]:
    """The rounds of `solve_lists` (numpy form; `ddp_rounds.iterate` is the same loop
    compiled): arrays indexed like ``edges``; returns (order, mean, second, rounds, converged)."""
    order = None
    rounds, converged = 0, False
    for rounds in range(1, max_it + 1):
        var = np.maximum(link_var + second[head] - mean[head] ** 2, 0.0)
        score = c1 + mean[head] + zeta * np.sqrt(var)
        new_order = np.lexsort((edges, score, tails))
        same_lists = order is not None and np.array_equal(new_order, order)
        order = new_order
        if not same_lists:  # the list weights depend on the order only: kept while it holds
            t = tails[order]
            first = np.r_[True, t[1:] != t[:-1]] if len(order) else np.zeros(0, dtype=bool)
            group_start = np.maximum.accumulate(np.where(first, np.arange(len(order)), 0))
            pe = p_edge[order]
            w = pe * _grouped_exclusive_cumprod(1.0 - pe, group_start)
            h = head[order]
            nodes, starts = t[first], np.flatnonzero(first)
            none_open = np.multiply.reduceat(1.0 - pe, starts) if len(order) else np.zeros(0)
            c1e, c2e = c1[order], c2[order]
        new_mean = np.full(len(mean), penalty)
        new_second = np.full(len(mean), penalty ** 2)
        if len(order):
            new_mean[nodes] = np.add.reduceat(w * (c1e + mean[h]), starts) + none_open * penalty
            new_second[nodes] = np.add.reduceat(
                w * (c2e + 2 * c1e * mean[h] + second[h]), starts) + none_open * penalty ** 2
        new_mean[destination] = new_second[destination] = 0.0
        change = float(np.abs(new_mean - mean).max())
        mean, second = new_mean, new_second
        if same_lists and change <= theta:
            converged = True
            break
    return order, mean, second, rounds, converged


def _compiled_rounds():
    """`ddp_rounds.iterate`, or None without numba."""
    return kernel("ddp_rounds", "iterate")


def budget_window(scenario: Scenario, destination: int, origins: tuple[int, ...],
                  budget: float) -> np.ndarray:
    """Edges a robot leaving one of ``origins`` can take and still reach D within ``budget`` at
    the cost floor (floor·μ per link): the lists elsewhere never matter to an on-time arrival."""
    net = scenario.network
    weight = scenario.cost.floor * scenario.mu
    to_goal, _ = scenario.reverse_graph.cost_to_go(weight, destination)
    usable = net.through_edge | np.isin(net.tail, origins)
    graph = sp.csr_matrix((weight[usable], (net.tail[usable], net.head[usable])),
                          shape=(net.num_nodes, net.num_nodes))
    from_start = dijkstra(graph, directed=True, indices=list(origins), min_only=True)
    return from_start[net.tail] + weight + to_goal[net.head] <= budget * (1 + 1e-9)


def _grouped_exclusive_cumprod(values: np.ndarray, group_start: np.ndarray) -> np.ndarray:
    """Per entry, the product of the earlier entries of its group (1 for a group's first)."""
    is_zero = values <= 0
    logs = np.log(np.where(is_zero, 1.0, values))
    log_before = np.cumsum(logs) - logs
    zeros_before = np.cumsum(is_zero) - is_zero
    log_before = log_before - log_before[group_start]
    zeros_before = zeros_before - zeros_before[group_start]
    return np.where(zeros_before > 0, 0.0, np.exp(log_before))


@register("ddp", "DDP: ordered decision lists scored by mean + zeta*std, re-solved on reveal")
@dataclass
class DDP:
    theta: float = ranged(0.1, 0)
    max_it: int = ranged(200, 1)
    zeta: float = ranged(1.0, 0)
    zeta_from_budget: bool = True
    name: str = field(default="ddp", init=False)
    unsettled: int = field(default=0, init=False)
    solves: int = field(default=0, init=False)
    loops_broken: int = field(default=0, init=False)
    _let: CostToGoCache | None = field(default=None, init=False, repr=False)
    _solved: LRU | None = field(default=None, init=False, repr=False)
    _scenario: Scenario | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if not same_costs(self._scenario, scenario):
            self._solved = LRU(4096)
            m = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 2)
            self._c1, self._c2 = m[1], m[2]
            self._warned = False
            self._windows: dict[tuple, np.ndarray] = {}
        self._scenario = scenario
        self._let = same_scenario_cache(self._let, scenario, scenario.mu)
        self._zeta: dict[tuple, float] = {}

    def lists(self, obs: Observation, zeta: float | None = None) -> DecisionLists:
        """The lists for the robot's destination and knowledge, at ``zeta`` (default: the
        robot's budget-tied ζ, or the fixed one)."""
        k = obs.knowledge
        if zeta is None:
            zeta = self.robot_zeta(obs)
        table = self._let.table(obs.destination, ("closed", k.closed_key),
                                k.closed if k.closed_key else None)
        window = self._window(obs)
        # what the lists rely on: closures in the window, and openings at nodes not yet visited
        # (an opening behind the robot keeps its prior p: its list there is never used again
        # unless it turns back, and one solve then serves every episode knowing the same ahead)
        revealed = relied_on(obs.scenario, window, k, set(obs.path))
        return self._solved.get((obs.destination, revealed, zeta),
                                lambda: self._solve(obs, k, table, zeta, window, revealed))

    def _window(self, obs: Observation) -> np.ndarray:
        """`budget_window` of the robots heading to this destination (cached per team)."""
        robots = [r for r in obs.scenario.robots if r.destination == obs.destination]
        origins = tuple(sorted({r.origin for r in robots}))
        budget = max(r.budget for r in robots)
        key = (obs.destination, origins, budget)
        found = self._windows.get(key)
        if found is None:
            found = self._windows[key] = budget_window(obs.scenario, obs.destination, origins,
                                                       budget)
        return found

    def _solve(self, obs: Observation, k, table: np.ndarray, zeta: float,
               window: np.ndarray, revealed: tuple) -> DecisionLists:
        p = obs.scenario.p.copy()
        p[k.closed] = 0.0
        for edge, known in revealed:
            p[edge] = 1.0 if known == OPEN else 0.0
        solved = solve_lists(obs.scenario, obs.destination, k, table, zeta, self.theta,
                             self.max_it, window, p)
        self.solves += 1
        if not solved.converged:
            self.unsettled += 1
            if not self._warned:
                self._warned = True
                _LOG.warning("ddp: decision lists toward node %d did not settle in %d rounds "
                             "on %s (counted in DDP.unsettled)", obs.destination, self.max_it,
                             obs.scenario.name)
        return solved

    def robot_zeta(self, obs: Observation) -> float:
        """ζ for this robot now: the fixed ``zeta``, or the budget's z-score fixed point."""
        if not self.zeta_from_budget:
            return float(self.zeta)
        key = obs.robot
        found = self._zeta.get(key)
        if found is not None:
            return found
        zeta, seen = float(self.zeta), set()
        for _ in range(_ZETA_ROUNDS):
            seen.add(zeta)
            solved = self.lists(obs, zeta)
            mean = solved.mean[obs.node]
            std = np.sqrt(max(solved.second[obs.node] - mean ** 2, 0.0))
            z = (obs.remaining - mean) / std if std > 0 else float(self.zeta)
            z = float(np.clip(np.round(z / _ZETA_STEP) * _ZETA_STEP, *_ZETA_RANGE)) + 0.0
            if z in seen:
                zeta = z
                break
            zeta = z
        self._zeta[key] = zeta
        return zeta

    def decide(self, obs: Observation) -> int:
        """The first open edge of the node's list (at an origin zone: the best-scored choice).

        Guard: lists that did not settle (or, with ζ < 0, lists where the spread of a loop pays)
        can cycle; the first listed open edge whose head the robot has not visited is taken
        instead, and each such step is counted in ``loops_broken``."""
        choices = obs.choices
        if len(choices) == 1:
            return int(choices[0])
        solved = self.lists(obs)
        listed = solved.lists.get(obs.node)
        if listed is not None:
            open_listed = listed[np.isin(listed, choices)]
            if len(open_listed):
                fresh = open_listed[~np.isin(obs.scenario.network.head[open_listed], obs.path)]
                if len(fresh) and fresh[0] != open_listed[0]:
                    self.loops_broken += 1
                return int(fresh[0] if len(fresh) else open_listed[0])
        head = obs.scenario.network.head[choices]
        var = np.maximum(self._c2[choices] - self._c1[choices] ** 2 + solved.second[head] -
                         solved.mean[head] ** 2, 0.0)
        score = self._c1[choices] + solved.mean[head] + self.robot_zeta(obs) * np.sqrt(var)
        return int(choices[np.lexsort((choices, score))[0]])
