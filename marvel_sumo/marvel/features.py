"""What the MARVEL network sees at one decision (paper §IV-A, extended).

Node features, per node v, for the deciding robot i at time t (``NODE_FEATURES`` names them):
the adaptive embedding (paper §IV-A) ‖ ego position ‖ ego destination ‖ other robots' positions ‖
other robots' destinations (paper §IV-A: λ-weighted sums over the teammates) — and what the
authors' code never gave its policy: the robots' weights and remaining-time slack,

    z_i(v) = (T_i − t − μ_togo,i(v)) / σ_togo,i(v)     (via the least-μ path from v),

as S(z)·P (its on-time surrogate, P the chance the path's unknown edges are open), the cost-to-go
μ_togo/T_i, the teammates' planned paths (λ-weighted), the information at v (the binary entropy
of v's unknown out-edges) and the part of it on a teammate's path.

Edge features, per directed link and its reverse (messages flow both ways): μ/T_i, σ/T_i, p, the
known state (unknown / open / closed one-hot) and a direction flag. Times are divided by the
deciding robot's budget T_i so one network serves every budget.

Choice features, per allowed out-edge e = (u, w): μ_e/T_i, σ_e/T_i, the robot's surrogate S(z)·P
through e, z/4, whether e is the LET choice, and the information/teammate terms of w.

Scout features (per choice e = (u, w), added for team exploration on real networks): for the
most promising unknown edges x = (a, b) on teammates' routes (at most ``SCOUT_EDGES``, ranked
by λ_j·(1 − p_x)), the value to teammate j of learning early that x is closed,

    g_x = λ_j · (1 − p_x) · max(0, V_j(best route avoiding x, now) − V_j(its route to a, then
          the best way around x))                      (V: the on-time surrogate S(z)·P),

the lead ℓ_x(e) = (t_j(a) − t_i(a via e)) / T_i of the deciding robot over j at a (how early
the reveal comes), and the deciding robot's own cost of passing a, c_x(e) = λ_i · (V_i(e, then
LET) − V_i(e, then a, then LET)). The choice features are ``scout_gain`` = max_x g_x·S(ℓ/0.05),
``scout_lead`` = ℓ of that x and ``scout_cost`` = c of that x.

DOT features (per choice, added so the network can see what a p-aware planner sees): the
robot's own on-time probability through e when it acts optimally alone with every unknown edge
open with its p_e, revealed on arrival — the p-aware DOT value Σ_k q_e[k]·J[w, r − k]
(`marvel_sumo.policies.sota_table`) — as ``dot_value``, and ``dot_choice`` = 1 for DOT's pick.
They cost one DOT table per robot and knowledge ahead (cached). A checkpoint's card lists the
features it was trained with; the builder serves exactly those (older cards: without these).

Receptive field: after L message-passing layers the representation of the current node u and of
its out-neighbours depends only on the nodes within L + 1 hops of u, so the graph handed to the
network is the subgraph induced by that ball — the same result as the whole network, at a cost
that does not grow with it (what makes Winnipeg decisions fast). The graph-wide context is the
mean node feature vector over *all* nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import torch
from torch_geometric.utils import add_self_loops

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation
from marvel_sumo.policies.dot import DOT
from marvel_sumo.policies.expert import ToGoCache, on_time_surrogate, path_value, robot_state
from marvel_sumo.scenario.model import Scenario

NODE_FEATURES = ("ego_here", "ego_destination", "others_here", "others_destination",
                 "ego_surrogate", "ego_slack", "ego_cost_to_go", "others_path", "reveal_entropy",
                 "reveal_for_others", "ego_weight", "others_surrogate")
EDGE_FEATURES = ("mu", "sigma", "p", "unknown", "open", "closed", "forward")
CHOICE_FEATURES = ("mu", "sigma", "surrogate", "slack", "let_choice", "reveal_entropy",
                   "reveal_for_others", "scout_gain", "scout_lead", "scout_cost",
                   "dot_value", "dot_choice")
#: Unknown teammate edges the scout features look at, per decision.
SCOUT_EDGES = 3
_CAP = 3.0  # cost-to-go in budgets, capped (unreachable nodes get the cap)


@dataclass
class DecisionInput:
    """Tensors of one decision: a graph plus the current node and the choices to score."""

    x: torch.Tensor            # [n, F] node features of the ball around the current node
    edge_index: torch.Tensor   # [2, m] links of the ball, their reverses and a self-loop per
    #                            node (local indices; GATConv's own loops, added once here)
    edge_attr: torch.Tensor    # [m, len(EDGE_FEATURES)] (a self-loop's: the mean of its
    #                            node's incoming links', GATConv's fill_value="mean")
    current: int               # the node the robot stands on (local index)
    choice_heads: torch.Tensor  # [C] head node of each choice (local indices)
    choice_attr: torch.Tensor  # [C, len(CHOICE_FEATURES)]
    context: torch.Tensor      # [F] mean node features over the whole network


def binary_entropy(p: np.ndarray) -> np.ndarray:
    """H(p) = −p log p − (1 − p) log(1 − p), 0 at p ∈ {0, 1}."""
    q = np.clip(p, 1e-12, 1 - 1e-12)
    return np.where((p > 0) & (p < 1), -(q * np.log(q) + (1 - q) * np.log(1 - q)), 0.0)


class FeatureBuilder:
    """Builds `DecisionInput` for observations on one network (static parts precomputed)."""

    def __init__(self, scenario: Scenario, embedding, hops: int,
                 tables: ToGoCache | None = None,
                 choice_features: tuple[str, ...] = CHOICE_FEATURES,
                 dot_bins: int = DOT.max_bins
                 ) -> None:
        net = scenario.network
        unknown = sorted(set(choice_features) - set(CHOICE_FEATURES))
        if unknown:
            raise ValueError(f"unknown choice features {unknown}")
        self.choice_features = tuple(choice_features)
        self._choice_columns = [CHOICE_FEATURES.index(f) for f in choice_features]
        self.scenario = scenario
        self.embedding = embedding
        self.hops = hops
        self.tables = tables if tables is not None and tables.serves(scenario) else \
            ToGoCache(scenario)
        self._source = np.concatenate([net.tail, net.head])
        self._target = np.concatenate([net.head, net.tail])
        self._adjacency = sp.csr_matrix((np.ones(len(self._source), dtype=bool),
                                         (self._target, self._source)),
                                        shape=(net.num_nodes, net.num_nodes))
        self._entropy = binary_entropy(scenario.p)
        self._forward = np.concatenate([np.ones(net.num_edges), np.zeros(net.num_edges)])
        # the DOT features' planner; a coarser grid (``dot_bins``, the card's) solves faster
        self._dot = DOT(max_bins=dot_bins) if "dot_value" in choice_features or \
            "dot_choice" in choice_features else None
        self._dot_serves: Scenario | None = None

    def reset(self, scenario: Scenario, seed: int) -> None:
        """A new episode of ``scenario``: the embedding of the team's destinations with nothing
        revealed, and the DOT features' tables (they depend on the budgets), computed now, as
        the first decision would, so that work is not in its latency."""
        self.embedding.vectors(scenario, Knowledge(scenario.p))
        if self._dot is not None:
            self._dot.reset(scenario, seed)
            self._dot.prepare(scenario)
            self._dot_serves = scenario

    @property
    def node_dim(self) -> int:
        return self.embedding.dim + len(NODE_FEATURES)

    def serves(self, scenario: Scenario) -> bool:
        return self.tables.serves(scenario)

    def ball(self, node: int) -> np.ndarray:
        """Boolean mask of the nodes within ``hops`` links (either direction) of ``node``."""
        inside = np.zeros(self._adjacency.shape[0], dtype=bool)
        inside[node] = True
        for _ in range(self.hops):
            inside |= self._adjacency @ inside
        return inside

    def build(self, obs: Observation) -> DecisionInput:
        s = obs.scenario
        net = s.network
        k = obs.knowledge
        state = k.state
        robot = s.robots[obs.robot]
        budget = max(robot.budget, 1e-9)
        n = net.num_nodes
        columns = np.zeros((n, len(NODE_FEATURES)), dtype=np.float32)
        columns[obs.node, 0] = 1.0
        columns[robot.destination, 1] = 1.0
        unknown_out = np.zeros(n)
        unknown = state == UNKNOWN
        np.add.at(unknown_out, net.tail[unknown], self._entropy[unknown])
        columns[:, 8] = unknown_out
        togo = self.tables.get(robot.destination, k)
        slack = obs.remaining - togo.mu
        finite = np.isfinite(togo.mu)
        z = np.where(finite, np.where(finite, slack, 0) / np.sqrt(np.maximum(togo.var, 1e-9)),
                     -np.inf)
        columns[:, 4] = np.where(finite, on_time_surrogate(z) * np.exp(togo.log_p), 0.0)
        columns[:, 5] = np.clip(z / 4, -2, 2)
        columns[:, 6] = np.where(finite, np.minimum(np.where(finite, togo.mu, 0) / budget, _CAP),
                                 _CAP)
        columns[:, 10] = robot.weight
        reveal_for_others = np.zeros(n)
        scouted: list[tuple[float, int, int, float]] = []  # (λ_j(1−p), edge, robot j, t_j(a))
        for j, other in enumerate(s.robots):
            if j == obs.robot or obs.team.status[j] in (ARRIVED, FAILED):
                continue
            node, t = robot_state(obs, j)
            columns[node, 2] += other.weight
            columns[other.destination, 3] += other.weight
            other_togo = self.tables.get(other.destination, k)
            path = other_togo.tree.path(net, node)
            columns[net.head[path], 7] += other.weight
            reach = t + np.concatenate([[0.0], np.cumsum(s.mu[path])]) if path else []
            for step, e in enumerate(path[1:], start=1):
                if state[e] == UNKNOWN and net.tail[e] != obs.node:
                    scouted.append((other.weight * (1 - s.p[e]), e, j, float(reach[step])))
            ahead = np.array(path, dtype=np.int64)
            ahead = ahead[state[ahead] == UNKNOWN] if len(ahead) else ahead
            np.add.at(reveal_for_others, net.tail[ahead], other.weight * self._entropy[ahead])
            columns[:, 11] += other.weight * float(path_value(
                other.budget - t, other_togo.mu[node], other_togo.var[node],
                other_togo.log_p[node], "sigmoid"))
        columns[:, 9] = reveal_for_others
        x = np.concatenate([self.embedding.vectors(s, k), columns], axis=1)
        scale = np.concatenate([s.mu, s.mu]) / budget, np.concatenate([s.sigma, s.sigma]) / budget
        both = np.concatenate([state, state])
        edge_attr = np.stack([scale[0], scale[1], np.concatenate([s.p, s.p]), both == UNKNOWN,
                              both == OPEN, both == CLOSED, self._forward], axis=1)
        choices = obs.choices
        heads = net.head[choices]
        mu_path = s.mu[choices] + togo.mu[heads]
        var_path = s.sigma[choices] ** 2 + togo.var[heads]
        reach = np.isfinite(mu_path)
        z_choice = np.where(reach, (obs.remaining - np.where(reach, mu_path, 0)) /
                            np.sqrt(np.maximum(var_path, 1e-9)), -8.0)
        let = np.zeros(len(choices))
        let[int(np.argmin(np.where(reach, mu_path, np.inf)))] = 1.0
        own = path_value(obs.remaining, mu_path, var_path, togo.log_p[heads], "sigmoid")
        scout = self._scout(obs, scouted, own, heads)
        choice_attr = np.stack([s.mu[choices] / budget, s.sigma[choices] / budget, own,
                                np.clip(z_choice / 4, -2, 2), let, unknown_out[heads],
                                reveal_for_others[heads], *scout, *self._dot_features(obs)],
                               axis=1)
        choice_attr = choice_attr[:, self._choice_columns]
        inside = self.ball(obs.node)
        local = np.full(n, -1, dtype=np.int64)
        local[inside] = np.arange(int(inside.sum()))
        keep = inside[self._source] & inside[self._target] & (self._source != self._target)
        x = x.astype(np.float32)
        edge_index, edge_attr = add_self_loops(
            torch.from_numpy(np.stack([local[self._source[keep]], local[self._target[keep]]])),
            torch.from_numpy(edge_attr[keep].astype(np.float32)), fill_value="mean",
            num_nodes=int(inside.sum()))
        return DecisionInput(x=torch.from_numpy(x[inside]), edge_index=edge_index,
                             edge_attr=edge_attr,
                             current=int(local[obs.node]),
                             choice_heads=torch.from_numpy(local[heads]),
                             choice_attr=torch.from_numpy(choice_attr.astype(np.float32)),
                             context=torch.from_numpy(x.mean(axis=0)))

    def _dot_features(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """``dot_value`` and ``dot_choice`` per choice (module docstring)."""
        if self._dot is None:
            return np.zeros(len(obs.choices)), np.zeros(len(obs.choices))
        if self._dot_serves is not obs.scenario:  # built without `reset` (tests, tools)
            self.reset(obs.scenario, 0)
        values, edge = self._dot.choose(obs)
        return values, (obs.choices == edge).astype(float)

    def _scout(self, obs: Observation, scouted: list, own: np.ndarray, heads: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``scout_gain``, ``scout_lead`` and ``scout_cost`` per choice (module docstring)."""
        s = obs.scenario
        k = obs.knowledge
        robot = s.robots[obs.robot]
        budget = max(robot.budget, 1e-9)
        choices = obs.choices
        gain = np.zeros(len(choices))
        lead = np.zeros(len(choices))
        cost = np.zeros(len(choices))
        if "scout_gain" not in self.choice_features:
            return gain, lead, cost
        togo = self.tables.get(robot.destination, k)
        for _, e, j, t_a in sorted(scouted, reverse=True)[:SCOUT_EDGES]:
            other = s.robots[j]
            a = int(s.network.tail[e])
            node, t = robot_state(obs, j)
            closed = np.array(k.state)
            closed[e] = CLOSED
            around = self.tables.tree(other.destination,
                                      tuple(sorted((*k.closed_key, int(e)))), closed)
            mu_to_a = t_a - t
            now = path_value(other.budget - t, around.mu[node], around.var[node], 0.0,
                             "sigmoid")
            late = path_value(other.budget - t, mu_to_a + around.mu[a], around.var[a], 0.0,
                              "sigmoid")
            g = other.weight * (1 - s.p[e]) * max(0.0, float(now) - float(late))
            if g <= 0:
                continue
            to_a = self.tables.tree(a, k.closed_key, k.state)
            arrive = obs.time + s.mu[choices] + to_a.mu[heads]
            ell = np.where(np.isfinite(arrive), (t_a - np.where(np.isfinite(arrive), arrive, 0))
                           / budget, -_CAP)
            value = g * on_time_surrogate(ell / 0.05)
            via = path_value(obs.remaining - s.mu[choices] - to_a.mu[heads], togo.mu[a],
                             s.sigma[choices] ** 2 + to_a.var[heads] + togo.var[a],
                             togo.log_p[a], "sigmoid")
            better = value > gain
            gain = np.where(better, value, gain)
            lead = np.where(better, np.clip(ell, -_CAP, _CAP), lead)
            cost = np.where(better, robot.weight * (own - np.where(np.isfinite(via), via, 0.0)),
                            cost)
        return gain, lead, cost
