"""The exact SOTA dynamic program on a time grid (Prakash 2020, "DOT"; BASELINES.md).

J[i, r] is the probability of reaching destination D from node i within r bins when acting
optimally (the remaining-budget form of the DOT recursion: it does not depend on the robot's
budget, so one table serves every robot heading to D):

    J[D, r] = 1 (r ≥ 0),  J[·, r < 0] = 0,
    J[i, r] = max_{e = (i, j)} Σ_k q_e[k] · J[j, r − k]            (p-blind, the paper's DOT),

or, **p-aware** (the default of ``dot``), with the out-edges of j revealed on arrival at j: J is
the expected best *open* edge. With the values v_e = Σ_k q_e[k]·J[head(e), r − k] of i's
out-edges in decreasing order v_(1) ≥ v_(2) ≥ ... and their open probabilities p_(k)
(known states are p ∈ {0, 1}),

    J[i, r] = Σ_k v_(k) · p_(k) · Π_{l<k} (1 − p_(l)),

which is exact for one robot when no node is revisited (a revisit would find its out-edges
known; the recursion forgets that) and reduces to the max when every p is 0 or 1.

Layers are filled in increasing r (DOT's decreasing order of elapsed time); a layer is one gather
over the flat (edge, bin) entries plus a grouped max, so a table costs O(nnz·L) time and O(|V|·L)
memory. Links with zero-bin mass (costs under δ/2) couple a layer to itself; the layer is then
iterated to its least fixed point. Edges that cannot reach D within L bins even at their cost
floor are pruned first. With numba installed (the ``fast`` extra) the layer loop runs compiled
(:mod:`marvel_sumo.policies.sota_sweep`, the same operations in the same order: identical tables).

The known graph: the zone rule (no path through a zone), blocked (known-closed) edges removed;
unknown uncertain edges are open (p-blind) or open with p_e (p-aware).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from marvel_sumo.engine.knowledge import OPEN, Knowledge
from marvel_sumo.policies.compiled import kernel
from marvel_sumo.policies.lru import LRU
from marvel_sumo.policies.time_grid import BinnedCosts
from marvel_sumo.scenario.model import Scenario

_FIXPOINT_TOL = 1e-13
_AWARE_FIXPOINT_TOL = 1e-6


@dataclass(frozen=True)
class SotaTable:
    """``value[i, r]`` = J[i, r] for r = 0..L (float32); ``used[e]``: e attains the max at some
    (tail, r)."""

    destination: int
    value: np.ndarray
    used: np.ndarray
    kept: np.ndarray | None = None  # the edges the solve window kept (None: not recorded)

    @property
    def horizon(self) -> int:
        return self.value.shape[1] - 1

    @property
    def nbytes(self) -> int:
        return self.value.nbytes + self.used.nbytes

    def edge_value(self, costs: BinnedCosts, edge: int, head: int, r: int) -> float:
        """Σ_k q_e[k]·J[head, r − k]: the on-time probability of taking ``edge`` with r bins left."""
        if r < 0:
            return 0.0
        r = min(r, self.horizon)
        k, q = costs.of(edge)
        if not len(k) or k[0] > r:
            return 0.0
        # k is a run of consecutive bins lo..hi: J[head, r − k] is a reversed slice of the row
        lo = int(k[0])
        count = min(len(k), r - lo + 1)
        row = self.value[head, r - lo - count + 1:r - lo + 1]
        return float(q[:count] @ row[::-1])


def solve_sota(scenario: Scenario, costs: BinnedCosts, destination: int, horizon: int,
               blocked: np.ndarray | None = None, origins: tuple[int, ...] = (),
               p: np.ndarray | None = None, compiled: bool = True) -> SotaTable:
    """Fill J[·, 0..horizon] for ``destination`` with ``blocked`` edges removed.

    ``p`` (per edge, the probability it is open when its tail is reached; None: p-blind) turns
    the max over out-edges into the expected max of the module docstring. ``compiled``: run the
    layer loop with `sota_sweep` when numba is installed (identical tables, much faster).

    With ``origins`` (the robots heading to D start there), only the states a robot can occupy
    are solved: node i at r bins left needs r ≤ horizon − ⌊Σ floor·μ/δ⌋ from the nearest origin,
    so edges and bins outside that window are skipped (J is exact wherever a robot can be).
    """
    net = scenario.network
    n_nodes = net.num_nodes
    keep, to_goal, from_start = solve_window(scenario, costs, destination, horizon, origins,
                                             blocked)
    edges = np.flatnonzero(keep)
    edges = edges[np.argsort(net.tail[edges], kind="stable")]
    n = len(edges)
    position = np.full(net.num_edges, -1)
    position[edges] = np.arange(n)
    entry = np.flatnonzero(keep[costs.edge])
    head_of = net.head[costs.edge[entry]]
    tail_of = net.tail[costs.edge[entry]]
    active_from = costs.k[entry] + to_goal[head_of]
    entry = entry[active_from <= horizon - from_start[tail_of]]
    active_from = (costs.k[entry] + to_goal[net.head[costs.edge[entry]]]).astype(np.int64)
    e_of, k_of, q_of = costs.edge[entry], costs.k[entry], costs.q[entry]
    pad = int(k_of.max()) if len(k_of) else 0
    width = pad + horizon + 1
    flat = np.zeros(n_nodes * width)
    flat[destination * width + pad:(destination + 1) * width] = 1.0
    # links whose cost can round to zero bins couple a layer to itself; keep them apart
    later = _Entries(k_of > 0, active_from, net.head[e_of] * width + pad - k_of, q_of,
                     position[e_of])
    same = _Entries(k_of == 0, active_from, net.head[e_of] * width + pad, q_of, position[e_of])
    tails = net.tail[edges]
    starts = np.flatnonzero(np.r_[True, tails[1:] != tails[:-1]]) if n else \
        np.zeros(0, dtype=np.int64)
    nodes_at = tails[starts] * width + pad
    group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, n]))
    used = np.zeros(n, dtype=bool)
    node_value = _ExpectedMax(starts, n, None if p is None else p[edges])
    # the expected max converges geometrically around zero-bin cycles: stop at float32 precision
    tolerance = _FIXPOINT_TOL if p is None else _AWARE_FIXPOINT_TOL
    if compiled and _compiled_sweep() is not None:
        used = node_value.sweep(flat, horizon, n, n_nodes, tolerance, later, same, nodes_at, group)
    else:
        _sweep(flat, horizon, n, n_nodes, tolerance, later, same, nodes_at, group, node_value,
               used)
    used_mask = np.zeros(net.num_edges, dtype=bool)
    used_mask[edges[used]] = True
    value = flat.reshape(n_nodes, width)[:, pad:].astype(np.float32)  # halves the cache
    return SotaTable(destination=destination, value=value, used=used_mask, kept=keep)


def _compiled_sweep():
    """`sota_sweep.sweep`, or None without numba."""
    return kernel("sota_sweep", "sweep")


def _sweep(flat: np.ndarray, horizon: int, n: int, n_nodes: int, tolerance: float,
           later: "_Entries", same: "_Entries", nodes_at: np.ndarray, group: np.ndarray,
           node_value: "_ExpectedMax", used: np.ndarray) -> None:
    """Layers r = 0..horizon in increasing r, in place on ``flat`` and ``used`` (numpy form;
    `sota_sweep.sweep` is the same loop compiled)."""
    for r in range(horizon + 1 if n else 0):
        total = later.backup(flat, r, n)
        if total is None and not same.count(r):
            continue
        total = np.zeros(n) if total is None else total
        best = node_value(total)
        with_same = total
        for _ in range(n_nodes if same.count(r) else 0):
            flat[nodes_at + r] = best
            with_same = total + same.backup(flat, r, n)
            again = node_value(with_same)
            change = np.abs(again - best).max()
            best = again
            if change <= tolerance:
                break
        flat[nodes_at + r] = best
        used |= (with_same >= best[group] - 1e-12) & (best[group] > 0)


def solve_window(scenario: Scenario, costs: BinnedCosts, destination: int, horizon: int,
                 origins: tuple[int, ...] = (), blocked: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kept edges, floor bins to D, floor bins from the nearest origin): an edge is kept when a
    robot leaving one of ``origins`` with ``horizon`` bins can take it and still reach D."""
    net = scenario.network
    to_goal, _ = scenario.reverse_graph.cost_to_go(costs.min_bin.astype(float), destination,
                                                   blocked)
    from_start = _floor_bins_from(scenario, costs, origins, blocked)
    keep = net.through_edge & (net.tail != destination) & \
        (from_start[net.tail] + costs.min_bin + to_goal[net.head] <= horizon)
    if blocked is not None:
        keep &= ~blocked
    return keep, to_goal, from_start


class _ExpectedMax:
    """Per tail group of the kept edges: max of the values (p-blind) or, p-aware, the expected
    best open edge Σ_k v_(k)·p_(k)·Π_{l<k}(1 − p_(l)); only groups holding an edge with
    0 < p < 1 need the sort, done at once on a padded (groups × out-degree) matrix."""

    def __init__(self, starts: np.ndarray, n: int, p: np.ndarray | None) -> None:
        self.starts = starts
        self.groups = np.zeros(0, dtype=np.int64)
        if p is None or not len(starts):
            return
        ends = np.r_[starts[1:], n]
        group = np.repeat(np.arange(len(starts)), ends - starts)
        uncertain = np.unique(group[(p > 0) & (p < 1)])
        closed = np.unique(group[p <= 0])
        self.groups = np.union1d(uncertain, closed)
        if not len(self.groups):
            return
        width = int((ends - starts)[self.groups].max())
        column = np.arange(width)
        index = starts[self.groups][:, None] + column[None, :]
        valid = column[None, :] < (ends - starts)[self.groups][:, None]
        self.index = np.where(valid, index, 0)
        self.p = np.where(valid, p[self.index], 0.0)
        self.valid = valid
        self.row_offset = (np.arange(len(self.groups)) * width)[:, None]

    def sweep(self, flat: np.ndarray, horizon: int, n: int, n_nodes: int, tolerance: float,
              later: "_Entries", same: "_Entries", nodes_at: np.ndarray, group: np.ndarray
              ) -> np.ndarray:
        """`sota_sweep.sweep` with this rule's arrays (the compiled layer loop)."""
        if len(self.groups):
            index, valid, p = self.index, self.valid, self.p
        else:
            index = np.zeros((0, 1), dtype=np.int64)
            valid, p = np.zeros((0, 1), dtype=bool), np.zeros((0, 1))
        ints = [np.ascontiguousarray(a, dtype=np.int64) for a in (
            later.active_from, later.base, later.position, same.active_from, same.base,
            same.position, self.starts, nodes_at, group, self.groups, index)]
        reals = [np.ascontiguousarray(a, dtype=np.float64) for a in (later.q, same.q, p)]
        return _compiled_sweep()(
            flat, int(horizon), int(n), int(n_nodes), float(tolerance), ints[0], ints[1],
            reals[0], ints[2], ints[3], ints[4], reals[1], ints[5], ints[6], ints[7], ints[8],
            ints[9], ints[10], np.ascontiguousarray(valid, dtype=np.bool_), reals[2])

    def __call__(self, values: np.ndarray) -> np.ndarray:
        best = np.maximum.reduceat(values, self.starts)
        if len(self.groups):
            v = np.where(self.valid, values[self.index], -1.0)
            flat = np.argsort(-v, axis=1, kind="stable") + self.row_offset
            v = v.ravel()[flat]
            p = self.p.ravel()[flat]
            before = np.ones_like(p)
            np.cumprod(1.0 - p[:, :-1], axis=1, out=before[:, 1:])
            best[self.groups] = (np.maximum(v, 0.0) * p * before).sum(axis=1)
        return best


class _Entries:
    """(edge, bin) entries sorted by the first layer where they can matter (``active_from``)."""

    def __init__(self, mask: np.ndarray, active_from: np.ndarray, base: np.ndarray,
                 q: np.ndarray, position: np.ndarray) -> None:
        order = np.argsort(active_from[mask], kind="stable")
        self.active_from = active_from[mask][order]
        self.base, self.q, self.position = base[mask][order], q[mask][order], position[mask][order]

    def count(self, r: int) -> int:
        return int(np.searchsorted(self.active_from, r, side="right"))

    def backup(self, flat: np.ndarray, r: int, n: int) -> np.ndarray | None:
        """Per kept edge: Σ q·J over the active entries at layer r (None when none is active)."""
        m = self.count(r)
        if m == 0:
            return None
        return np.bincount(self.position[:m], self.q[:m] * flat[self.base[:m] + r], minlength=n)


def _floor_bins_from(scenario: Scenario, costs: BinnedCosts, origins: tuple[int, ...],
                     blocked: np.ndarray | None) -> np.ndarray:
    """⌊floor·μ/δ⌋-weighted distance from the nearest origin (zeros when no origins are given)."""
    net = scenario.network
    if not origins:
        return np.zeros(net.num_nodes)
    weight = np.floor(scenario.cost.floor * scenario.mu / costs.grid.delta)
    usable = net.through_edge | np.isin(net.tail, origins)
    if blocked is not None:
        usable &= ~blocked
    graph = sp.csr_matrix((weight[usable], (net.tail[usable], net.head[usable])),
                          shape=(net.num_nodes, net.num_nodes))
    return dijkstra(graph, directed=True, indices=list(origins), min_only=True)


class SotaTables:
    """Per-destination tables, re-solved only when a revealed state changes them.

    p-blind: a closed edge that is nowhere the argmax of its tail's table row cannot change the
    table, so the key is the smallest set of closed edges that the table in use relies on: start
    from no closure and add every closed edge the current table uses, until none is left.
    p-aware (`aware`): a robot's table is solved from its own node and remaining bins, so the
    window (the states it can still occupy) shrinks as it goes; the key is the revealed states it
    relies on (`relied_on`).
    """

    def __init__(self, scenario: Scenario, costs: BinnedCosts, capacity: int,
                 p_aware: bool = False) -> None:
        self.scenario = scenario
        self.costs = costs
        self.p_aware = p_aware
        self._tables: LRU[SotaTable] = LRU(capacity)
        self._effective: LRU[tuple[int, ...]] = LRU(16 * capacity)
        self._windows: LRU[np.ndarray] = LRU(64 * capacity)

    def get(self, destination: int, horizon: int, origins: tuple[int, ...],
            knowledge: Knowledge) -> SotaTable:
        """The table for robots heading to ``destination`` from ``origins`` (see `solve_sota`)."""
        task = (destination, horizon, origins)
        closed = knowledge.closed_key
        effective = self._effective.get((task, closed),
                                        lambda: self._effective_closures(task, closed))
        return self._table(task, effective)

    def aware(self, destination: int, horizon: int, origin: int, knowledge: Knowledge,
              visited: set[int]) -> "AwarePlan":
        """The p-aware table for a robot at ``origin`` with ``horizon`` bins (see `AwarePlan`)."""
        task = (destination, horizon, (origin,))
        window = self._windows.get(task, lambda: solve_window(
            self.scenario, self.costs, destination, horizon, (origin,))[0] &
            (self.scenario.p < 1.0))
        key = relied_on(self.scenario, window, knowledge, visited)

        def make() -> SotaTable:
            p = self.scenario.p.copy()
            for edge, known in key:
                p[edge] = 1.0 if known == OPEN else 0.0
            blocked = p <= 0.0
            return solve_sota(self.scenario, self.costs, destination, horizon,
                              blocked if blocked.any() else None, (origin,), p)
        return AwarePlan(self._tables.get((task, "p", key), make), window, key)

    def _table(self, task: tuple, effective: tuple[int, ...]) -> SotaTable:
        def make() -> SotaTable:
            blocked = None
            if effective:
                blocked = np.zeros(self.scenario.network.num_edges, dtype=bool)
                blocked[list(effective)] = True
            destination, horizon, origins = task
            return solve_sota(self.scenario, self.costs, destination, horizon, blocked, origins)
        return self._tables.get((task, effective), make)

    def _effective_closures(self, task: tuple, closed: tuple[int, ...]) -> tuple[int, ...]:
        effective: tuple[int, ...] = ()
        while True:
            table = self._table(task, effective)
            extra = [e for e in closed if e not in effective and table.used[e]]
            if not extra:
                return effective
            effective = tuple(sorted(effective + tuple(extra)))

    @property
    def tables(self) -> list[SotaTable]:
        return self._tables.values()


@dataclass(frozen=True)
class AwarePlan:
    """A p-aware table, the uncertain edges inside its solve window, and the revealed states
    it was solved with."""

    table: SotaTable
    window: np.ndarray
    key: tuple

    def still_valid(self, scenario: Scenario, knowledge: Knowledge, visited: set[int]) -> bool:
        """True when nothing revealed since changes what the table relies on."""
        if knowledge.revealed_key is self._checked:
            return True
        valid = set(relied_on(scenario, self.window, knowledge, visited)) <= set(self.key)
        if valid:  # the same knowledge object's key only changes on a reveal
            object.__setattr__(self, "_checked", knowledge.revealed_key)
        return valid

    _checked: tuple | None = None


def relied_on(scenario: Scenario, window: np.ndarray, knowledge: Knowledge,
              visited: set[int]) -> tuple:
    """The revealed states a p-aware table uses: every closure inside the window (p = 0), and
    the openings inside it at nodes the robot has not visited. An opening at a node it has been
    to keeps its prior p: the recursion assumes no revisit, and dropping such states lets one
    table serve the whole way (a closure always counts, so a revisit is never planned through
    an edge known closed)."""
    tail = scenario.network.tail
    return tuple((e, state) for e, state in knowledge.revealed_key if window[e] and
                 (state != OPEN or int(tail[e]) not in visited))
