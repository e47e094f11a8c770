"""One run of the whole team through one sampled world, every robot re-planning by LET.

The team rollout (`marvel_sumo.marvel.rollout`) values a choice by many such runs, so this is
its inner loop, written for speed in plain Python on lists. It is an event simulation in the
graph engine's order: robots arrive at nodes in time order (ties by robot, then node); arriving
reveals the node's unknown out-edges to the whole team (the engine's reveal rule), and the robot
takes LET's next edge on what the team knows then (`LetSteps`).

Most arrivals change nothing: no unknown edge leaves the node, the robot's route is the one it
had, and it is not yet scored. Such a stretch of a robot's route is walked at once
(`_Walk.ahead`); only the arrivals where something can happen go on the event heap. Whenever
the team learns something, every robot part-way along such a stretch re-plans from its first
arrival after that moment, which is exactly where the step-by-step simulation would first have
seen the news. The result is the step-by-step simulation's, to the last bit
(tests/test_marvel_experts.py checks it against a plain step-by-step run).

A robot is scored once the tree's path ahead of it has no unknown edge left: by its Gaussian
on-time probability Φ((T_j − t − Σμ)/√Σσ²) there (a conditional expectation: the same mean, less
noise), else by 1[arrival ≤ T_j]. Once every robot is scored or out, the run stops: nothing left
can change a score. A scored robot whose LET chain ahead is all known-open follows it without
re-planning (`LetSteps.fixed_chain`).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN
from marvel_sumo.engine.observation import Observation
from marvel_sumo.marvel.let_steps import LetSteps, LetStepsCache
from marvel_sumo.policies.reliable import path_on_time

TIME_BOUND = 2.0  # like the graph engine: a robot still travelling after 2·T_j has failed


@dataclass(frozen=True)
class SampledWorld:
    """One sampled world as lists: which edges are open, each robot's cost of each edge."""

    is_open: list[bool]
    cost: list[list[float]]


@dataclass(frozen=True)
class Start:
    """What every run from one observation shares (lists): the edges' states and, per node,
    how many of its out-edges are unknown."""

    known: list[int]
    unknown_out: list[int]


def run_team(obs: Observation, steps_cache: LetStepsCache, start: Start,
             events: list[tuple[float, int, int]], score: list[float], world: SampledWorld,
             via: int = -1, stretches: bool = True) -> list[float]:
    """Each robot's λ_j·1[on time] (or its Gaussian on-time probability once its route is
    fixed) in ``world``, from the state ``obs`` sees, given the first arrivals ``events``
    ``(time, robot, node)`` and the scores of robots already arrived (`start_events`); the
    deciding robot heads first for ``via`` when it is ≥ 0. ``stretches=False`` puts every
    arrival on the heap (the plain step-by-step simulation, for checking)."""
    return _Walk(obs, steps_cache, start, world, via, stretches).run(events, score)


class _Walk:
    """The state of one run (module docstring)."""

    def __init__(self, obs: Observation, steps_cache: LetStepsCache, start: Start,
                 world: SampledWorld, via: int, stretches: bool = True) -> None:
        s = obs.scenario
        self.stretches = stretches
        self.lists = steps_cache.lists
        self.lookup = steps_cache.get
        self.max_steps = 4 * s.network.num_nodes
        self.world = world
        self.state = list(start.known)
        self.unknown_out = list(start.unknown_out)
        self.closed_key = obs.knowledge.closed_key
        self.routes: dict[int, LetSteps] = {}  # by target, for routes_key
        self.routes_key = self.closed_key
        self.decider, self.via = obs.robot, via
        robots = s.robots
        n = len(robots)
        self.destination = [r.destination for r in robots]
        self.origin = [r.origin for r in robots]
        self.budget = [r.budget for r in robots]
        self.weight = [r.weight for r in robots]
        self.bound = [TIME_BOUND * r.budget for r in robots]
        self.scored = [False] * n
        self.fixed: list[dict[int, int] | None] = [None] * n  # a route no closure changes
        self.steps = [0] * n
        # an unknown edge on robot j's path ahead, kept while j keeps to that route
        self.unknown_ahead: list[tuple[LetSteps, int, int] | None] = [None] * n
        # robot j's stretch of uneventful arrivals before its next event: (time, node, steps
        # there, the unknown edge that keeps its route open there or −1)
        self.stretch: list[list[tuple[float, int, int, int]] | None] = [None] * n
        self.due = [0] * n  # the number of robot j's valid event on the heap
        self.heap: list[tuple[float, int, int, int]] = []

    def route(self, target: int) -> LetSteps:
        if self.closed_key is not self.routes_key:
            self.routes, self.routes_key = {}, self.closed_key
        found = self.routes.get(target)
        if found is None:
            found = self.routes[target] = self.lookup(target, self.closed_key)
        return found

    def run(self, events: list[tuple[float, int, int]], score: list[float]) -> list[float]:
        self.score = score
        self.heap = [(t, j, node, 0) for t, j, node in events]
        heapq.heapify(self.heap)
        self.pending = len(events)  # robots on their way and not scored yet
        scored, due, destination = self.scored, self.due, self.destination
        heap = self.heap
        while heap and self.pending:  # once every robot is scored, nothing can change a score
            now, j, node, number = heapq.heappop(heap)
            if number != due[j]:
                continue  # replaced when the team learned something
            self.stretch[j] = None
            if node == destination[j]:
                if not scored[j]:
                    score[j] += self.weight[j] * (now <= self.budget[j])
                    self.pending -= 1
                continue
            if self.unknown_out[node]:
                self.reveal(now, j, node)
            edge, head = self.decide(now, j, node)
            if edge < 0:
                self.pending -= not scored[j]
                continue  # failed or stranded
            self.walk(j, now + self.world.cost[j][edge], head)
        return score

    def reveal(self, now: float, j: int, node: int) -> None:
        """Robot j arriving at ``node`` at ``now`` reveals its unknown out-edges. A robot
        part-way along a stretch re-plans from its first arrival after this one if it may now
        choose differently: when an edge closed (its route may change), or when the unknown
        edge that kept its route open is now known (it may be scored)."""
        state, is_open = self.state, self.world.is_open
        self.unknown_out[node] = 0
        shut, revealed = [], []
        for e in self.lists.out[node]:
            if state[e] == UNKNOWN:
                revealed.append(e)
                if is_open[e]:
                    state[e] = OPEN
                else:
                    state[e] = CLOSED
                    shut.append(e)
        if shut:
            self.closed_key = tuple(sorted((*self.closed_key, *shut)))
        for i, stretch in enumerate(self.stretch):
            if stretch is None or i == j or self.fixed[i] is not None:
                continue  # a fixed route ignores news (`LetSteps.fixed_chain`)
            for k, (t, at, steps, _) in enumerate(stretch):
                if t > now or (t == now and i > j):  # the heap's order: (time, robot, node)
                    if shut or any(ahead in revealed for *_, ahead in stretch[k:]):
                        self.stretch[i] = None
                        self.steps[i] = steps
                        self.unknown_ahead[i] = None
                        self.push(i, t, at)
                    break

    def push(self, j: int, t: float, node: int) -> None:
        self.due[j] += 1
        heapq.heappush(self.heap, (t, j, node, self.due[j]))

    def decide(self, now: float, j: int, node: int) -> tuple[int, int]:
        """Robot j's next edge and its head at ``node`` (−1, −1: failed or stranded), scoring
        it when its route ahead is now fixed."""
        lists = self.lists
        if now > self.bound[j] or self.steps[j] >= self.max_steps or \
                (lists.is_zone[node] and node != self.origin[j]):
            return -1, -1  # failed (the graph engine's rules)
        fixed = self.fixed[j]
        if fixed is not None:
            edge = fixed[node]
            self.steps[j] += 1
            return edge, lists.head[edge]
        destination = self.destination[j]
        target = destination
        if j == self.decider and self.via >= 0:
            if node == self.via:
                self.via = -1
            else:
                target = self.via
        route = self.route(target)
        edge, head, total = route.step(node, self.state)
        if edge < 0 and target != destination:
            self.via, target = -1, destination
            route = self.route(target)
            edge, head, total = route.step(node, self.state)
        if edge < 0:
            return -1, -1  # stranded
        # (a scouting robot's route ahead is not fixed yet: it is scored on arrival)
        if target == destination and not self.scored[j] and \
                self.unknown_ahead_of(j, route, head) < 0:
            self.scored[j] = True
            self.pending -= 1
            self.fixed[j] = route.fixed_chain(head, destination, self.state)
            self.score_fixed(j, now, edge, head, total, route)
        self.steps[j] += 1
        return edge, head

    def unknown_ahead_of(self, j: int, route: LetSteps, head: int) -> int:
        """The first unknown edge on ``route``'s path from ``head`` (−1: none). One found the
        step before is still ahead, and still the first, while j keeps to that path."""
        known = self.unknown_ahead[j]
        if known is not None and known[0] is route and known[1] == head and \
                self.state[known[2]] == UNKNOWN:
            unknown = known[2]
        else:
            unknown = route.first_unknown(head, self.state)
        self.unknown_ahead[j] = (route, route.after(head), unknown) if unknown >= 0 else None
        return unknown

    def score_fixed(self, j: int, now: float, edge: int, head: int, total: float,
                    route: LetSteps) -> None:
        """Robot j's route from ``head`` (over ``edge``, Σμ ``total``) is fixed: its Gaussian
        on-time probability, weighted."""
        self.score[j] += self.weight[j] * float(path_on_time(
            self.budget[j] - now, total, self.lists.sigma[edge] ** 2 + route.tree.var[head]))

    def walk(self, j: int, t: float, node: int) -> None:
        """Robot j arrives at ``node`` at ``t``: walk its uneventful arrivals at once and put
        its next eventful one on the heap."""
        lists, cost = self.lists, self.world.cost[j]
        destination, origin, bound = self.destination[j], self.origin[j], self.bound[j]
        unknown_out, is_zone, steps = self.unknown_out, lists.is_zone, self.steps[j]
        fixed = self.fixed[j]  # (a fixed route is the destination's; it is never re-planned)
        via = self.via if j == self.decider else -1
        target = via if via >= 0 else destination
        route = self.route(target) if fixed is None else None
        keeps_score = target == destination and not self.scored[j]
        stretch: list[tuple[float, int, int, int]] = []
        while self.stretches and node != destination and not unknown_out[node] and \
                t <= bound and steps < self.max_steps and \
                not (is_zone[node] and node != origin) and node != via:
            if fixed is not None:
                edge = fixed[node]
                head = lists.head[edge]
            else:
                edge, head, _ = route.step(node, self.state)
                if edge < 0:
                    break  # stranded: an event
                ahead = self.unknown_ahead_of(j, route, head) if keeps_score else -1
                if keeps_score and ahead < 0:
                    break  # scored here: an event
                stretch.append((t, node, steps, ahead))
            steps += 1
            t += cost[edge]
            node = head
        self.steps[j] = steps
        self.stretch[j] = stretch or None
        self.push(j, t, node)
