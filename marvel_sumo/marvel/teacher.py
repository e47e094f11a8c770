"""The DOT-rollout teacher: a team rollout whose base policy is DOT, not LET.

The team rollout (`marvel_sumo.marvel.rollout`) is one step of policy improvement over LET:
every robot goes on by LET in its sampled worlds. On real networks LET is a weak base — DOT,
the exact single-robot SOTA policy with p-aware recourse (`marvel_sumo.policies.dot`), beats
it — so a policy imitating that rollout trails the p-aware planners, and the rollout credits a
scout for information a DOT-driven teammate would not even need (its route already hedges the
uncertain edge). This teacher improves on DOT instead (Bertsekas' rollout with DOT as the base
policy, with DOT's exact value where nothing uncertain is left):

For each choice e of the deciding robot i (and each continuation: straight on, or first to the
tail of one of the ``scouts`` most promising unknown edges on a teammate's route, as in the
team rollout), in each of M sampled worlds (common random numbers, Latin-hypercube draws):

1. robot i takes e (then, scouting, drives least-μ to the tail), revealing what it passes;
2. meanwhile every teammate drives DOT on the knowledge revealed so far in that world;
3. after robot i's information phase (at the head of e, or at the scouted tail) every robot
   drives DOT to the end; a robot is scored by 1[arrival ≤ T_j], or, once no unknown edge is
   left where it can still go, by DOT's on-time probability from there (then exact: the
   p-aware recursion is only optimistic about edges it may revisit while they are unknown:
   used as a value before then, it overrates "no scout" and hides what a reveal is worth).

The value of e is the team score Σ_j λ_j·(that) averaged over the worlds, by its best
continuation (a mean over the same worlds, never a per-world maximum): an estimate of "take e,
then everyone drives DOT", so the teacher departs from DOT only where the team gains: it takes
the best choice b when its paired gain over DOT's choice d exceeds ``confidence`` standard
errors, and d otherwise. When no teammate still on its way has an unknown edge on its LET
route, nothing robot i reveals changes a teammate's plan and the teacher is DOT outright.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation
from marvel_sumo.marvel.rollout import (TeamRollout, reveal_at, start_events, stops,
                                        stratified_uniforms)
from marvel_sumo.policies.dot import DOT
from marvel_sumo.policies.expert import robot_state
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_TIE = 1e-12


class _Known:
    """What a sampled world has revealed, as the DOT tables read it (``revealed_key``)."""

    __slots__ = ("revealed_key",)

    def __init__(self, revealed: dict[int, int]) -> None:
        self.revealed_key = tuple(sorted(revealed.items()))


@dataclass
class DotRollout:
    """Rollout over DOT (module docstring).

    Args:
        samples: sampled worlds per decision at stake.
        scouts: scout continuations besides going straight on.
        confidence: standard errors by which a departure from DOT's choice must gain.
    """

    samples: int = ranged(24, 1)
    scouts: int = ranged(1, 0)
    confidence: float = ranged(1.0, 0)
    name: str = field(default="dot-rollout", init=False)
    _rollout: TeamRollout | None = field(default=None, init=False, repr=False)
    _dot: DOT = field(default_factory=DOT, init=False, repr=False)
    _seed: int = field(default=0, init=False, repr=False)
    departed: bool = field(default=False, init=False, repr=False)  # the last decision did

    def reset(self, scenario: Scenario, seed: int) -> None:
        if self._rollout is None:
            self._rollout = TeamRollout(samples=self.samples, scouts=self.scouts)
        self._rollout.reset(scenario, seed)
        self._dot.reset(scenario, seed)
        self._seed = self._rollout.seed

    def settled(self, obs: Observation) -> int:
        """The choice when nothing is at stake for the team: DOT's."""
        self.departed = False
        return self._dot.choose(obs)[1]

    def teammates_at_stake(self, obs: Observation) -> bool:
        """Whether some teammate on its way has an unknown edge on its LET route."""
        tables = self._rollout.tables
        for j, robot in enumerate(obs.scenario.robots):
            if j != obs.robot and obs.team.status[j] not in (ARRIVED, FAILED):
                node, _ = robot_state(obs, j)
                if tables.get(robot.destination, obs.knowledge).log_p[node] < 0:
                    return True
        return False

    def decide(self, obs: Observation) -> int:
        self.departed = False
        if len(obs.choices) == 1:
            return int(obs.choices[0])
        _, edge = self._dot.choose(obs)
        if not self.teammates_at_stake(obs):
            return edge
        d = int(np.flatnonzero(obs.choices == edge)[0])
        scores = self.outcomes(obs)                      # [continuation, choice, world]
        t, b = np.unravel_index(np.argmax(scores.mean(axis=2)), scores.shape[:2])
        if b == d:
            return edge
        gain = scores[t, b] - scores[0, d]
        spread = gain.std(ddof=1) / np.sqrt(len(gain)) if len(gain) > 1 else 0.0
        self.departed = bool(gain.mean() > self.confidence * spread)
        return int(obs.choices[b]) if self.departed else edge

    def outcomes(self, obs: Observation) -> np.ndarray:
        """Team value ``X[t, c, m]`` of continuation t (0 = straight on, then the scout
        targets), choice c, world m."""
        s = obs.scenario
        rng = np.random.default_rng([self._seed, obs.robot, len(obs.path), 29])
        unknown = np.flatnonzero(obs.knowledge.state == UNKNOWN)
        opens = stratified_uniforms(rng, (self.samples, len(unknown))) < s.p[unknown]
        draws = stratified_uniforms(rng, (self.samples, len(s.robots), len(s.mu)))
        costs = s.travel_time.quantile(s.mu, s.sigma, draws)
        targets = [-1] + self._rollout.scout_targets(obs)
        scores = np.zeros((len(targets), len(obs.choices), self.samples))
        for m in range(self.samples):
            is_open = obs.knowledge.state != CLOSED
            is_open[unknown] = opens[m]
            for t, via in enumerate(targets):
                for c, edge in enumerate(obs.choices):
                    scores[t, c, m] = self._simulate(obs, int(edge), is_open, costs[m], via)
        return scores

    def _simulate(self, obs: Observation, first: int, is_open: np.ndarray, cost: np.ndarray,
                  via: int) -> float:
        """One truncated rollout (steps 1–3 of the module docstring) in one sampled world."""
        s = obs.scenario
        net = s.network
        i = obs.robot
        state = obs.knowledge.state.copy()
        closed_key = obs.knowledge.closed_key
        revealed = dict(obs.knowledge.revealed_key)
        known = _Known(revealed)
        scores, events = start_events(obs, first, cost)
        score = sum(scores)
        informed = False  # robot i's information phase is over
        plans: dict[int, object] = {}
        visited = {j: set() for j in range(len(s.robots))}
        visited[i] = set(obs.path)
        steps = [0] * len(s.robots)
        while events:
            now, j, node = heapq.heappop(events)
            robot = s.robots[j]
            if node == robot.destination:
                score += robot.weight * (now <= robot.budget)
                continue
            new, closed_key = reveal_at(s, node, state, is_open, closed_key)
            if len(new):
                revealed.update((int(e), int(state[e])) for e in new if s.p[e] < 1.0)
                known = _Known(revealed)
            if stops(s, j, node, now, steps[j]):
                continue
            steps[j] += 1
            visited[j].add(node)
            if j == i and not informed:
                if via >= 0 and node != via:
                    edge = self._toward(node, via, state, closed_key)
                    if edge >= 0:
                        heapq.heappush(events, (now + cost[j, edge], j, int(net.head[edge])))
                        continue
                informed = True
            r = self._dot.grid.bins(robot.budget - now)
            plan = plans.get(j)
            if plan is None or not plan.still_valid(s, known, visited[j]):
                plan = plans[j] = self._dot.plan(robot.destination, node, max(r, 0), known,
                                                 visited[j])
            if informed and not (plan.window & (state == UNKNOWN)).any():
                # nothing uncertain is left where this robot can still go: DOT's value is exact
                score += robot.weight * (float(plan.table.value[node, min(r, plan.table.horizon)])
                                         if r >= 0 else 0.0)
                continue
            edge = self._dot_choice(plan, j, node, r, state, closed_key)
            if edge >= 0:
                heapq.heappush(events, (now + cost[j, edge], j, int(net.head[edge])))
        return score

    def _toward(self, node: int, target: int, state: np.ndarray, closed_key: tuple) -> int:
        """The least-μ open out-edge of ``node`` toward ``target`` on the known graph (−1:
        none)."""
        s = self._rollout.tables.scenario
        net = s.network
        out = net.out_of(node)
        edges = out[state[out] != CLOSED]
        if not len(edges):
            return -1
        tree = self._rollout.tables.tree(target, closed_key, state)
        total = s.mu[edges] + tree.mu[net.head[edges]]
        best = int(np.argmin(total))
        return int(edges[best]) if np.isfinite(total[best]) else -1

    def _dot_choice(self, plan, j: int, node: int, r: int, state: np.ndarray,
                    closed_key: tuple) -> int:
        """Robot j's DOT choice at ``node`` by ``plan`` (−1: no open edge); ties and hopeless
        states go to the least-μ choice, as in `DOT.best_edge`."""
        s = self._rollout.tables.scenario
        net = s.network
        out = net.out_of(node)
        edges = out[state[out] == OPEN]
        if not len(edges):
            return -1
        head = net.head[edges]
        values = self._dot.table_values(plan.table, edges, r)
        best = values.max()
        if best > 0:
            edges, head = edges[values >= best - _TIE], head[values >= best - _TIE]
        if len(edges) == 1:
            return int(edges[0])
        tree = self._rollout.tables.tree(s.robots[j].destination, closed_key, state)
        return int(edges[int(np.argmin(s.mu[edges] + tree.mu[head]))])
