"""HOP — hindsight optimisation (BASELINES.md).

At a decision with τ left, score each open out-edge e = (i, j) by the fraction of N sampled
scenarios in which c_e + (realised shortest time from j to D) ≤ τ, and take the best (ties: the
least mean of that sum). A scenario draws every unknown uncertain edge open with probability p_e
(revealed edges keep their revealed state) and every link cost from the engine's cost model.

The N scenarios are drawn once per episode from the policy's own generator, seeded by
``reset(seed)`` — never from the engine's world — and serve every decision of the episode: each
revealed state only overrides the scenarios' draw for that edge, so they stay consistent with the
knowledge. Shortest times in all N scenarios are one scipy Dijkstra on N disjoint copies of the
reversed network (``min_only`` over the N destination copies), recomputed when the knowledge
changes, for the scenarios where an edge whose state changed is tight only (`HOP._moved`: on
a slack edge the times cannot change). HOP never values gathering information: it assumes it
will know everything after one step.

With numba installed (the ``fast`` extra) the times come from `hop_dijkstra`: a compiled
Dijkstra per scenario for the first solve of an episode, and after reveals an exact repair of
the previous times (closings, then openings) instead of a re-solve; the numbers are scipy's bit
for bit (`tests/test_hop_dijkstra.py`). Only the revealed edges' columns of the draws are
re-compared after a reveal (the draws differ from the knowledge nowhere else).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from marvel_sumo.engine.knowledge import CLOSED, OPEN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.compiled import kernel
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_HOP_STREAM = 7001


class ScenarioCopies:
    """N disjoint copies of the reversed network in one CSR matrix (slots as `ReverseGraph`)."""

    def __init__(self, scenario: Scenario, copies: int) -> None:
        net = scenario.network
        # the reverse graph's matrix of edge indices tells which edge sits in which slot
        template = scenario.reverse_graph.matrix(np.arange(net.num_edges, dtype=float) + 1.0)
        self.slot_edge = template.data.astype(np.int64) - 1
        slots, n = len(self.slot_edge), net.num_nodes
        offsets = np.arange(copies)[:, None]
        self.indices = (template.indices[None, :] + n * offsets).ravel()
        self.indptr = np.r_[(template.indptr[:-1][None, :] + slots * offsets).ravel(),
                            slots * copies]
        self.shape = (n * copies, n * copies)
        self.copies, self.nodes = copies, n
        self.template_indptr = template.indptr.astype(np.int64)
        self.template_indices = template.indices.astype(np.int64)
        self.out_slot = np.argsort(self.template_indices, kind="stable")  # slots by tail
        self.out_ptr = np.r_[0, np.cumsum(np.bincount(self.template_indices, minlength=n))]

    def distances(self, weight: np.ndarray, destination: int) -> np.ndarray:
        """Shortest time to ``destination`` from every node in every copy: shape ``(N, |V|)``.

        ``weight`` may hold fewer rows than there are copies: the first ``len(weight)`` copies
        are used (the copies are disjoint, so a subset gives the same distances)."""
        m = len(weight)
        slots = len(self.slot_edge)
        data = weight[:, self.slot_edge].ravel()
        graph = sp.csr_matrix((data, self.indices[:m * slots],
                               self.indptr[:m * self.nodes + 1]),
                              shape=(m * self.nodes, m * self.nodes))
        sources = destination + self.nodes * np.arange(m)
        return dijkstra(graph, directed=True, indices=sources, min_only=True).reshape(
            m, self.nodes)


def _compiled_dijkstra():
    """The `hop_dijkstra` module, or None without numba."""
    return kernel("hop_dijkstra")


@register("hop", "hindsight optimisation: sampled scenarios consistent with the knowledge")
@dataclass
class HOP:
    samples: int = ranged(64, 1)
    name: str = field(default="hop", init=False)
    _copies: ScenarioCopies | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if self._copies is None or self._network is not scenario.network or \
                self._copies.copies != self.samples:
            self._copies = ScenarioCopies(scenario, self.samples)
            self._network = scenario.network
            self._in_template = np.zeros(scenario.network.num_edges, dtype=bool)
            self._in_template[self._copies.slot_edge] = True
        rng = np.random.default_rng([int(seed), _HOP_STREAM])
        n, edges = self.samples, scenario.network.num_edges
        self._open_draw = rng.random((n, edges)) < scenario.p[None, :]
        self._cost = scenario.travel_time.quantile(scenario.mu[None, :], scenario.sigma[None, :],
                                                   rng.random((n, edges)))
        self._distance: dict[tuple, np.ndarray] = {}
        self._last: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def distances(self, obs: Observation) -> np.ndarray:
        """(N, |V|) realised shortest times to the robot's destination in each scenario."""
        k = obs.knowledge
        key = (obs.destination, k.revealed_key)
        found = self._distance.get(key)
        if found is None:
            state = k.state.copy()
            last = self._last.get(obs.destination)
            if last is None:
                is_open = np.where(state == OPEN, True,
                                   np.where(state == CLOSED, False, self._open_draw))
                rows = np.arange(self.samples)
                found = np.empty((self.samples, obs.scenario.network.num_nodes))
                self._solve(found, rows, is_open, obs.destination)
            else:  # only the scenarios whose open states the reveals changed are re-solved
                last_state, last_open, last_found = last
                edges = np.flatnonzero(state != last_state)  # a draw differs only where revealed
                is_open = last_open.copy()
                is_open[:, edges] = np.where(state[edges] == OPEN, True,
                                             np.where(state[edges] == CLOSED, False,
                                                      self._open_draw[:, edges]))
                rows = np.flatnonzero((is_open[:, edges] != last_open[:, edges]).any(axis=1))
                found = last_found.copy()
                rows = rows[self._moved(obs.scenario, rows, edges, is_open, last_open,
                                        last_found)]
                self._update(found, rows, edges, is_open, last_open, obs.destination)
            self._last[obs.destination] = (state, is_open, found)
            self._distance[key] = found
        return found

    def _solve(self, found: np.ndarray, rows: np.ndarray, is_open: np.ndarray,
               destination: int) -> None:
        """found[rows] = the shortest times of those scenarios, solved from scratch."""
        if not len(rows):
            return
        compiled = _compiled_dijkstra()
        if compiled is None:
            weight = np.where(is_open[rows], self._cost[rows], np.inf)
            found[rows] = self._copies.distances(weight, destination)
            return
        c = self._copies
        solved = np.empty((len(rows), c.nodes))
        compiled.distances(c.template_indptr, c.template_indices, c.slot_edge, self._cost,
                           is_open, rows, int(destination), solved)
        found[rows] = solved

    def _update(self, found: np.ndarray, rows: np.ndarray, edges: np.ndarray,
                is_open: np.ndarray, last_open: np.ndarray, destination: int) -> None:
        """found[rows] (the times under ``last_open``) updated to the times under ``is_open``
        (they differ on ``edges`` only): `hop_dijkstra.repair`, the same numbers as `_solve`."""
        if not len(rows):
            return
        compiled = _compiled_dijkstra()
        if compiled is None:
            self._solve(found, rows, is_open, destination)
            return
        c, net = self._copies, self._network
        solved = np.ascontiguousarray(found[rows])
        compiled.repair(c.template_indptr, c.template_indices, c.slot_edge, c.out_ptr,
                        c.out_slot, net.tail, net.head, self._in_template, self._cost, is_open,
                        last_open, rows, edges.astype(np.int64), int(destination), solved)
        found[rows] = solved

    def _moved(self, scenario: Scenario, rows: np.ndarray, edges: np.ndarray,
               is_open: np.ndarray, last_open: np.ndarray, before: np.ndarray) -> np.ndarray:
        """Per scenario of ``rows``: whether its shortest times can change (the open states
        differ from ``last_open`` on ``edges`` only). They cannot when
        every edge whose state changed is slack there, c_e + d(head) > d(tail) (d the times
        before): a slack edge is on no shortest path, so closing it changes nothing, and
        opening it improves nothing (Bellman's condition still holds everywhere). Dijkstra's
        times are minima over c_e + d(head) of the in-edges, so a re-solve would return the
        same numbers; ties count as tight and are re-solved."""
        if not len(rows):
            return np.zeros(0, dtype=bool)
        net = scenario.network
        row, column = np.nonzero(is_open[rows][:, edges] != last_open[rows][:, edges])
        edge = edges[column]
        if not self._in_template[edge].all():
            keep = self._in_template[edge]
            row, edge = row[keep], edge[keep]
        sample = rows[row]
        via = self._cost[sample, edge] + before[sample, net.head[edge]]
        at_tail = before[sample, net.tail[edge]]
        slack = via > at_tail + 1e-9 * np.maximum(np.abs(at_tail), 1.0)
        slack &= np.isfinite(at_tail)
        moved = np.zeros(len(rows), dtype=bool)
        moved[row[~slack]] = True
        return moved

    def decide(self, obs: Observation) -> int:
        choices = obs.choices
        if len(choices) == 1:
            return int(choices[0])
        head = obs.scenario.network.head[choices]
        total = self._cost[:, choices] + self.distances(obs)[:, head]
        on_time = (total <= obs.remaining).mean(axis=0)
        finite = np.isfinite(total)
        count = finite.sum(axis=0)
        mean = np.where(count > 0, np.where(finite, total, 0.0).sum(axis=0) /
                        np.maximum(count, 1), np.inf)
        best = np.lexsort((mean, -on_time))[0]
        return int(choices[best])
