"""The SUMO engine: team episodes as a libsumo co-simulation, by the rules of DESIGN §1 and §3.

An episode (scenario, episode seed):

1. Closures come from :func:`~marvel_sumo.engine.world.sample_open` with the episode seed, as in
   the graph engine, and are applied in SUMO to all traffic before the first step.
2. Background traffic (the bundle's unrouted trips, routed by SUMO around the closures) runs for
   ``warmup_s`` seconds; then the robots start, all at once: robot time 0.
3. A robot *arrives at a node* at its decision point: when its driving distance along its route
   to the junction at the end of its last planned edge is at most ``lookahead_m`` (the place it
   must choose its turn). Only then are that node's out-edge states read from SUMO through
   libsumo into the team knowledge, and the policy asked. As in the graph engine, all robots
   arriving in the same simulation step reveal first, then decide in robot order. The route is
   kept as [current edge, next edge].
4. Times are SUMO's clock converted to the scenario's time unit (the bundle's units table);
   budgets are compared in that unit. A robot still travelling after ``time_bound_factor ·
   budget`` is removed and fails ("time_bound"); one with no open out-edge it can turn onto is
   removed and fails ("stranded").

Robots are vehicles of the bundle's ``robot`` type; each robot's speed factor is drawn from the
episode seed (``1 + robot_speed_dev · z``, truncated at ±2 deviations). SUMO's own seed is drawn
from the episode seed too, so the same seed gives the same result. One simulation runs per
process; :meth:`SumoEngine.episodes` runs episodes in parallel in worker processes.
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from marvel_sumo.backends import episodes_on, make_backend
from marvel_sumo.engine.graph import allowed_choices
from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.observation import (ARRIVED, DECIDING, FAILED, MOVING, Observation, TeamView,
                                            policy_seed)
from marvel_sumo.engine.result import (LATE, STEP_LIMIT, STRANDED, TIME_BOUND, EpisodeResult,
                                       Reveal, RobotOutcome)
from marvel_sumo.engine.world import sample_open
from marvel_sumo.errors import PolicyError
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.convert import cached_bundle, fingerprint
from marvel_sumo.sumo.plainxml import write_edge_data
from marvel_sumo.sumo.session import (Simulation, close_edges, edge_is_open, successors,
                                      sumo_command)

log = logging.getLogger(__name__)

#: A robot that left the simulation without reaching its destination (a collision teleport).
VANISHED = "vanished"
_SUMO_SEED_STREAM, _SPEED_STREAM = 11, 12


def sumo_seed(episode_seed: int) -> int:
    """SUMO's own ``--seed`` for an episode (drawn from the episode seed)."""
    return int(np.random.default_rng([episode_seed, _SUMO_SEED_STREAM]).integers(0, 2**31 - 1))


def robot_vehicle(robot_id: str) -> str:
    """The SUMO vehicle id of a robot."""
    return f"robot.{robot_id}"


@dataclass
class _NetView:
    """What one process keeps about a bundle: SUMO ids, and lane lengths and turns as SUMO built
    them (read at the first start)."""

    bundle: Bundle
    ids: list[str]
    index: dict[str, int]
    length_m: np.ndarray | None = None
    turns: list[frozenset[int]] | None = None


_VIEWS: dict[tuple[str, str], _NetView] = {}
_DIGESTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class SumoEngine:
    """Runs team episodes in SUMO through libsumo.

    Args:
        bundle: a bundle folder (``marvel-sumo convert``); default: the scenario network's cached
            bundle, converted on first use.
        demand_scale: the share of the trip table when the bundle is converted on demand.
        background: run the bundle's background traffic.
        robot_speed_dev: standard deviation of the robots' speed factors (0: all drive at 1.0).
        lookahead_m: the decision point's distance before the junction (metres).
        warmup_s: seconds of background traffic before the robots start.
        time_bound_factor: a robot still travelling after ``factor · budget`` fails.
        max_steps: decisions allowed per robot (default ``4 · |V|``).
        workers: worker processes for :meth:`episodes` (1: run in this process).
        keep: a folder for SUMO's own outputs per episode (tripinfo, edge data).
    """

    bundle: str | None = None
    demand_scale: float | None = None
    background: bool = True
    robot_speed_dev: float = 0.1
    lookahead_m: float = 150.0
    warmup_s: float = 300.0
    time_bound_factor: float = 2.0
    max_steps: int | None = None
    workers: int = 1
    keep: str | None = None
    name: str = "sumo"

    # -- bundle ----------------------------------------------------------------------------
    def resolve_bundle(self, scenario: Scenario) -> Bundle:
        """The bundle this engine runs ``scenario`` in."""
        return self._view(scenario).bundle

    def _view(self, scenario: Scenario) -> _NetView:
        net = scenario.network
        digest = _DIGESTS.get(net)
        if digest is None:
            digest = _DIGESTS[net] = fingerprint(net, None, 0)
        key = (self.bundle or f"cache:{self.demand_scale}", digest)
        view = _VIEWS.get(key)
        if view is None:
            bundle = (Bundle.load(self.bundle) if self.bundle else
                      cached_bundle(net, self.demand_scale))
            ids = bundle.edge_ids(net)
            view = _NetView(bundle, ids, {sid: e for e, sid in enumerate(ids)})
            _VIEWS[key] = view
        return view

    # -- one episode -----------------------------------------------------------------------
    def run_episode(self, scenario: Scenario, policy, episode_seed: int) -> EpisodeResult:
        """One episode of ``policy`` on ``scenario`` in SUMO, the truth drawn from the seed."""
        view = self._view(scenario)
        is_open = sample_open(scenario, episode_seed)
        command = sumo_command(view.bundle, sumo_seed(episode_seed), self.background,
                               *self._keep_options(episode_seed))
        policy.reset(scenario, policy_seed(episode_seed))
        with Simulation(command) as traci:
            if view.turns is None:
                turns = successors(traci, view.ids)
                view.turns = [frozenset(view.index[s] for s in t if s in view.index)
                              for t in turns]
                view.length_m = np.array([traci.lane.getLength(f"{sid}_0") for sid in view.ids])
            close_edges(traci, [view.ids[e] for e in np.flatnonzero(~is_open)])
            if self.background and self.warmup_s > 0:
                traci.simulationStep(self.warmup_s)
            return _Episode(self, scenario, policy, episode_seed, view, traci).run()

    def _keep_options(self, episode_seed: int) -> tuple[list[Path], list[str]]:
        if not self.keep:
            return [], []
        folder = Path(self.keep)
        folder.mkdir(parents=True, exist_ok=True)
        tag = f"{episode_seed:x}"
        additional = write_edge_data(folder / f"edgedata.{tag}.add.xml",
                                     str((folder / f"edgedata.{tag}.xml").resolve()), 60.0)
        return [additional], ["--tripinfo-output", str(folder / f"tripinfo.{tag}.xml")]

    # -- many episodes ---------------------------------------------------------------------
    def prepared(self, scenario: Scenario) -> "SumoEngine":
        """This engine with its bundle resolved (converted once, here), ready for workers."""
        return replace(self, bundle=str(self.resolve_bundle(scenario).directory), workers=1)

    def episodes(self, scenario: Scenario, spec, seeds: Iterable[int]) -> Iterator[EpisodeResult]:
        """Results for ``seeds`` in order; ``workers > 1`` runs them in worker processes."""
        return episodes_on(make_backend("process", self.workers), self.prepared(scenario),
                           scenario, spec, seeds)


class _Episode:
    """The step loop of one episode (state lives here, the engine stays immutable)."""

    def __init__(self, engine: SumoEngine, scenario: Scenario, policy, seed: int,
                 view: _NetView, traci) -> None:
        self.engine, self.scenario, self.policy, self.seed = engine, scenario, policy, seed
        self.view, self.traci = view, traci
        self.net = scenario.network
        self.units = view.bundle.units
        robots = scenario.robots
        self.knowledge = Knowledge(scenario.p)
        self.team = TeamView(scenario)
        self.outcomes = [RobotOutcome(robot=i, path=[r.origin]) for i, r in enumerate(robots)]
        self.reveals: list[Reveal] = []
        self.vehicles = [robot_vehicle(r.id) for r in robots]
        self.last_edge = [-1] * len(robots)  # the last planned edge of each robot's route
        self.active = [True] * len(robots)
        self.departed = [False] * len(robots)
        self.max_steps = engine.max_steps or 4 * self.net.num_nodes
        self.bound_s = [self.units.seconds(engine.time_bound_factor * r.budget) for r in robots]
        z = np.random.default_rng([seed, _SPEED_STREAM]).standard_normal(len(robots))
        self.speed_factor = 1.0 + engine.robot_speed_dev * np.clip(z, -2.0, 2.0)
        self.start = traci.simulation.getTime()

    def now(self) -> float:
        """Robot time: seconds since the robots started, in the scenario's time unit."""
        return float(self.units.from_seconds(self.traci.simulation.getTime() - self.start))

    def run(self) -> EpisodeResult:
        traci = self.traci
        self.arrive([i for i in range(len(self.vehicles)) if self.active[i]], origin=True)
        while any(self.active):
            traci.simulationStep()
            for vehicle in traci.simulation.getArrivedIDList():
                if vehicle in self.vehicles:
                    self.finish(self.vehicles.index(vehicle))
            for vehicle in traci.simulation.getDepartedIDList():
                if vehicle in self.vehicles:
                    self.departed[self.vehicles.index(vehicle)] = True
            elapsed = traci.simulation.getTime() - self.start
            for i in range(len(self.vehicles)):
                if self.active[i] and elapsed > self.bound_s[i]:
                    self.fail(i, TIME_BOUND)
            reaching = self.reaching()
            while reaching:  # a robot on a short edge may reach its next node at once
                self.arrive(reaching)
                reaching = self.reaching()
        return EpisodeResult(seed=self.seed, engine=self.engine.name, robots=self.outcomes,
                             reveals=self.reveals,
                             weights=tuple(r.weight for r in self.scenario.robots))

    def reaching(self) -> list[int]:
        """Robots whose decision point at the end of their planned route has come (robot order)."""
        found = []
        for i, vehicle in enumerate(self.vehicles):
            if not (self.active[i] and self.departed[i]):
                continue
            edge = self.last_edge[i]
            if int(self.net.head[edge]) == self.scenario.robots[i].destination:
                continue
            distance = self.traci.vehicle.getDrivingDistance(
                vehicle, self.view.ids[edge], float(self.view.length_m[edge]))
            # SUMO's "invalid" distance is a large negative number: deciding then beats
            # letting the robot run off the end of its route.
            if distance <= self.engine.lookahead_m:
                found.append(i)
        return found

    def arrive(self, robots: list[int], origin: bool = False) -> None:
        """``robots`` reach their next node now: all reveal first, then decide in robot order."""
        now = self.now()
        net, team = self.net, self.team
        for i in robots:
            node = self.scenario.robots[i].origin if origin else int(net.head[self.last_edge[i]])
            team.node[i], team.next_node[i], team.since[i] = node, -1, now
            team.status[i] = DECIDING
            out = net.out_of(node)
            observed = np.ones(net.num_edges, dtype=bool)
            observed[out] = [edge_is_open(self.traci, self.view.ids[e]) for e in out]
            for e in self.knowledge.reveal(out, observed):
                self.reveals.append(Reveal(edge=e, time=now, open=bool(observed[e]), robot=i))
        for i in robots:
            self.decide(i, now, origin)

    def decide(self, i: int, now: float, origin: bool) -> None:
        node = int(self.team.node[i])
        outcome = self.outcomes[i]
        choices = allowed_choices(self.scenario, self.knowledge, i, node)
        if not origin:  # SUMO's turns: only edges the current one connects to
            turns = self.view.turns[self.last_edge[i]]
            choices = choices[[int(e) in turns for e in choices]]
        if len(choices) == 0:
            return self.fail(i, STRANDED)
        if outcome.decisions >= self.max_steps:
            return self.fail(i, STEP_LIMIT)
        obs = Observation(scenario=self.scenario, robot=i, node=node, time=now,
                          knowledge=self.knowledge.view(), team=self.team, choices=choices,
                          path=tuple(outcome.path))
        edge = int(self.policy.decide(obs))
        if edge not in choices:
            raise PolicyError(f"policy {getattr(self.policy, 'name', self.policy)!r} chose edge "
                              f"{edge}, not an open out-edge of node "
                              f"{self.net.node_ids[node]} (choices {choices.tolist()})")
        self.drive(i, edge, origin)
        outcome.decisions += 1
        head = int(self.net.head[edge])
        outcome.path.append(head)
        self.team.next_node[i], self.team.status[i] = head, MOVING

    def drive(self, i: int, edge: int, origin: bool) -> None:
        """Extend robot ``i``'s route by ``edge`` (at its origin: insert the vehicle on it)."""
        traci, vehicle, sumo_edge = self.traci, self.vehicles[i], self.view.ids[edge]
        if origin:
            route = f"route.{vehicle}"
            traci.route.add(route, [sumo_edge])
            traci.vehicle.add(vehicle, route, typeID="robot", depart="now", departLane="best",
                              departSpeed="max")
            traci.vehicle.setSpeedFactor(vehicle, float(self.speed_factor[i]))
        else:
            route = traci.vehicle.getRoute(vehicle)[traci.vehicle.getRouteIndex(vehicle):]
            traci.vehicle.setRoute(vehicle, [*route, sumo_edge])
        self.last_edge[i] = edge

    def finish(self, i: int) -> None:
        """Robot ``i``'s vehicle left SUMO: arrived at its destination, or vanished."""
        outcome, robot = self.outcomes[i], self.scenario.robots[i]
        self.active[i] = False
        if self.last_edge[i] < 0 or int(self.net.head[self.last_edge[i]]) != robot.destination:
            outcome.failure = VANISHED
            self.team.status[i] = FAILED
            return
        now = self.now()
        self.team.node[i], self.team.next_node[i], self.team.since[i] = robot.destination, -1, now
        self.team.status[i] = ARRIVED
        outcome.arrival_time = now
        outcome.on_time = now <= robot.budget
        outcome.failure = None if outcome.on_time else LATE

    def fail(self, i: int, reason: str) -> None:
        self.active[i] = False
        self.team.status[i] = FAILED
        self.outcomes[i].failure = reason
        if self.departed[i] or self.last_edge[i] >= 0:
            try:
                self.traci.vehicle.remove(self.vehicles[i])
            except self.traci.TraCIException:
                pass  # not inserted yet and already discarded: nothing to remove
