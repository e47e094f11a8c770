"""RAO* for the robust Canadian traveller problem (Guo & Barfoot 2019; BASELINES.md; ω = 2).

AND/OR search over beliefs (node, knowledge). An OR node chooses an open out-edge e = (v, j); the
AND node that follows branches on what arriving at j reveals: every joint state of j's unknown
uncertain out-edges, with its probability. Values are certainty equivalents of the exponential
utility of the travel time,

    Q(e) = μ_e + (1/ω)·log Σ_k p_k·exp(ω·f_k),   f(OR) = min_e Q(e),   f(D) = 0,

and a belief with no usable edge costs the dead-end penalty (2 × the largest finite LET
cost-to-go). Leaves are valued by the admissible heuristic h = Dijkstra on μ over the graph that
their knowledge allows (unknown edges open). Each step expands the unexpanded tip of the best
partial policy that is reached with the highest probability and backs values up to the root; the
search stops when the root is solved or ``max_nodes`` OR nodes exist. A move back to a belief
already on the branch (same node, no new knowledge) is never useful with positive costs and is
not generated, so the search graph is a tree.

Acting: follow the solved policy while the observed belief (node, revealed states) matches one
of its branches; on a surprise (a teammate's reveal, an unexpanded tip) search again from the
current belief. Search trees are cached across episodes by (node, destination, revealed states).
Unlike the authors' run, the p_e are the scenario's, not all 1.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.special import logsumexp

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.policies.routing_tree import dead_end_penalty
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged


@dataclass(eq=False)
class OrNode:
    """A belief: the robot at ``node`` knowing ``revealed`` (sorted (edge, state) pairs)."""

    node: int
    revealed: tuple
    f: float
    solved: bool
    parent: "AndNode | None" = None
    actions: list["AndNode"] | None = None
    best: "AndNode | None" = None


@dataclass(eq=False)
class AndNode:
    """Taking ``edge`` from ``parent``: outcomes are (probability, belief at the edge's head)."""

    edge: int
    parent: OrNode
    outcomes: list[tuple[float, OrNode]]
    q: float = 0.0
    solved: bool = False


class RaoSearch:
    """One AND/OR search for one destination (see the module docstring)."""

    def __init__(self, scenario: Scenario, destination: int, heuristic: CostToGoCache,
                 omega: float, max_nodes: int) -> None:
        self.scenario = scenario
        self.destination = destination
        self.heuristic = heuristic
        self.omega = omega
        self.max_nodes = max_nodes
        self.created = 0
        net = scenario.network
        self.penalty = dead_end_penalty(heuristic.table(destination, ("closed", ()), None))
        self._allowed_head = ~net.is_zone[net.head] | (net.head == destination)

    def solve(self, node: int, knowledge: Knowledge, choices: np.ndarray) -> OrNode:
        """Search from the belief (node, knowledge); the root's actions are ``choices``."""
        self._base = knowledge.state.copy()
        root = self._belief(node, self._base, knowledge.revealed_key, None)
        self._root_choices = choices
        while not root.solved and self.created < self.max_nodes:
            tip = self._best_tip(root)
            if tip is None:
                break
            self._expand(tip)
            self._backup(tip)
        return root

    # -- search --------------------------------------------------------------------------------
    def _belief(self, node: int, state: np.ndarray, revealed: tuple, parent: AndNode | None
                ) -> OrNode:
        self.created += 1
        if node == self.destination:
            return OrNode(node, revealed, 0.0, True, parent)
        closed = tuple(np.flatnonzero(state == CLOSED).tolist())
        blocked = (state == CLOSED) if closed else None
        h = self.heuristic.table(self.destination, ("closed", closed), blocked)[node]
        if not np.isfinite(h):
            return OrNode(node, revealed, self.penalty, True, parent)
        return OrNode(node, revealed, float(h), False, parent)

    def _state(self, belief: OrNode) -> np.ndarray:
        """The belief's edge states (kept as revealed pairs only, to keep cached trees small)."""
        state = self._base.copy()
        for edge, known in belief.revealed:
            state[edge] = known
        return state

    def _best_tip(self, root: OrNode) -> OrNode | None:
        """The unexpanded, unsolved tip of the best partial policy reached most probably."""
        best, best_p = None, -1.0
        stack = [(root, 1.0)]
        while stack:
            belief, p = stack.pop()
            if belief.solved:
                continue
            if belief.actions is None:
                if p > best_p:
                    best, best_p = belief, p
                continue
            if belief.best is not None:
                stack.extend((child, p * q) for q, child in belief.best.outcomes)
        return best

    def _expand(self, belief: OrNode) -> None:
        net = self.scenario.network
        belief_state = self._state(belief)
        if belief.parent is None:
            edges = self._root_choices
        elif net.is_zone[belief.node]:
            edges = net.out_of(belief.node)[:0]
        else:
            edges = net.out_of(belief.node)
            edges = edges[(belief_state[edges] == OPEN) & self._allowed_head[edges]]
        belief.actions = []
        for e in edges:
            j = int(net.head[e])
            unknown = net.out_of(j)
            unknown = unknown[belief_state[unknown] == UNKNOWN]
            if not len(unknown) and self._on_branch(belief, j):
                continue
            action = AndNode(int(e), belief, [])
            p = self.scenario.p[unknown]
            for pattern in itertools.product((True, False), repeat=len(unknown)):
                is_open = np.array(pattern, dtype=bool)
                prob = float(np.prod(np.where(is_open, p, 1.0 - p)))
                if prob <= 0.0:
                    continue
                state = belief_state.copy()
                state[unknown] = np.where(is_open, OPEN, CLOSED)
                revealed = tuple(sorted(belief.revealed + tuple(
                    (int(u), OPEN if o else CLOSED) for u, o in zip(unknown, is_open))))
                action.outcomes.append((prob, self._belief(j, state, revealed, action)))
            self._value(action)
            belief.actions.append(action)
        self._choose(belief)

    def _on_branch(self, belief: OrNode, node: int) -> bool:
        """True when a belief at ``node`` with this knowledge is ``belief`` or an ancestor."""
        cursor: OrNode | None = belief
        while cursor is not None and cursor.revealed == belief.revealed:
            if cursor.node == node:
                return True
            cursor = cursor.parent.parent if cursor.parent is not None else None
        return False

    def _value(self, action: AndNode) -> None:
        p = np.array([q for q, _ in action.outcomes])
        f = np.array([child.f for _, child in action.outcomes])
        mu = float(self.scenario.mu[action.edge])
        action.q = mu + float(logsumexp(self.omega * f, b=p)) / self.omega
        action.solved = all(child.solved for _, child in action.outcomes)

    def _choose(self, belief: OrNode) -> None:
        if not belief.actions:
            belief.f, belief.solved, belief.best = self.penalty, True, None
            return
        belief.best = min(belief.actions, key=lambda a: (a.q, a.edge))
        belief.f = belief.best.q
        belief.solved = belief.best.solved

    def _backup(self, belief: OrNode) -> None:
        while belief.parent is not None:
            action = belief.parent
            self._value(action)
            belief = action.parent
            self._choose(belief)


@register("rao", "RAO*: AND/OR search over (node, knowledge) with exponential utility")
@dataclass
class RAO:
    omega: float = ranged(2.0, 0, low_open=True)
    max_nodes: int = ranged(2000, 1)
    name: str = field(default="rao", init=False)
    _heuristic: CostToGoCache | None = field(default=None, init=False, repr=False)
    _trees: LRU | None = field(default=None, init=False, repr=False)
    _scenario: Scenario | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        if not same_costs(self._scenario, scenario):
            self._trees = LRU(128)
        self._scenario = scenario
        self._heuristic = same_scenario_cache(self._heuristic, scenario, scenario.mu)
        self._at: dict[int, AndNode] = {}

    def search(self, obs: Observation) -> OrNode:
        """The solved (or node-capped) search tree rooted at the robot's belief."""
        k = obs.knowledge
        key = (obs.node, obs.destination, k.revealed_key, tuple(obs.choices.tolist()))
        return self._trees.get(key, lambda: RaoSearch(
            obs.scenario, obs.destination, self._heuristic, self.omega, self.max_nodes
        ).solve(obs.node, k, obs.choices))

    def decide(self, obs: Observation) -> int:
        belief = self._follow(obs)
        if belief is None or belief.best is None or int(belief.best.edge) not in obs.choices:
            belief = self.search(obs)
        if belief.best is None:
            return self._heuristic.best_choice(obs.choices, self._heuristic.table(
                obs.destination, ("closed", obs.knowledge.closed_key),
                obs.knowledge.closed if obs.knowledge.closed_key else None))[0]
        self._at[obs.robot] = belief.best
        return int(belief.best.edge)

    def _follow(self, obs: Observation) -> OrNode | None:
        """The expanded belief of the robot's last action that matches what it now knows."""
        action = self._at.get(obs.robot)
        if action is None:
            return None
        for _, child in action.outcomes:
            if child.node == obs.node and child.revealed == obs.knowledge.revealed_key and \
                    child.actions is not None:
                return child
        return None
