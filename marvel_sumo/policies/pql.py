"""PQL — practical Q-learning for SOTA (Cao et al. 2020; α = 1e-3, K = 5, 2·10⁴ iterations).

Q(e, r) ≈ the probability of arriving on time when taking link e = (i, j) at i with r bins left
(the grid of :mod:`marvel_sumo.policies.time_grid`, here at most ``max_bins`` = 200 bins), then
acting greedily. The state space is pruned as the method's name says: only the links of the K
least-μ loopless paths (Yen) from the planning node to D on the known graph. Updates

    Q(e, r) ← Q(e, r) + α·(y − Q(e, r)),  y = 1 if j = D and r' ≥ 0, 0 if r' < 0, else
    max_{e' out of j} Q(e', r'),  r' = r − bin(c), c a sampled traversal of e,

are applied to every (e, r) at each iteration from one sampled cost per link (synchronous
Q-learning with a generative model: every state–action is visited, so the ε-greedy exploration of
the original is not needed). For speed, ``block`` consecutive iterations use the greedy values of
the block's start (exactly the per-iteration rule when ``block = 1``; the lag changes Q by O(α·block)).
A sampled cost is split between its neighbouring bins at random (stochastic rounding,
``binning="split"``: unbiased, the sampled form of DOT's split pmf); ``"nearest"`` rounds, which
favours links that round down (:mod:`marvel_sumo.policies.time_grid`).
Warm start: Q(e, r) = Φ((rδ − μ_e − d_j)/√(σ_e² + s_j²)), d_j and s_j² the mean and variance of
the LET path from j.

**p-aware** (``p_aware``, default True; ``--set p_aware=false`` is the paper's form, where
unknown edges are open): each simulated traversal also samples the closures, every unknown link
open with its p_e (known states are p ∈ {0, 1}), and the target's max runs over the sampled-open
out-links of j only — the closures a robot meets on arrival at j. Q then estimates the expected
best open continuation, the fixed point of p-aware DOT on the pruned links.

With numba installed (the ``fast`` extra) the iterations run compiled
(:mod:`marvel_sumo.policies.pql_learn`, the same operations in the same order: identical Q).

Tables are keyed by (destination, planning node, known closures, and p-aware the revealed states
of the table's links) and cached across episodes; a robot re-plans from its node when a closure
on its table's links is revealed. The training generator is seeded by ``seed`` and the key, so a
table never depends on the episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np
from scipy.special import ndtr

from marvel_sumo.engine.knowledge import CLOSED, OPEN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.compiled import kernel
from marvel_sumo.policies.let import optimistic_table
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.reliable import k_shortest_edge_paths
from marvel_sumo.policies.routing_tree import TreeSums, let_tree, usable_edges
from marvel_sumo.policies.time_grid import BINNINGS, TimeGrid, horizons
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import SEED_LIMIT, ranged


@dataclass(frozen=True)
class QTable:
    """Q over the pruned links: ``q[row[e], r]`` for r = 0..L."""

    edges: np.ndarray
    q: np.ndarray
    row: dict[int, int]

    def value(self, edge: int, r: int) -> float:
        if r < 0 or edge not in self.row:
            return 0.0
        return float(self.q[self.row[edge], min(r, self.q.shape[1] - 1)])


def pruned_links(scenario: Scenario, graph: nx.DiGraph, source: int, destination: int,
                 closed: np.ndarray, k: int) -> np.ndarray:
    """The links of the K least-μ loopless paths from ``source`` on the known graph, sorted."""
    paths = k_shortest_edge_paths(scenario, graph, source, destination, closed, k)
    return np.unique(np.concatenate(paths)) if paths else np.zeros(0, dtype=np.int64)


def train_q(scenario: Scenario, graph: nx.DiGraph, grid: TimeGrid, horizon: int,
            destination: int, source: int, closed: np.ndarray, distance: np.ndarray, k: int,
            alpha: float, iterations: int, block: int, rng: np.random.Generator,
            p: np.ndarray | None = None, edges: np.ndarray | None = None,
            compiled: bool = True, binning: str = "split") -> QTable:
    """Q-learning on the links of the K shortest paths from ``source`` (module docstring).

    ``p``: per network edge, the probability it is open when reached (None: p-blind);
    ``edges``: the pruned links when already known (`pruned_links`); ``compiled``: run the
    iterations with `pql_learn` when numba is installed (identical tables, much faster);
    ``binning``: a sampled cost's bin, ``"split"`` (stochastic rounding, unbiased: c = (k + f)·δ
    is bin k + 1 with probability f, from a uniform drawn after the others) or ``"nearest"``.
    """
    net = scenario.network
    if edges is None:
        edges = pruned_links(scenario, graph, source, destination, closed, k)
    if not len(edges):
        return QTable(np.zeros(0, dtype=np.int64), np.zeros((0, horizon + 1)), {})
    edges = edges[np.argsort(net.tail[edges], kind="stable")]
    nodes = np.unique(np.r_[net.tail[edges], net.head[edges]])
    local = {int(v): i for i, v in enumerate(nodes)}
    head = np.array([local[int(v)] for v in net.head[edges]])
    tails = net.tail[edges]
    starts = np.flatnonzero(np.r_[True, tails[1:] != tails[:-1]])
    tail_rows = np.array([local[int(v)] for v in tails[starts]])
    goal = local[destination]
    q = _warm_start(scenario, grid, edges, distance, closed, destination, np.arange(horizon + 1))
    mu, sigma = scenario.mu[edges], scenario.sigma[edges]
    p_links = None if p is None else p[edges]
    uncertain = p_links is not None and bool(((p_links > 0) & (p_links < 1)).any())
    if uncertain:
        # the tail groups holding an unknown link, padded to (groups × out-degree)
        ends = np.r_[starts[1:], len(edges)]
        group_of = np.repeat(np.arange(len(starts)), ends - starts)
        u_groups = np.unique(group_of[(p_links > 0) & (p_links < 1)])
        degree = int((ends - starts)[u_groups].max())
        slot = starts[u_groups][:, None] + np.arange(degree)[None, :]
        in_group = slot < ends[u_groups][:, None]
        slot = np.where(in_group, slot, 0)
        u_row = np.full(len(nodes), -1)
        u_row[tail_rows[u_groups]] = np.arange(len(u_groups))
        to_u = np.flatnonzero(u_row[head] >= 0)  # links whose head decides among unknown links
    decay = (1.0 - alpha) ** np.arange(block - 1, -1, -1)
    # every block's draws in the generator's order (costs, then closures), costs at once
    u_cost = np.empty((iterations, len(edges)))
    is_open = np.empty((iterations, len(edges)), dtype=bool) if uncertain else None
    for first in range(0, iterations, block):
        last = min(first + block, iterations)
        rng.random(out=u_cost[first:last])
        if uncertain:
            is_open[first:last] = rng.random((last - first, len(edges))) < p_links[None, :]
    scaled = scenario.travel_time.quantile(mu[None, :], sigma[None, :], u_cost) / grid.delta
    del u_cost
    if binning == "split":
        below = np.floor(scaled)
        all_bins = (below + (rng.random(scaled.shape) < scaled - below)).astype(np.int64)
    else:
        all_bins = np.rint(scaled).astype(np.int64)
    del scaled
    p_open = np.ones(len(edges), dtype=bool) if p_links is None else p_links > 0
    if not uncertain:
        is_open = np.zeros((0, len(edges)), dtype=bool)
        slot = in_group = np.zeros((0, 1), dtype=np.int64)
        u_row, to_u = np.full(len(nodes), -1), np.zeros(0, dtype=np.int64)
    learn = _compiled_learn() if compiled else None
    q = (learn or _learn)(q, all_bins, is_open, alpha * decay, (1.0 - alpha) ** block,
                          (1.0 - alpha) ** (iterations - block * ((iterations - 1) // block)),
                          head, tail_rows, starts, goal, p_open, slot, in_group.astype(bool),
                          u_row, to_u, len(nodes), horizon)
    return QTable(edges, q, {int(e): i for i, e in enumerate(edges)})


def _learn(q: np.ndarray, all_bins: np.ndarray, is_open: np.ndarray, decay: np.ndarray,
           scale: float, last_scale: float, head: np.ndarray, tail_rows: np.ndarray,
           starts: np.ndarray, goal: int, p_open: np.ndarray, slot: np.ndarray,
           in_group: np.ndarray, u_row: np.ndarray, to_u: np.ndarray, n_nodes: int,
           horizon: int) -> np.ndarray:
    """The block iterations of `train_q` (numpy form; `pql_learn.learn` is the same loop
    compiled). ``decay`` = α·(1 − α)^(block−1..0); ``scale`` = (1 − α)^block (``last_scale``
    for the last block); ``is_open`` has no rows when no link is uncertain."""
    iterations, block = len(all_bins), len(decay)
    width = horizon + 2  # column 0 is "late" (r < 0), column r + 1 is r bins left
    r = np.arange(horizon + 1)
    uncertain = len(is_open) > 0
    u_width = len(slot) * width
    head_base = head * width
    done = 0
    while done < iterations:
        b = min(block, iterations - done)
        bins = all_bins[done:done + b]
        value = np.zeros((n_nodes, width))
        value[tail_rows, 1:] = np.maximum.reduceat(np.where(p_open[:, None], q, 0.0), starts,
                                                   axis=0)
        value[goal, 1:] = 1.0
        weights = decay[-b:]
        # Σ_i w_i·value[head, r − bins_i + 1] grouped by bin (`_binned_backup`)
        target = _binned_backup(value.ravel(), head_base, bins, weights, horizon)
        if uncertain:
            # one closure draw per iteration: at a head with unknown out-links the max runs
            # over the links open in that draw only
            opened = is_open[done:done + b][:, slot] & in_group
            u_value = np.zeros((b, len(slot), width))
            u_value[:, :, 1:] = np.where(opened[..., None], q[slot][None], 0.0).max(axis=2)
            sample = np.arange(b)[:, None, None] * u_width
            column = np.maximum(r[None, None, :] - bins[:, to_u, None] + 1, 0)
            # Σ_i in sample order (a sum over axis 0 is sequential, unlike a BLAS product)
            target[to_u, :] = (weights[:, None, None] * u_value.ravel()[
                sample + u_row[head[to_u]][None, :, None] * width + column]).sum(axis=0)
        q = (scale if b == block else last_scale) * q + target
        done += b
    return q


def _compiled_learn():
    """`pql_learn.learn`, or None without numba."""
    return kernel("pql_learn", "learn")


def _binned_backup(flat_value: np.ndarray, head_base: np.ndarray, bins: np.ndarray,
                   weights: np.ndarray, horizon: int) -> np.ndarray:
    """Σ_i weights[i]·V[head_e, r − bins[i, e] + 1] for every link e and r = 0..horizon.

    ``V`` is ``flat_value`` viewed as rows of width horizon + 2 (column 0 is "late", 0), the
    rows at ``head_base``. A block's samples fall in few distinct bins per link, so the sum is
    taken over each link's weighted bin histogram H[e, k] = Σ_{i: bins[i, e] = k} weights[i]
    (the same terms as the per-sample sum, grouped); bins past the horizon are late and drop.
    """
    n = bins.shape[1]
    width = horizon + 2
    key = np.arange(n)[None, :] * width + np.minimum(bins, horizon + 1)
    hist = np.bincount(key.ravel(), np.repeat(weights, n), minlength=n * width)
    hist = hist.reshape(n, width)[:, :horizon + 1]
    entry = np.flatnonzero(hist)
    out = np.zeros((n, horizon + 1))
    if not len(entry):
        return out
    link, k = np.divmod(entry, horizon + 1)
    r = np.arange(horizon + 1)
    column = np.maximum(r[None, :] - k[:, None] + 1, 0)
    terms = hist.ravel()[entry][:, None] * flat_value[head_base[link][:, None] + column]
    np.add.at(out, link, terms)  # in entry order (bins ascending), as `pql_learn` adds them
    return out


def _warm_start(scenario: Scenario, grid: TimeGrid, edges: np.ndarray, distance: np.ndarray,
                closed: np.ndarray, destination: int, r: np.ndarray) -> np.ndarray:
    """Φ((rδ − μ_e − d_j)/√(σ_e² + s_j²)) along the LET tree from each link's head."""
    net = scenario.network
    succ = let_tree(net, scenario.mu, distance, usable_edges(net, destination, closed))
    spread = TreeSums(net, succ, (scenario.sigma ** 2)[None, :]).total[0]
    h = net.head[edges]
    mean = scenario.mu[edges] + distance[h]
    std = np.sqrt(scenario.sigma[edges] ** 2 + spread[h])
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (r[None, :] * grid.delta - mean[:, None]) / std[:, None]
    step = (r[None, :] * grid.delta >= mean[:, None]).astype(float)
    q = np.where(std[:, None] > 0, ndtr(z), step)
    return np.where(np.isfinite(mean)[:, None], q, 0.0)


@register("pql", "PQL: Q-learning of on-time probability on the K shortest paths' links")
@dataclass
class PQL:
    alpha: float = ranged(1e-3, 0, 1, low_open=True)
    k: int = ranged(5, 1)
    iterations: int = ranged(20_000, 1)
    delta: float = ranged(0.01, 0, low_open=True)
    max_bins: int = ranged(200, 1)
    block: int = ranged(50, 1)
    seed: int = ranged(0, 0, SEED_LIMIT)
    p_aware: bool = True
    binning: str = ranged("split", choices=BINNINGS)
    name: str = field(default="pql", init=False)
    _let: CostToGoCache | None = field(default=None, init=False, repr=False)
    _tables: LRU | None = field(default=None, init=False, repr=False)
    _scenario: Scenario | None = field(default=None, init=False, repr=False)
    _grid: TimeGrid | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        grid = TimeGrid.for_scenario(scenario, self.delta, self.max_bins)
        if not same_costs(self._scenario, scenario) or grid != self._grid:
            self._tables = LRU(256)
            self._links = LRU(1024)
            self._graph = scenario.network.to_networkx(scenario.mu)
        self._grid = grid
        self._horizon = horizons(scenario, grid)
        self._scenario = scenario
        self._let = same_scenario_cache(self._let, scenario, scenario.mu)
        self._robot_table: dict[int, QTable] = {}

    def table(self, obs: Observation) -> QTable:
        """The robot's current table; a new one from its node when a closure touches it."""
        table = self._robot_table.get(obs.robot)
        closed = obs.knowledge.closed
        if table is None or closed[table.edges].any() or \
                not any(int(e) in table.row for e in obs.choices):
            k = obs.knowledge
            horizon = self._horizon[obs.destination][0]
            links = self._links.get((obs.destination, obs.node, k.closed_key), lambda: pruned_links(
                obs.scenario, self._graph, obs.node, obs.destination, closed, self.k))
            p = None
            key = (obs.destination, obs.node, horizon, k.closed_key)
            if self.p_aware:
                # openings at nodes the robot has visited keep their prior p (no revisit is
                # planned; Q of a node's own links does not depend on their p), so one table
                # serves every episode that reaches this node knowing the same ahead of it
                net = obs.scenario.network
                ahead = ~np.isin(net.tail, obs.path)
                p = np.where((k.state == OPEN) & ahead, 1.0,
                             np.where(k.state == CLOSED, 0.0, obs.scenario.p))
                key += tuple(int(e) for e in links if k.state[e] == OPEN and
                             obs.scenario.p[e] < 1.0 and ahead[e])
            rng = np.random.default_rng([self.seed, obs.destination, obs.node, *k.closed_key,
                                         *key[4:]])
            table = self._tables.get(key, lambda: train_q(
                obs.scenario, self._graph, self._grid, horizon, obs.destination, obs.node,
                closed, optimistic_table(self._let, obs), self.k, self.alpha, self.iterations,
                self.block, rng, p, links, binning=self.binning))
            self._robot_table[obs.robot] = table
        return table

    def decide(self, obs: Observation) -> int:
        choices = obs.choices
        if len(choices) == 1:
            return int(choices[0])
        table = self.table(obs)
        r = self._grid.bins(obs.remaining)
        values = np.array([table.value(int(e), r) for e in choices])
        best = values.max()
        top = choices[values >= best - 1e-12] if best > 0 else choices
        return self._let.best_choice(top, optimistic_table(self._let, obs))[0]
