"""The MARVEL online expert (paper §IV-C, eq. 17–19; ../shared/BASELINES.md "The MARVEL expert").

One-step lookahead for the deciding robot i at node u: every open out-edge e = (u, v) is scored by
the team value of the paths the robots would follow on the *known* graph, plus the information the
step reveals,

    Q(e) = Σ_j λ_j · S(z_j) · P_j  −  β · Δ𝓗(v),      z_j = (T_j − t_j − μ_path,j) / √σ²_path,j

where robot i's path is e followed by its least-μ path from v, every other robot's path is its
current least-μ path, P_j = Π p_e over the still-unknown edges of path j, and
Δ𝓗(v) = Σ_{e' unknown, tail(e') = v} p_e'·log p_e' (eq. 19) over what arriving at v would reveal
(Δ𝓗 ≤ 0, so −β·Δ𝓗 is a bonus for revealing).

Fixes to the authors' code, as the design asks:
- unknown edges on a path are not free: they count with their μ and σ, and the on-time term is
  multiplied by the probability P_j that they are all open;
- "reached the goal" is not mixed with sums over robots: an arrived robot contributes
  λ_j·1[on time], so Q stays on the scale of the team SOTA J (eq. 1);
- the sigmoid is scaled, S(z) = 1 / (1 + e^(−1.702 z)), which matches Φ to within 0.01; Φ itself is
  the principled choice (``surrogate = "normal"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import expit, ndtr

from marvel_sumo.engine.knowledge import CLOSED, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation
from marvel_sumo.errors import MarvelError
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

#: Scale that makes the logistic match the standard normal CDF (max error < 0.01).
SIGMOID_SCALE = 1.702
_VAR_FLOOR = 1e-9


def on_time_surrogate(z: np.ndarray | float, surrogate: str = "sigmoid") -> np.ndarray:
    """S(z): the paper's sigmoid on-time surrogate (scaled), or Φ(z) with ``"normal"``."""
    if surrogate == "sigmoid":
        return expit(SIGMOID_SCALE * np.asarray(z, dtype=float))
    if surrogate == "normal":
        return ndtr(np.asarray(z, dtype=float))
    raise MarvelError(f"surrogate must be 'sigmoid' or 'normal', got {surrogate!r}")


def reveal_entropy(scenario: Scenario, state: np.ndarray, node: int) -> float:
    """Δ𝓗(v) = Σ p_e·log p_e over the unknown out-edges of ``node`` (paper eq. 19; ≤ 0)."""
    edges = scenario.network.out_of(node)
    p = scenario.p[edges[state[edges] == UNKNOWN]]
    return float(np.sum(p * np.log(p)))


@dataclass(frozen=True)
class ToGoTree:
    """Every node's least-μ path to one destination on the graph without the known-closed edges.

    Attributes (arrays over nodes; ``inf``/0/-1 where the destination is unreachable):
        mu: Σμ along the path (the cost-to-go).
        var: Σσ² along the same path.
        next_edge: the path's first edge from each node (-1 at the destination / unreachable).
        next_node: the head of ``next_edge`` (the node itself where there is none).
    """

    mu: np.ndarray
    var: np.ndarray
    next_edge: np.ndarray
    next_node: np.ndarray

    def path(self, network, node: int) -> list[int]:
        """The edges of the path from ``node`` (empty when at or cut off from the destination)."""
        edges: list[int] = []
        while self.next_edge[node] >= 0 and len(edges) <= len(self.mu):
            edges.append(int(self.next_edge[node]))
            node = int(self.next_node[node])
        return edges


@dataclass(frozen=True)
class ToGo:
    """A `ToGoTree` plus ``log_p``: Σ log p_e over each path's still-unknown edges."""

    tree: ToGoTree
    log_p: np.ndarray

    @property
    def mu(self) -> np.ndarray:
        return self.tree.mu

    @property
    def var(self) -> np.ndarray:
        return self.tree.var


def chain_sum(values: np.ndarray, next_node: np.ndarray) -> np.ndarray:
    """Σ of ``values`` along each node's chain v, next[v], next[next[v]], … (roots hold 0).

    Pointer doubling: after k rounds every node holds the sum over its next 2^k steps, so
    ⌈log₂ N⌉ vector operations replace a walk per node.
    """
    total, jump = values, next_node
    for _ in range(int(np.ceil(np.log2(max(len(values), 2))))):
        total, jump = total + total[jump], jump[jump]
    return total


class ToGoCache:
    """`ToGoTree` by (destination, known-closed set) and `ToGo` by (destination, revealed edges).

    The least-μ tree comes from one Dijkstra on the reversed graph without known-closed edges
    (unknown edges open, as LET assumes); σ² and log p are summed along it by pointer doubling.
    Bounded LRUs, shared across episodes of the same network and cost model.
    """

    def __init__(self, scenario: Scenario, capacity: int = 1024) -> None:
        net = scenario.network
        self.scenario = scenario
        self._trees: LRU[ToGoTree] = LRU(capacity)
        self._togo: LRU[ToGo] = LRU(capacity)
        n = net.num_nodes
        # edge index of (u, v); the reversed Dijkstra's predecessor of u is the next node from u.
        self._edge_of = np.full((n, n), -1, dtype=np.int64)
        through = np.flatnonzero(net.through_edge)
        order = through[np.argsort(scenario.mu[through], kind="stable")[::-1]]
        self._edge_of[net.tail[order], net.head[order]] = order  # parallel links: least μ wins
        self._log_p = np.log(scenario.p)
        self._var = scenario.sigma ** 2

    def serves(self, scenario: Scenario) -> bool:
        """Same network, μ and σ arrays (its trees carry Σσ²) and traversal probabilities."""
        mine = self.scenario
        return same_costs(mine, scenario) and (mine.p is scenario.p or
                                               np.array_equal(mine.p, scenario.p))

    def tree(self, destination: int, closed_key: tuple, state: np.ndarray) -> ToGoTree:
        """The tree for ``destination`` when the edges in ``closed_key`` are known closed."""
        return self._trees.get((destination, closed_key), lambda: self._tree(
            destination, state == CLOSED if closed_key else None))

    def get(self, destination: int, knowledge: Knowledge) -> ToGo:
        return self._togo.get((destination, knowledge.revealed_key),
                              lambda: self._to_go(destination, knowledge))

    def _to_go(self, destination: int, knowledge: Knowledge) -> ToGo:
        tree = self.tree(destination, knowledge.closed_key, knowledge.state)
        edge = tree.next_edge
        unknown = edge >= 0
        unknown[unknown] = knowledge.state[edge[unknown]] == UNKNOWN
        log_p = np.where(unknown, self._log_p[np.maximum(edge, 0)], 0.0)
        return ToGo(tree=tree, log_p=chain_sum(log_p, tree.next_node))

    def _tree(self, destination: int, blocked: np.ndarray | None) -> ToGoTree:
        s = self.scenario
        mu, pred = s.reverse_graph.cost_to_go(s.mu, destination, blocked)
        nodes = np.arange(len(mu))
        reach = (pred >= 0) & np.isfinite(mu)
        next_node = np.where(reach, pred, nodes)
        next_edge = np.full(len(mu), -1, dtype=np.int64)
        next_edge[reach] = self._edge_of[nodes[reach], pred[reach]]
        var = np.where(next_edge >= 0, self._var[np.maximum(next_edge, 0)], 0.0)
        return ToGoTree(mu=mu, var=chain_sum(var, next_node), next_edge=next_edge,
                        next_node=next_node)


def robot_state(obs: Observation, j: int) -> tuple[int, float]:
    """Where robot ``j`` will next decide and when: its node now, or the head of its edge at the
    time it left plus the edge's μ (its expected arrival)."""
    team = obs.team
    if team.next_node[j] < 0:
        return int(team.node[j]), float(obs.time)
    net = obs.scenario.network
    edge = net.edge(int(team.node[j]), int(team.next_node[j]))
    arrival = float(team.since[j] + obs.scenario.mu[edge])
    return int(team.next_node[j]), max(float(obs.time), arrival)


def robot_value(obs: Observation, tables: ToGoCache, j: int, surrogate: str) -> float:
    """λ-free value of robot ``j``: 1[on time] once done, else S(z_j)·P_j on its current path."""
    s = obs.scenario
    robot = s.robots[j]
    status = obs.team.status[j]
    if status == ARRIVED:
        return float(obs.team.since[j] <= robot.budget)
    if status == FAILED:
        return 0.0
    node, t = robot_state(obs, j)
    togo = tables.get(robot.destination, obs.knowledge)
    return path_value(robot.budget - t, togo.mu[node], togo.var[node], togo.log_p[node], surrogate)


def path_value(slack: float | np.ndarray, mu, var, log_p, surrogate: str) -> np.ndarray:
    """S((τ − Σμ)/√Σσ²)·Π p (eq. 17–18 with the fixes above); 0 for an unreachable path."""
    mu = np.asarray(mu, dtype=float)
    finite = np.isfinite(mu)
    z = np.where(finite, (slack - np.where(finite, mu, 0.0)) /
                 np.sqrt(np.maximum(var, _VAR_FLOOR)), -np.inf)
    return np.where(finite, on_time_surrogate(z, surrogate) * np.exp(log_p), 0.0)


def team_surrogate(obs: Observation, tables: ToGoCache, surrogate: str = "sigmoid") -> float:
    """Σ_j λ_j · value_j: the team's on-time surrogate in the state ``obs`` sees (eq. 17)."""
    return float(sum(r.weight * robot_value(obs, tables, j, surrogate)
                     for j, r in enumerate(obs.scenario.robots)))


def choice_values(obs: Observation, tables: ToGoCache, surrogate: str = "sigmoid") -> np.ndarray:
    """Robot i's own value S(z_i(e))·P_i(e) for each choice e: e, then the least-μ path from v."""
    s = obs.scenario
    togo = tables.get(obs.destination, obs.knowledge)
    choices = obs.choices
    heads = s.network.head[choices]
    return path_value(obs.remaining, s.mu[choices] + togo.mu[heads],
                      s.sigma[choices] ** 2 + togo.var[heads], togo.log_p[heads], surrogate)


@register("expert", "the MARVEL paper's online expert: one-step team lookahead + reveal entropy")
@dataclass
class Expert:
    """The paper's expert (eq. 17–19) with the fixes in the module docstring.

    Args:
        beta: weight of the reveal-entropy bonus −β·Δ𝓗 (eq. 19).
        surrogate: ``"sigmoid"`` (the paper's S, scaled) or ``"normal"`` (Φ).
    """

    beta: float = ranged(0.5, 0)
    surrogate: str = ranged("sigmoid", choices=("sigmoid", "normal"))
    name: str = field(default="expert", init=False)
    _tables: ToGoCache | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        on_time_surrogate(0.0, self.surrogate)
        if self._tables is None or not self._tables.serves(scenario):
            self._tables = ToGoCache(scenario)
        self._tables.scenario = scenario

    def scores(self, obs: Observation) -> np.ndarray:
        """Q(e) for every choice (the team terms of the other robots are the same for all e)."""
        s = obs.scenario
        others = sum(r.weight * robot_value(obs, self._tables, j, self.surrogate)
                     for j, r in enumerate(s.robots) if j != obs.robot)
        own = s.robots[obs.robot].weight * choice_values(obs, self._tables, self.surrogate)
        state = obs.knowledge.state
        entropy = np.array([reveal_entropy(s, state, int(v)) for v in s.network.head[obs.choices]])
        return own + others - self.beta * entropy

    def decide(self, obs: Observation) -> int:
        if len(obs.choices) == 1:
            return int(obs.choices[0])
        return int(obs.choices[int(np.argmax(self.scores(obs)))])
