"""What each agent observes: a fixed-size, documented `gymnasium.spaces.Dict` over the graph.

The network never changes within a scenario, so the graph is given as fixed arrays rather than a
variable-size `gymnasium.spaces.Graph` (any learner can flatten it; a graph network reads
``edge_index`` like PyTorch Geometric's). For agent i (robot i, budget T_i), with N nodes, E edges
and D the largest out-degree:

``"node"`` float32 (N, 6), per node:
    0 ``here``: 1 at the node robot i last reached (where it decides, when it decides);
    1 ``next``: 1 at the head of the edge it is on (all 0 while it stands at a node);
    2 ``destination``: 1 at its destination;
    3 ``teammates_here``: how many other robots still under way last reached this node / K;
    4 ``teammates_destination``: how many other robots still under way head here / K;
    5 ``zone``: 1 at a TNTP zone node (a source or sink only; no path passes through it).
``"edge"`` float32 (E, 6), per edge e = (u, v):
    0 ``mu``: μ_e / T_i;  1 ``sigma``: σ_e / T_i;  2 ``p``: the traversal probability p_e;
    3 ``open``, 4 ``closed``, 5 ``unknown``: the team's knowledge of e (one-hot; the reveal rule).
``"edge_index"`` int64 (2, E): tails (row 0) and heads (row 1) of the edges, by edge index.
``"robot"`` float32 (4,): ``slack`` (T_i − t)/T_i, ``elapsed`` t/T_i, ``weight`` λ_i, and
    ``deciding`` (1 when this agent acts at this step), where t is robot i's elapsed time (its
    arrival time once it arrived).
``"out_edges"`` int64 (D,): the out-edges of the node robot i last reached, in the order actions
    index them, padded with -1.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import ARRIVED, FAILED, TeamView
from marvel_sumo.scenario.model import Scenario

NODE_FEATURES = ("here", "next", "destination", "teammates_here", "teammates_destination", "zone")
EDGE_FEATURES = ("mu", "sigma", "p", "open", "closed", "unknown")
ROBOT_FEATURES = ("slack", "elapsed", "weight", "deciding")


def max_out_degree(scenario: Scenario) -> int:
    """D: the size of every agent's action space."""
    net = scenario.network
    return max(len(net.out_of(u)) for u in range(net.num_nodes))


def observation_space(scenario: Scenario) -> spaces.Dict:
    """The space of :func:`observe` (the same for every agent of ``scenario``)."""
    net = scenario.network
    n, e, d = net.num_nodes, net.num_edges, max_out_degree(scenario)
    inf = np.float32(np.inf)
    return spaces.Dict({
        "node": spaces.Box(0.0, 1.0, (n, len(NODE_FEATURES)), np.float32),
        "edge": spaces.Box(0.0, inf, (e, len(EDGE_FEATURES)), np.float32),
        "edge_index": spaces.Box(0, max(n - 1, 0), (2, e), np.int64),
        "robot": spaces.Box(np.array([-inf, 0.0, 0.0, 0.0], np.float32),
                            np.array([inf, inf, 1.0, 1.0], np.float32), dtype=np.float32),
        "out_edges": spaces.Box(-1, max(e - 1, 0), (d,), np.int64),
    })


def out_edges(scenario: Scenario, node: int) -> np.ndarray:
    """The out-edges of ``node`` in action order, padded with -1 to length D."""
    padded = np.full(max_out_degree(scenario), -1, dtype=np.int64)
    edges = scenario.network.out_of(node)
    padded[:len(edges)] = edges
    return padded


class Observer:
    """Builds agents' observations; keeps the parts that never change within a scenario."""

    def __init__(self, scenario: Scenario) -> None:
        net = scenario.network
        self.scenario = scenario
        self.edge_index = np.stack([net.tail, net.head]).astype(np.int64)
        self.zone = np.asarray(net.is_zone, dtype=np.float32)
        self.degree = max_out_degree(scenario)
        self._out = np.stack([out_edges(scenario, u) for u in range(net.num_nodes)]) \
            if net.num_nodes else np.zeros((0, self.degree), np.int64)

    def out_edges(self, node: int) -> np.ndarray:
        return self._out[node]

    def observe(self, robot: int, knowledge: Knowledge, team: TeamView, now: float,
                deciding: bool) -> dict[str, np.ndarray]:
        """Robot ``robot``'s observation at time ``now`` (the layout in the module docstring)."""
        s = self.scenario
        me = s.robots[robot]
        k = len(s.robots)
        node = np.zeros((s.network.num_nodes, len(NODE_FEATURES)), np.float32)
        node[team.node[robot], 0] = 1.0
        if team.next_node[robot] >= 0:
            node[team.next_node[robot], 1] = 1.0
        node[me.destination, 2] = 1.0
        for j, other in enumerate(s.robots):
            if j != robot and team.status[j] not in (ARRIVED, FAILED):
                node[team.node[j], 3] += 1.0 / k
                node[other.destination, 4] += 1.0 / k
        node[:, 5] = self.zone
        edge = np.zeros((s.network.num_edges, len(EDGE_FEATURES)), np.float32)
        edge[:, 0] = s.mu / me.budget
        edge[:, 1] = s.sigma / me.budget
        edge[:, 2] = s.p
        edge[:, 3] = knowledge.state == OPEN
        edge[:, 4] = knowledge.state == CLOSED
        edge[:, 5] = knowledge.state == UNKNOWN
        t = float(team.since[robot]) if team.status[robot] in (ARRIVED, FAILED) else float(now)
        robot_features = np.array([(me.budget - t) / me.budget, max(t, 0.0) / me.budget,
                                   me.weight, float(deciding)], np.float32)
        return {"node": node, "edge": edge, "edge_index": self.edge_index.copy(),
                "robot": robot_features, "out_edges": self._out[team.node[robot]].copy()}
