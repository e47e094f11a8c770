"""The team rollout expert: Monte Carlo rollouts of the whole team over the shared knowledge.

A stronger expert than the paper's one-step lookahead (`marvel_sumo.policies.expert`). For each
choice e of the deciding robot, it samples ``samples`` worlds consistent with what the team knows
(unknown edges open with probability p_e, travel times from the cost model), forces e, and lets
every robot continue with LET re-planning on the knowledge *the rollout itself reveals*, by the
engine's reveal rule. The choice with the highest mean team score Σ_j λ_j·1[arrival_j ≤ T_j]
(the team SOTA, paper eq. 1) wins; the same sampled worlds serve every choice (common random
numbers), and ties go to the LET choice.

This is one step of policy improvement over LET (a rollout policy): it values information because
a teammate's LET re-plans when a reveal cuts its path, which is exactly the effect of the paper's
illustrative example (robot A detours to reveal an edge on robot B's path when B matters more).

A detour that pays only after several steps is invisible to "one step, then LET": LET turns
back at once. So the deciding robot's continuation is also tried as a *scout*: after its first
step it heads (least μ) for the tail of one of the ``scouts`` most promising unknown edges on a
teammate's route (ranked by λ_j · (1 − p_e)), and then for its destination. Each choice is
valued by its best continuation — the mean over the same sampled worlds, never a per-world
maximum, so the value stays that of a policy that cannot see the future (a rollout with several
base policies, Bertsekas, *Rollout algorithms*, 2005).

Each run through a sampled world is `marvel_sumo.marvel.sampled_run.run_team`, on LET's steps
kept per (target, known-closed set) (`marvel_sumo.marvel.let_steps`): the same values, to the
last bit, as moving every robot one node at a time with a Dijkstra tree lookup per step, 3–5×
faster (Winnipeg: 21 s per held-out scout episode, against 93 s).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation
from marvel_sumo.marvel.let_steps import LetStepsCache
from marvel_sumo.marvel.sampled_run import TIME_BOUND, SampledWorld, Start, run_team
from marvel_sumo.policies.expert import ToGoCache
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_SEED_MASK = (1 << 63) - 1


def stratified_uniforms(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Latin-hypercube uniforms: along axis 0 each column has one draw in each of M strata."""
    m = shape[0]
    strata = rng.permuted(np.broadcast_to(np.arange(m).reshape((m,) + (1,) * (len(shape) - 1)),
                                          shape), axis=0)
    return (strata + rng.random(shape)) / m


def start_events(obs: Observation, first: int, cost: np.ndarray
                 ) -> tuple[list[float], list[tuple[float, int, int]]]:
    """The start of one rollout from the state ``obs`` sees, robot ``obs.robot`` taking
    ``first``: each robot's score so far (λ_j·1[on time] for one that arrived) and the heap of
    the others' next arrivals at a node, ``(time, robot, node)``, on the world's costs ``cost``."""
    s = obs.scenario
    net = s.network
    team = obs.team
    score = [0.0] * len(s.robots)
    events: list[tuple[float, int, int]] = []
    for j, robot in enumerate(s.robots):
        if team.status[j] == ARRIVED:
            score[j] += robot.weight * (team.since[j] <= robot.budget)
        elif team.status[j] == FAILED:
            continue
        elif j == obs.robot:
            events.append((obs.time + cost[j][first], j, int(net.head[first])))
        elif team.next_node[j] >= 0:
            edge = net.edge(int(team.node[j]), int(team.next_node[j]))
            events.append((max(obs.time, team.since[j] + cost[j][edge]), j,
                           int(team.next_node[j])))
        else:
            events.append((obs.time, j, int(team.node[j])))
    heapq.heapify(events)
    return score, events


def reveal_at(scenario: Scenario, node: int, state: np.ndarray, is_open: np.ndarray,
              closed_key: tuple[int, ...]) -> tuple[np.ndarray, tuple[int, ...]]:
    """Arriving at ``node`` in a sampled world reveals its unknown out-edges (``state`` is
    updated in place, by the engine's reveal rule): those edges and the new known-closed key."""
    out = scenario.network.out_of(node)
    new = out[state[out] == UNKNOWN]
    if len(new):
        state[new] = np.where(is_open[new], OPEN, CLOSED)
        shut = new[~is_open[new]]
        if len(shut):
            closed_key = tuple(sorted((*closed_key, *(int(e) for e in shut))))
    return new, closed_key


def stops(scenario: Scenario, j: int, node: int, now: float, steps: int) -> bool:
    """Whether robot j's rollout ends at ``node`` (failed): past 2·T_j, over 4·|V| steps, or
    in a zone it may not pass through (the graph engine's rules)."""
    net = scenario.network
    robot = scenario.robots[j]
    return now > TIME_BOUND * robot.budget or steps >= 4 * net.num_nodes or \
        bool(net.is_zone[node] and node != robot.origin)


@dataclass
class TeamRollout:
    """Rollout expert.

    A robot whose LET path ahead has no unknown edge left has a fixed route (LET never changes
    it, since reveals only close unknown edges), so it is scored there by its Gaussian on-time
    probability Φ((T_j − t − Σμ)/√Σσ²) instead of one sampled arrival (a conditional
    expectation: the same mean, less noise); it keeps moving in the rollout for what it reveals.

    Args:
        samples: sampled worlds per decision (all choices share them; Latin-hypercube draws).
        scouts: scout continuations tried besides LET (0 = the one-step rollout).
    """

    samples: int = ranged(32, 1)
    scouts: int = ranged(2, 0)
    name: str = field(default="rollout", init=False)
    _tables: ToGoCache | None = field(default=None, init=False, repr=False)
    _steps: LetStepsCache | None = field(default=None, init=False, repr=False)
    stretches: bool = field(default=True, init=False, repr=False)  # False: step by step
    _seed: int = field(default=0, init=False, repr=False)

    @property
    def tables(self) -> ToGoCache:
        """The least-μ trees and to-go moments of the scenario it was reset for."""
        return self._tables

    @property
    def seed(self) -> int:
        """The episode's seed of the sampled worlds."""
        return self._seed

    def reset(self, scenario: Scenario, seed: int) -> None:
        if self._tables is None or not self._tables.serves(scenario):
            self._tables = ToGoCache(scenario)
        if self._steps is None or self._steps.tables is not self._tables:
            self._steps = LetStepsCache(self._tables)
        self._seed = int(seed) & _SEED_MASK

    def decide(self, obs: Observation) -> int:
        if len(obs.choices) == 1:
            return int(obs.choices[0])
        values = self.values(obs)
        s = obs.scenario
        k = obs.knowledge
        tree = self._tables.tree(obs.destination, k.closed_key, k.state)
        let_total = s.mu[obs.choices] + tree.mu[s.network.head[obs.choices]]
        best = max(range(len(values)), key=lambda c: (round(values[c], 9), -let_total[c]))
        return int(obs.choices[best])

    def scout_targets(self, obs: Observation) -> list[int]:
        """Tails of the unknown edges on teammates' LET routes, most promising first."""
        if self.scouts <= 0:
            return []
        s = obs.scenario
        net = s.network
        state = obs.knowledge.state
        ranked: dict[int, float] = {}
        for j, robot in enumerate(s.robots):
            if j == obs.robot or obs.team.status[j] in (ARRIVED, FAILED):
                continue
            node = int(obs.team.node[j] if obs.team.next_node[j] < 0 else obs.team.next_node[j])
            route = self._tables.get(robot.destination, obs.knowledge).tree.path(net, node)
            for e in route[1:]:
                tail = int(net.tail[e])
                if state[e] == UNKNOWN and tail != obs.node:
                    score = robot.weight * (1.0 - s.p[e])
                    ranked[tail] = max(ranked.get(tail, 0.0), score)
        return sorted(ranked, key=lambda v: -ranked[v])[:self.scouts]

    def values(self, obs: Observation) -> np.ndarray:
        """Mean team score of each choice over the sampled worlds, by its best continuation."""
        return self.outcomes(obs)[1].sum(axis=3).mean(axis=2).max(axis=0)

    def outcomes(self, obs: Observation) -> tuple[list[int], np.ndarray]:
        """The continuations tried (−1 = LET, then the scout targets) and every robot's score
        λ_j·1[on time] in each: ``X[t, c, m, j]`` for continuation t, choice c, world m."""
        s = obs.scenario
        rng = np.random.default_rng([self._seed, obs.robot, len(obs.path), 17])
        unknown = np.flatnonzero(obs.knowledge.state == UNKNOWN)
        opens = stratified_uniforms(rng, (self.samples, len(unknown))) < s.p[unknown]
        draws = stratified_uniforms(rng, (self.samples, len(s.robots), len(s.mu)))
        costs = s.travel_time.quantile(s.mu, s.sigma, draws)
        targets = [-1] + self.scout_targets(obs)
        scores = np.zeros((len(targets), len(obs.choices), self.samples, len(s.robots)))
        start = Start(known=obs.knowledge.state.tolist(), unknown_out=np.bincount(
            s.network.tail[unknown], minlength=s.network.num_nodes).tolist())
        for m in range(self.samples):
            is_open = obs.knowledge.state != CLOSED
            is_open[unknown] = opens[m]
            world = SampledWorld(is_open.tolist(), costs[m].tolist())
            for t, via in enumerate(targets):
                for c, edge in enumerate(obs.choices):
                    score, events = start_events(obs, int(edge), world.cost)
                    scores[t, c, m] = run_team(obs, self._steps, start, events, score, world,
                                               via, self.stretches)
        return targets, scores
