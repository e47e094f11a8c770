"""LET's next step at a node, on plain Python lists: the team rollout's inner loop.

A rollout (`marvel_sumo.marvel.rollout`) moves every robot node by node through a sampled world,
re-planning by LET at each node: the open out-edge e minimising μ_e + d(head of e), d the
least-μ cost-to-go to the target on the graph without the known-closed edges. That choice
depends only on the target, the known-closed set and the node, so it is kept per (target,
known-closed set) and node once made. It is exactly what ``np.argmin`` over the open out-edges
gives: the same float64 sums, ties to the first edge in the node's out-edge order, none (−1)
where no open out-edge leads to the target.

"Open" is "not in the known-closed set": at the node a robot has just reached every out-edge is
known (arriving reveals them), and elsewhere an unknown edge counts as open, as LET assumes.

**A robot whose LET chain ahead is all known-open never changes course** (`fixed_chain`). A
closure the team learns later is of an edge that is unknown now, so not on that chain. Dijkstra
returns, in floating point, the least backward-summed path length d(v) (the sums are monotone),
so closing edges off the chain raises no d along it and lowers none elsewhere: at every node of
the chain its edge stays the first least choice. The rollout then follows the chain without
re-planning, and builds no new tree for that robot.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from marvel_sumo.engine.knowledge import CLOSED, UNKNOWN
from marvel_sumo.policies.expert import ToGoCache, ToGoTree
from marvel_sumo.policies.lru import LRU

_INF = float("inf")


class LetSteps:
    """LET's steps toward one target with one known-closed set, made on demand.

    Attributes:
        tree: the least-μ tree (`ToGoTree`); its own path ahead (``next_edge``) decides when a
            robot's route is fixed, and its Σσ² scores it then.
    """

    def __init__(self, tree: ToGoTree, lists: "NetLists") -> None:
        self.tree = tree
        self._lists = lists
        self._to_go = tree.mu.tolist()
        self._made: dict[int, tuple[int, int, float]] = {}

    def step(self, node: int, state: list[int]) -> tuple[int, int, float]:
        """LET's edge out of ``node``, its head, and μ_e + d(head) (−1, −1, inf: none).
        ``state`` must hold this step's known-closed set as CLOSED (the rollout's does)."""
        made = self._made.get(node)
        if made is None:
            lists, to_go = self._lists, self._to_go
            made = (-1, -1, _INF)
            for e in lists.out[node]:
                if state[e] != CLOSED:
                    head = lists.head[e]
                    total = lists.mu[e] + to_go[head]
                    if total < made[2]:
                        made = (e, head, total)
            self._made[node] = made
        return made

    @cached_property
    def _next_edge(self) -> list[int]:
        return self.tree.next_edge.tolist()

    @cached_property
    def _next_node(self) -> list[int]:
        return self.tree.next_node.tolist()

    def first_unknown(self, node: int, state: list[int]) -> int:
        """The first unknown edge in ``state`` on the tree's path from ``node`` (−1: none)."""
        next_edge, next_node = self._next_edge, self._next_node
        edge = next_edge[node]
        taken = 0
        while edge >= 0 and taken <= len(next_edge):
            if state[edge] == UNKNOWN:
                return edge
            node = next_node[node]
            edge = next_edge[node]
            taken += 1
        return -1

    def after(self, node: int) -> int:
        """The next node on the tree's path from ``node``."""
        return self._next_node[node]

    def fixed_chain(self, node: int, target: int, state: list[int]) -> dict[int, int] | None:
        """LET's edge at each node from ``node`` to ``target`` when none of them is unknown in
        ``state`` (the route no later closure can change; module docstring), else None."""
        chain: dict[int, int] = {}
        while node != target:
            edge, head, _ = self.step(node, state)
            if edge < 0 or state[edge] == UNKNOWN or node in chain:
                return None
            chain[node] = edge
            node = head
        return chain


class NetLists:
    """A scenario's network as the rollout's inner loop reads it (plain lists): out-edges per
    node, each edge's head, μ and σ, which nodes are zones."""

    def __init__(self, scenario) -> None:
        net = scenario.network
        self.out = [net.out_of(v).tolist() for v in range(net.num_nodes)]
        self.head = net.head.tolist()
        self.mu = scenario.mu.tolist()
        self.sigma = scenario.sigma.tolist()
        self.is_zone = net.is_zone.tolist()


class LetStepsCache:
    """`LetSteps` by (target, known-closed set) over a `ToGoCache`'s trees (bounded LRU).

    A rollout meets the same few closed sets again and again, in world after world, so the
    cache holds as many as about 2²³ node entries allow (8066 on Winnipeg's 1040 nodes, about
    0.9 GB when full; at least 1024): on one Winnipeg scout episode that halved the Dijkstra runs
    (47,800 against 91,800 with 1024) and cut its time by a third.
    """

    def __init__(self, tables: ToGoCache, capacity: int | None = None) -> None:
        self.tables = tables
        self.lists = NetLists(tables.scenario)
        nodes = tables.scenario.network.num_nodes
        self._steps: LRU[LetSteps] = LRU(capacity or max(1024, 2 ** 23 // nodes))
        self._num_edges = len(tables.scenario.mu)

    def get(self, target: int, closed_key: tuple[int, ...]) -> LetSteps:
        return self._steps.get((target, closed_key), lambda: self._make(target, closed_key))

    def _make(self, target: int, closed_key: tuple[int, ...]) -> LetSteps:
        state = np.zeros(self._num_edges, dtype=np.int8)
        state[list(closed_key)] = CLOSED
        return LetSteps(self.tables.tree(target, closed_key, state), self.lists)
