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

Choices of ours (BASELINES.md leaves them open): ζ = 1; P = 2 × the largest finite LET
cost-to-go to D on the known graph (a stranded robot costs more than any route); initial moments
from the LET cost-to-go. The rounds are Jacobi sweeps (every list re-sorted against the previous
moments); on small networks they settle in a few rounds, on Winnipeg about 20 of 1040 nodes keep
swapping entries through cycles and the search stops at MaxIt.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import CLOSED, OPEN, Knowledge
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.routing_tree import dead_end_penalty, usable_edges
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged


@dataclass(frozen=True)
class DecisionLists:
    """Per node, its out-edges in list order (``lists[i]``), the moments, and convergence."""

    lists: dict[int, np.ndarray]
    mean: np.ndarray
    second: np.ndarray
    rounds: int
    converged: bool


def solve_lists(scenario: Scenario, destination: int, knowledge: Knowledge, distance: np.ndarray,
                zeta: float, theta: float, max_it: int) -> DecisionLists:
    """Iterate list sorting and moment evaluation (module docstring) for one destination."""
    net = scenario.network
    m = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 2)
    c1, c2 = m[1], m[2]
    p = np.where(knowledge.state == OPEN, 1.0,
                 np.where(knowledge.state == CLOSED, 0.0, scenario.p))
    edges = np.flatnonzero(usable_edges(net, destination, knowledge.closed))
    penalty = dead_end_penalty(distance)
    mean = np.where(np.isfinite(distance), distance, penalty)
    second = mean ** 2
    mean[destination] = second[destination] = 0.0
    tails = net.tail[edges]
    order = None
    rounds, converged = 0, False
    for rounds in range(1, max_it + 1):
        head = net.head[edges]
        var = np.maximum(c2[edges] - c1[edges] ** 2 + second[head] - mean[head] ** 2, 0.0)
        score = c1[edges] + mean[head] + zeta * np.sqrt(var)
        new_order = np.lexsort((edges, score, tails))
        same_lists = order is not None and np.array_equal(new_order, order)
        order = new_order
        e, t = edges[order], tails[order]
        first = np.r_[True, t[1:] != t[:-1]] if len(e) else np.zeros(0, dtype=bool)
        group_start = np.maximum.accumulate(np.where(first, np.arange(len(e)), 0))
        closed_before = _grouped_exclusive_cumprod(1.0 - p[e], group_start)
        w = p[e] * closed_before
        h = net.head[e]
        new_mean = np.full(net.num_nodes, penalty)
        new_second = np.full(net.num_nodes, penalty ** 2)
        nodes = t[first]
        none_open = np.multiply.reduceat(1.0 - p[e], np.flatnonzero(first)) if len(e) else \
            np.zeros(0)
        new_mean[nodes] = np.add.reduceat(w * (c1[e] + mean[h]), np.flatnonzero(first)) + \
            none_open * penalty
        new_second[nodes] = np.add.reduceat(
            w * (c2[e] + 2 * c1[e] * mean[h] + second[h]), np.flatnonzero(first)) + \
            none_open * penalty ** 2
        new_mean[destination] = new_second[destination] = 0.0
        change = float(np.abs(new_mean - mean).max())
        mean, second = new_mean, new_second
        if same_lists and change <= theta:
            converged = True
            break
    e, t = edges[order], tails[order]
    starts = np.flatnonzero(np.r_[True, t[1:] != t[:-1]]) if len(e) else np.zeros(0, dtype=int)
    lists = {int(t[s]): e[s:end] for s, end in zip(starts, np.r_[starts[1:], len(e)])}
    return DecisionLists(lists, mean, second, rounds, converged)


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
    name: str = field(default="ddp", init=False)
    _let: CostToGoCache | None = field(default=None, init=False, repr=False)
    _solved: LRU | None = field(default=None, init=False, repr=False)
    _scenario: Scenario | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if not same_costs(self._scenario, scenario):
            self._solved = LRU(4096)
            m = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 2)
            self._c1, self._c2 = m[1], m[2]
        self._scenario = scenario
        self._let = same_scenario_cache(self._let, scenario, scenario.mu)

    def lists(self, obs: Observation) -> DecisionLists:
        k = obs.knowledge
        table = self._let.table(obs.destination, ("closed", k.closed_key),
                                k.closed if k.closed_key else None)
        return self._solved.get((obs.destination, k.revealed_key), lambda: solve_lists(
            obs.scenario, obs.destination, k, table, self.zeta, self.theta, self.max_it))

    def decide(self, obs: Observation) -> int:
        """The first open edge of the node's list (at an origin zone: the best-scored choice)."""
        choices = obs.choices
        if len(choices) == 1:
            return int(choices[0])
        solved = self.lists(obs)
        listed = solved.lists.get(obs.node)
        if listed is not None:
            open_listed = listed[np.isin(listed, choices)]
            if len(open_listed):
                return int(open_listed[0])
        head = obs.scenario.network.head[choices]
        var = np.maximum(self._c2[choices] - self._c1[choices] ** 2 + solved.second[head] -
                         solved.mean[head] ** 2, 0.0)
        score = self._c1[choices] + solved.mean[head] + self.zeta * np.sqrt(var)
        return int(choices[np.lexsort((choices, score))[0]])
