"""RAO* for the robust Canadian traveller problem (Guo & Barfoot 2019; BASELINES.md; ω = 2).

AND/OR search over beliefs (node, knowledge). An OR node chooses an open out-edge e = (v, j); the
AND node that follows branches on what arriving at j reveals: every joint state of j's unknown
uncertain out-edges, with its probability. Values are exponential utilities of the travel time
C, risk-averse with ω > 0: a belief is worth E[exp(ω·C)], reported as the certainty equivalent
f = (1/ω)·log E[exp(ω·C)]. The link cost enters with its whole distribution (σ included):

    Q(e) = ce_e + (1/ω)·log Σ_k p_k·exp(ω·f_k),   ce_e = (1/ω)·log E[exp(ω·c_e)],

ce_e from the engine's cost model (truncated normal; μ_e + ω·σ_e²/2 without truncation),
computed by quadrature of its quantile function. ω is **scaled by the budget**: the search uses
ω / T for a robot with budget T (ω = 2 then means the same risk attitude on the illustrative
network, in minutes, as on SiouxFalls, in 0.01 h).

Failure is not a cost: a belief from which D cannot be reached on its known graph, or that has
no action left, is a failure (utility 0 on the mission, worse than any arrival). Values are the
pair (failure probability π, E[exp(ω·C)·1{arrive}]) compared lexicographically (π first, to
1e-12), so a search never prefers a dead end, however costly the alternatives.

Leaves are valued by the admissible heuristic h = Dijkstra on ce over the graph that their
knowledge allows (unknown edges open), with π = 0. Each step expands the unexpanded tip of the
best partial policy that is reached with the highest probability and backs values up to the
root; the search stops when the root is solved or ``max_nodes`` OR nodes exist. A move back to
a belief already on the branch (same node, no new knowledge) only repeats a state at a cost and
is not generated, so the search graph is a tree; a belief whose every move is such a return is
therefore a failure (it is dominated: the robot should not have gone there), never a cheap end.

Acting: follow the solved policy while the observed belief (node, revealed states) matches one
of its branches; on a surprise (a teammate's reveal, an unexpanded tip) search again from the
current belief. Search trees are cached across episodes by (node, destination, revealed states).
Unlike the authors' run, the p_e are the scenario's, not all 1.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import logsumexp, ndtr

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import LRU, same_costs
from marvel_sumo.policies.planner import CostToGoCache, same_scenario_cache
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged


_Z = np.linspace(-8.0, 8.0, 321)
_PHI = np.exp(-0.5 * _Z ** 2) / np.sqrt(2 * np.pi) * (_Z[1] - _Z[0])
_TIE = 1e-12


def certainty_equivalent(scenario: Scenario, omega: float) -> np.ndarray:
    """ce_e = (1/ω)·log E[exp(ω·c_e)] per edge under the engine's cost model: the expectation
    over the standard-normal level z of the draw c = quantile(Φ(z)) (trapezoid on a z grid)."""
    if omega <= 0:
        return scenario.mu.astype(float).copy()
    u = ndtr(_Z)[None, :]
    cost = scenario.travel_time.quantile(scenario.mu[:, None], scenario.sigma[:, None], u)
    cost = np.where(np.isfinite(cost), cost, scenario.mu[:, None])
    weights = _PHI / _PHI.sum()
    return logsumexp(omega * cost, b=weights[None, :], axis=1) / omega


@dataclass(eq=False)
class OrNode:
    """A belief: the robot at ``node`` knowing ``revealed`` (sorted (edge, state) pairs).

    ``fail``: the chance of failing from here under the best partial policy; ``f``: (1/ω)·log of
    E[exp(ω·C)·1{arrive}] (−inf when ``fail`` is 1)."""

    node: int
    revealed: tuple
    f: float
    solved: bool
    parent: "AndNode | None" = None
    actions: list["AndNode"] | None = None
    best: "AndNode | None" = None
    fail: float = 0.0


@dataclass(eq=False)
class AndNode:
    """Taking ``edge`` from ``parent``: outcomes are (probability, belief at the edge's head)."""

    edge: int
    parent: OrNode
    outcomes: list[tuple[float, OrNode]]
    q: float = 0.0
    solved: bool = False
    fail: float = 0.0

    def rank(self) -> tuple[float, float, int]:
        return (round(self.fail / _TIE) * _TIE, self.q, self.edge)


class RaoSearch:
    """One AND/OR search for one destination (see the module docstring).

    ``heuristic`` holds cost-to-go tables on the weights ``ce`` (the links' certainty
    equivalents at this ``omega``; μ when ``ce`` is None)."""

    def __init__(self, scenario: Scenario, destination: int, heuristic: CostToGoCache,
                 omega: float, max_nodes: int, ce: np.ndarray | None = None) -> None:
        self.scenario = scenario
        self.destination = destination
        self.heuristic = heuristic
        self.omega = omega
        self.max_nodes = max_nodes
        self.created = 0
        self.ce = scenario.mu if ce is None else ce
        net = scenario.network
        self._allowed_head = ~net.is_zone[net.head] | (net.head == destination)

    def solve(self, node: int, knowledge: Knowledge, choices: np.ndarray) -> OrNode:
        """Search from the belief (node, knowledge); the root's actions are ``choices``."""
        self._base = knowledge.state.copy()
        root = self._belief(node, self._base, knowledge.revealed_key, None)
        self._root_choices = choices
        if root.solved and root.node != self.destination:
            root.solved = False  # the root's choices are known: search them even so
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
            return OrNode(node, revealed, -np.inf, True, parent, fail=1.0)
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
            if belief.solved and belief is not root:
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
        """Back the outcomes up into the action (plain Python: outcome lists are short, and
        scipy's logsumexp costs more per call than the whole sum here)."""
        fail, top, solved = 0.0, -math.inf, True
        for prob, child in action.outcomes:
            fail += prob * child.fail
            if child.f > top:
                top = child.f
            solved = solved and child.solved
        action.fail = min(1.0, fail)
        action.solved = solved
        if top == -math.inf:
            action.q = -math.inf
            return
        omega = self.omega
        total = sum(prob * math.exp(omega * (child.f - top)) for prob, child in action.outcomes
                    if child.f > -math.inf)
        action.q = float(self.ce[action.edge]) + top + math.log(total) / omega

    def _choose(self, belief: OrNode) -> None:
        if not belief.actions:
            belief.f, belief.fail, belief.solved, belief.best = -np.inf, 1.0, True, None
            return
        belief.best = min(belief.actions, key=AndNode.rank)
        belief.f = belief.best.q
        belief.fail = belief.best.fail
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
        if not same_costs(self._scenario, scenario) or self._scenario.p is not scenario.p:
            self._trees = LRU(128)
            self._risk: dict[float, tuple[np.ndarray, CostToGoCache]] = {}
        self._scenario = scenario
        self._heuristic = same_scenario_cache(self._heuristic, scenario, scenario.mu)
        self._at: dict[int, AndNode] = {}

    def risk(self, robot: int) -> tuple[float, np.ndarray, CostToGoCache]:
        """ω / T for the robot's budget T, the links' certainty equivalents, their tables."""
        budget = self._scenario.robots[robot].budget
        omega = self.omega / budget if budget > 0 else self.omega
        found = self._risk.get(omega)
        if found is None:
            ce = certainty_equivalent(self._scenario, omega)
            found = self._risk[omega] = (ce, CostToGoCache(self._scenario, ce))
        return (omega, *found)

    def search(self, obs: Observation) -> OrNode:
        """The solved (or node-capped) search tree rooted at the robot's belief."""
        k = obs.knowledge
        omega, ce, tables = self.risk(obs.robot)
        key = (obs.node, obs.destination, omega, k.revealed_key, tuple(obs.choices.tolist()))
        return self._trees.get(key, lambda: RaoSearch(
            obs.scenario, obs.destination, tables, omega, self.max_nodes, ce
        ).solve(obs.node, k, obs.choices))

    def decide(self, obs: Observation) -> int:
        belief = self._follow(obs)
        if belief is None or belief.best is None or int(belief.best.edge) not in obs.choices:
            belief = self.search(obs)
        if belief.best is None or belief.fail >= 1.0:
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
