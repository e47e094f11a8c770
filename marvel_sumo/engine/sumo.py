"""The SUMO engine: team episodes as a libsumo co-simulation, by the rules of DESIGN §1 and §3.

An episode (scenario, episode seed):

1. The background traffic starts from the bundle's warm state (:mod:`marvel_sumo.sumo.warm`:
   ``warmup_s`` seconds of traffic, saved once), with SUMO's seed and later departures varied by
   the episode seed. Without background the robots start in an empty network at time 0.
2. Closures come from :func:`~marvel_sumo.engine.world.sample_open` with the episode seed, as in
   the graph engine, and are applied in SUMO to all traffic before the first step. Background
   vehicles whose route meets a closure get SUMO's rerouting device and are rerouted when they
   enter the network (or at once, for those of the warm state), to their destination junction;
   vehicles standing on a closed edge are taken out, and vehicles that start on a closed edge or
   that no route takes around the closures are dropped: all are counted (:class:`Traffic`).
3. The robots start, all at once: robot time 0. A robot *arrives at a node* at its decision
   point: when its driving distance along its route to the junction at the end of its last
   planned edge is at most its lookahead (the place it must choose its turn: ``lookahead_m``,
   more on multi-lane edges so the robot can reach its turning lane). Only then are that node's
   out-edge states read from SUMO through libsumo into the team knowledge, and the policy asked.
   As in the graph engine, all robots arriving in the same simulation step reveal first, then
   decide in robot order. The route is kept as [current edge, next edge].
4. Times are SUMO's clock converted to the scenario's time unit (the bundle's units table);
   budgets are compared in that unit. A robot still travelling after ``time_bound_factor ·
   budget`` is removed and fails ("time_bound"); one with no open out-edge it can turn onto is
   removed and fails ("stranded"); one SUMO teleports out of a jam fails ("teleported"); one
   that leaves the network at the end of its route away from its destination missed its
   decision point and fails ("missed_turn").

Robots are vehicles of the bundle's ``robot`` type. Their speed factor is redrawn on every edge
they enter (``1 + robot_speed_dev · z``, z standard normal truncated at ±2, drawn from the
episode seed, the robot and its edge count), so robot times vary per edge as in the graph model.
Each result carries the episode's traffic figures (:class:`Traffic`). One simulation runs per
process; :meth:`SumoEngine.episodes` runs episodes in parallel in worker processes.
"""

from __future__ import annotations

import hashlib
import logging
import weakref
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from marvel_sumo.backends import episodes_on, make_backend
from marvel_sumo.engine.graph import allowed_choices
from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.replay import Replays
from marvel_sumo.engine.observation import (ARRIVED, DECIDING, FAILED, MOVING, Observation, TeamView,
                                            policy_seed)
from marvel_sumo.engine.result import (LATE, STEP_LIMIT, STRANDED, TIME_BOUND, EpisodeResult,
                                       Reveal, RobotOutcome)
from marvel_sumo.engine.world import sample_open
from marvel_sumo.errors import MarvelError, PolicyError
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.sumo.bundle import Bundle, shipped_bundle
from marvel_sumo.sumo.convert import cached_bundle, fingerprint
from marvel_sumo.sumo.plainxml import write_edge_data
from marvel_sumo.sumo.session import (STEP_LENGTH_S, Simulation, close_edges, edge_is_open,
                                      libsumo_module, successors, sumo_command)
from marvel_sumo.sumo.warm import episode_options, warm_state

log = logging.getLogger(__name__)

#: A robot SUMO teleported out of a jam (it skipped edges, so its decisions are void).
TELEPORTED = "teleported"
#: A robot that reached the end of its route away from its destination: it passed its
#: decision point within one step (a lookahead too short for its speed).
MISSED_TURN = "missed_turn"
_SUMO_SEED_STREAM, _SPEED_STREAM = 11, 12
#: Metres a robot needs per lane it may have to cross to reach its turning lane.
LANE_CHANGE_M = 60.0


def sumo_seed(episode_seed: int) -> int:
    """SUMO's own ``--seed`` for an episode (drawn from the episode seed)."""
    return int(np.random.default_rng([episode_seed, _SUMO_SEED_STREAM]).integers(0, 2**31 - 1))


def robot_vehicle(robot_id: str) -> str:
    """The SUMO vehicle id of a robot."""
    return f"robot.{robot_id}"


@dataclass
class Traffic:
    """What SUMO's traffic did in one episode (counts of vehicles, robot seconds)."""

    teleports: int = 0
    cleared: int = 0        # background vehicles standing on a closed edge at the start
    rerouted: int = 0       # background vehicles sent around a closure
    dropped: int = 0        # background vehicles no route takes around the closures
    robot_insertion_delay_s: list[float] = field(default_factory=list)
    robot_time_loss_s: list[float] = field(default_factory=list)
    #: per robot, (edge index, seconds) of each edge it left: from leaving the edge before (or
    #: departing) to leaving this one, the junction at its start included (the TNTP link model)
    robot_edge_times: list[list[tuple[int, float]]] = field(default_factory=list)


@dataclass(eq=False)
class SumoEpisodeResult(EpisodeResult):
    """An :class:`EpisodeResult` with the episode's :class:`Traffic`."""

    traffic: Traffic = field(default_factory=Traffic)

    def __eq__(self, other) -> bool:
        return (isinstance(other, EpisodeResult) and self.seed == other.seed
                and self.robots == other.robots and self.reveals == other.reveals
                and getattr(other, "traffic", self.traffic) == self.traffic)


@dataclass
class _NetView:
    """What one process keeps about a bundle: SUMO ids, and lane lengths, lanes and turns as
    SUMO built them (read at the first start)."""

    bundle: Bundle
    ids: list[str]
    index: dict[str, int]
    length_m: np.ndarray | None = None
    lanes: np.ndarray | None = None
    speed_ms: np.ndarray | None = None
    turns: list[frozenset[int]] | None = None


_VIEWS: dict[tuple[str, str], _NetView] = {}
_REPLAYS: dict[tuple[str, str], Replays] = {}
#: The engine's fields an episode depends on (the bundle itself by its identity).
_EPISODE_FIELDS = ("background", "robot_speed_dev", "lookahead_m", "warmup_s",
                   "time_bound_factor", "max_steps")
_DIGESTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class SumoEngine:
    """Runs team episodes in SUMO through libsumo.

    Args:
        bundle: a bundle folder (``marvel-sumo convert``); default: the bundle shipped with the
            network (``sumo/`` next to its files), else its cached bundle, converted on first use.
        demand_scale: the share of the trip table when the bundle is converted on demand.
        background: run the bundle's background traffic.
        robot_speed_dev: standard deviation of the robots' per-edge speed factors (0: 1.0).
        lookahead_m: the decision point's least distance before the junction (metres); more on
            multi-lane edges (:data:`LANE_CHANGE_M` per lane) and never under two steps of
            driving at the edge's top speed.
        warmup_s: seconds of background traffic before the robots start (the warm state).
        time_bound_factor: a robot still travelling after ``factor · budget`` fails.
        max_steps: decisions allowed per robot (default ``4 · |V|``).
        workers: worker processes for :meth:`episodes` (1: run in this process).
        keep: a folder for SUMO's own outputs per episode (tripinfo, edge data).
        fcd: a folder for the robots' floating-car data and vehroutes per episode.
        gui: run in sumo-gui through TraCI (one episode at a time; needs a display).
        replays: a folder of recorded episodes (:mod:`marvel_sumo.engine.replay`): a policy
            that would make exactly the decisions of an episode recorded there on the same
            seed gets that episode's result without a simulation; every simulated episode is
            recorded. Results are the same as without it. Ignored with ``keep``, ``fcd`` or
            ``gui`` (they need the simulation's own outputs).
    """

    bundle: str | None = None
    demand_scale: float | None = None
    background: bool = True
    robot_speed_dev: float = 0.1
    lookahead_m: float = 150.0
    warmup_s: float = 900.0
    time_bound_factor: float = 2.0
    max_steps: int | None = None
    workers: int = 1
    keep: str | None = None
    fcd: str | None = None
    gui: bool = False
    replays: str | None = None
    name: str = "sumo"

    def __post_init__(self) -> None:
        if self.lookahead_m <= 0:
            raise MarvelError(f"the lookahead must be > 0 m, got {self.lookahead_m:g}")
        if self.robot_speed_dev < 0 or self.robot_speed_dev >= 0.5:
            raise MarvelError(f"the robots' speed deviation must be in [0, 0.5), got "
                              f"{self.robot_speed_dev:g}")
        if self.gui and self.workers > 1:
            raise MarvelError("--gui shows one simulation: use --workers 1")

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
            shipped = None if self.bundle or self.demand_scale is not None else \
                shipped_bundle(net)
            bundle = (Bundle.load(self.bundle) if self.bundle else
                      shipped or cached_bundle(net, self.demand_scale))
            ids = bundle.edge_ids(net)
            view = _NetView(bundle, ids, {sid: e for e, sid in enumerate(ids)})
            _VIEWS[key] = view
        return view

    def lookahead(self, view: _NetView) -> np.ndarray:
        """Per edge, the decision point's distance before its end (metres)."""
        top = view.speed_ms * (1 + 2 * self.robot_speed_dev) * STEP_LENGTH_S
        return np.maximum.reduce([np.full(len(view.ids), self.lookahead_m), 2 * top,
                                  LANE_CHANGE_M * view.lanes])

    def prepare(self, scenario: Scenario) -> Bundle:
        """Resolve the bundle and make its warm state (once, before any worker starts)."""
        bundle = self.resolve_bundle(scenario)
        if self.background and self.warmup_s > 0 and bundle.file("trips") is not None:
            warm_state(bundle, self.warmup_s)
        return bundle

    # -- one episode -----------------------------------------------------------------------
    def run_episode(self, scenario: Scenario, policy, episode_seed: int) -> EpisodeResult:
        """One episode of ``policy`` on ``scenario`` in SUMO, the truth drawn from the seed."""
        if self.replays and not (self.keep or self.fcd or self.gui):
            return self._replays(scenario).run(scenario, policy, episode_seed, self._simulate)
        return self._simulate(scenario, policy, episode_seed)

    def _replays(self, scenario: Scenario) -> Replays:
        """The recorded episodes of this engine's setting on ``scenario``'s bundle."""
        bundle = self.resolve_bundle(scenario)
        setting = {name: getattr(self, name) for name in _EPISODE_FIELDS}
        setting.update(bundle=f"{bundle.name}-{bundle.identity}", sumo=libsumo_module().__version__)
        key = hashlib.sha256(repr(sorted(setting.items())).encode()).hexdigest()[:16]
        replays = _REPLAYS.get((self.replays, key))
        if replays is None:
            replays = _REPLAYS[(self.replays, key)] = Replays(self.replays, key)
        return replays

    def replayed(self, scenario: Scenario) -> int:
        """Episodes this process has taken from recorded ones so far, in this engine's setting
        on ``scenario``'s bundle (0 without ``replays``)."""
        return self._replays(scenario).replayed if self.replays else 0

    def _simulate(self, scenario: Scenario, policy, episode_seed: int) -> EpisodeResult:
        view = self._view(scenario)
        is_open = sample_open(scenario, episode_seed)
        start = []
        if self.background and self.warmup_s > 0 and view.bundle.file("trips") is not None:
            start = episode_options(view.bundle, self.warmup_s)
        additional, outputs = self._output_options(scenario, episode_seed)
        command = sumo_command(view.bundle, sumo_seed(episode_seed), self.background,
                               additional, [*start, *outputs])
        policy.reset(scenario, policy_seed(episode_seed))
        with Simulation(command, gui=self.gui) as traci:
            if view.turns is None:
                turns = successors(traci, view.ids)
                view.turns = [frozenset(view.index[s] for s in t if s in view.index)
                              for t in turns]
                view.length_m = np.array([traci.lane.getLength(f"{sid}_0") for sid in view.ids])
                view.lanes = np.array([traci.edge.getLaneNumber(sid) for sid in view.ids])
                view.speed_ms = np.array([traci.lane.getMaxSpeed(f"{sid}_0")
                                          for sid in view.ids])
            closed = [view.ids[e] for e in np.flatnonzero(~is_open)]
            close_edges(traci, closed)
            episode = _Episode(self, scenario, policy, episode_seed, view, traci, set(closed))
            return episode.run()

    def _output_options(self, scenario: Scenario, episode_seed: int
                        ) -> tuple[list[Path], list[str]]:
        additional, options = [], []
        tag = f"{episode_seed:x}"
        if self.keep:
            folder = Path(self.keep)
            folder.mkdir(parents=True, exist_ok=True)
            additional.append(write_edge_data(folder / f"edgedata.{tag}.add.xml",
                                              str((folder / f"edgedata.{tag}.xml").resolve()),
                                              60.0))
            options += ["--tripinfo-output", str(folder / f"tripinfo.{tag}.xml")]
        if self.fcd:
            folder = Path(self.fcd)
            folder.mkdir(parents=True, exist_ok=True)
            robots = ",".join(robot_vehicle(r.id) for r in scenario.robots)
            options += ["--fcd-output", str(folder / f"fcd.{tag}.xml"),
                        "--device.fcd.explicit", robots,
                        "--vehroute-output", str(folder / f"vehroutes.{tag}.xml"),
                        "--device.vehroute.explicit", robots,
                        "--vehroute-output.exit-times"]
        return additional, options

    # -- many episodes ---------------------------------------------------------------------
    def prepared(self, scenario: Scenario) -> "SumoEngine":
        """This engine with its bundle resolved (converted once, here), ready for workers."""
        bundle = self.prepare(scenario)  # convert and warm once, here, not in every worker
        return replace(self, bundle=str(bundle.directory), workers=1)

    def episodes(self, scenario: Scenario, spec, seeds: Iterable[int]) -> Iterator[EpisodeResult]:
        """Results for ``seeds`` in order; ``workers > 1`` runs them in worker processes."""
        return episodes_on(make_backend("process", self.workers), self.prepared(scenario),
                           scenario, spec, seeds)


class _Closures:
    """Keeps background traffic off the episode's closed edges (the rerouting device)."""

    def __init__(self, traci, closed: set[str], traffic: Traffic, robots: set[str]) -> None:
        self.traci, self.closed, self.traffic, self.robots = traci, closed, traffic, robots

    def start(self) -> None:
        """Vehicles of the warm state: off closed edges, routed around the closures."""
        traci = self.traci
        if not self.closed:
            return
        for vehicle in traci.vehicle.getIDList():
            if traci.vehicle.getRoadID(vehicle) in self.closed or (
                    traci.vehicle.getRoadID(vehicle).startswith(":")
                    and self._next_edge(vehicle) in self.closed):
                traci.vehicle.remove(vehicle)
                self.traffic.cleared += 1
            else:
                self.reroute(vehicle)
        self.loaded(traci.simulation.getLoadedIDList())

    def _next_edge(self, vehicle: str) -> str | None:
        route = self.traci.vehicle.getRoute(vehicle)
        index = self.traci.vehicle.getRouteIndex(vehicle) + 1
        return route[index] if index < len(route) else None

    def _meets_closure(self, vehicle: str, ahead_only: bool = True) -> bool:
        route = self.traci.vehicle.getRoute(vehicle)
        index = max(0, self.traci.vehicle.getRouteIndex(vehicle)) + (1 if ahead_only else 0)
        return not self.closed.isdisjoint(route[index:])

    def loaded(self, vehicles) -> None:
        """Vehicles loaded this step whose first edge is closed cannot enter: dropped. (The
        others are rerouted once inserted; giving a vehicle the device before its insertion
        crashes SUMO 1.28.)"""
        if not self.closed:
            return
        traci = self.traci
        for vehicle in vehicles:
            if vehicle in self.robots:
                continue
            try:
                if traci.vehicle.getRoute(vehicle)[0] in self.closed:
                    traci.vehicle.remove(vehicle)
                    self.traffic.dropped += 1
            except traci.TraCIException:
                pass  # loaded and already gone (taken off a closed edge)

    def departed(self, vehicles) -> None:
        if self.closed:
            for vehicle in vehicles:
                if vehicle not in self.robots:
                    self.reroute(vehicle)

    def reroute(self, vehicle: str) -> None:
        """Send ``vehicle`` around the closures, or drop it if no route does."""
        traci = self.traci
        if not self._meets_closure(vehicle):
            return
        traci.vehicle.setParameter(vehicle, "has.rerouting.device", "true")
        try:
            traci.vehicle.rerouteTraveltime(vehicle, False)
        except traci.TraCIException:
            pass
        if self._meets_closure(vehicle) and not self._to_destination_junction(vehicle):
            traci.vehicle.remove(vehicle)
            self.traffic.dropped += 1
            return
        self.traffic.rerouted += 1

    def _to_destination_junction(self, vehicle: str) -> bool:
        """Route to the fastest open edge into the destination junction (its last edge may be
        closed or reachable only through a closure)."""
        traci = self.traci
        route = traci.vehicle.getRoute(vehicle)
        here = route[max(0, traci.vehicle.getRouteIndex(vehicle))]
        target = traci.edge.getToJunction(route[-1])
        best = None
        for edge in traci.junction.getIncomingEdges(target):
            if edge in self.closed or edge.startswith(":"):
                continue
            found = traci.simulation.findRoute(here, edge, traci.vehicle.getTypeID(vehicle))
            if found.edges and self.closed.isdisjoint(found.edges[1:]) and (
                    best is None or found.travelTime < best.travelTime):
                best = found
        if best is None:
            return False
        try:
            traci.vehicle.setRoute(vehicle, list(best.edges))
        except traci.TraCIException:
            return False
        return True


class _Episode:
    """The step loop of one episode (state lives here, the engine stays immutable)."""

    def __init__(self, engine: SumoEngine, scenario: Scenario, policy, seed: int,
                 view: _NetView, traci, closed: set[str]) -> None:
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
        self.robot_of = {vehicle: i for i, vehicle in enumerate(self.vehicles)}
        self.last_edge = [-1] * len(robots)  # the last planned edge of each robot's route
        self.active = [True] * len(robots)
        self.departed = [False] * len(robots)
        self.road = [""] * len(robots)
        self.edges_driven = [0] * len(robots)
        self.time_loss = [0.0] * len(robots)
        self.edge_times: list[list[tuple[int, float]]] = [[] for _ in robots]
        self.left_at = [0.0] * len(robots)  # SUMO time the robot left its previous edge
        self.max_steps = engine.max_steps or 4 * self.net.num_nodes
        self.bound_s = [self.units.seconds(engine.time_bound_factor * r.budget) for r in robots]
        self.lookahead = engine.lookahead(view)
        self.traffic = Traffic()
        self.closures = _Closures(traci, closed, self.traffic, set(self.vehicles))
        self.start = traci.simulation.getTime()

    def now(self) -> float:
        """Robot time: seconds since the robots started, in the scenario's time unit."""
        return float(self.units.from_seconds(self.traci.simulation.getTime() - self.start))

    def speed_factor(self, i: int) -> float:
        """Robot ``i``'s speed factor on its next edge (common random numbers per edge count)."""
        z = np.random.default_rng([self.seed, _SPEED_STREAM, i, self.edges_driven[i]]
                                  ).standard_normal()
        return 1.0 + self.engine.robot_speed_dev * float(np.clip(z, -2.0, 2.0))

    def run(self) -> EpisodeResult:
        traci = self.traci
        self.closures.start()
        self.arrive([i for i in range(len(self.vehicles)) if self.active[i]], origin=True)
        while any(self.active):
            traci.simulationStep()
            self.traffic.teleports += sum(1 for v in traci.simulation.getStartingTeleportIDList()
                                          if v not in self.robot_of)
            for vehicle in traci.simulation.getStartingTeleportIDList():
                if vehicle in self.robot_of and self.active[self.robot_of[vehicle]]:
                    self.fail(self.robot_of[vehicle], TELEPORTED)
            for vehicle in traci.simulation.getArrivedIDList():
                if vehicle in self.robot_of and self.active[self.robot_of[vehicle]]:
                    self.finish(self.robot_of[vehicle])
            departed = traci.simulation.getDepartedIDList()
            for vehicle in departed:
                if vehicle in self.robot_of:
                    i = self.robot_of[vehicle]
                    self.departed[i] = True
                    self.left_at[i] = traci.simulation.getTime() - STEP_LENGTH_S
                    self.traffic.robot_insertion_delay_s.append(
                        traci.simulation.getTime() - STEP_LENGTH_S - self.start)
            self.closures.departed(departed)
            self.closures.loaded(traci.simulation.getLoadedIDList())
            elapsed = traci.simulation.getTime() - self.start
            for i in range(len(self.vehicles)):
                if self.active[i] and elapsed > self.bound_s[i]:
                    self.fail(i, TIME_BOUND)
            self.follow()
            reaching = self.reaching()
            while reaching:  # a robot on a short edge may reach its next node at once
                self.arrive(reaching)
                reaching = self.reaching()
        self.traffic.robot_time_loss_s = [round(t, 2) for t in self.time_loss]
        self.traffic.robot_edge_times = self.edge_times
        return SumoEpisodeResult(seed=self.seed, engine=self.engine.name, robots=self.outcomes,
                                 reveals=self.reveals,
                                 weights=tuple(r.weight for r in self.scenario.robots),
                                 traffic=self.traffic)

    def follow(self) -> None:
        """Each robot entering a new edge draws that edge's speed factor; time loss so far."""
        traci = self.traci
        for i, vehicle in enumerate(self.vehicles):
            if not (self.active[i] and self.departed[i]):
                continue
            road = traci.vehicle.getRoadID(vehicle)
            self.time_loss[i] = traci.vehicle.getTimeLoss(vehicle)
            if road != self.road[i]:
                self.left(i)
                self.road[i] = road
                if not road.startswith(":"):
                    self.edges_driven[i] += 1
                    traci.vehicle.setSpeedFactor(vehicle, self.speed_factor(i))

    def left(self, i: int) -> None:
        """Robot ``i`` leaves its road now: a normal edge's traversal is over."""
        edge = self.view.index.get(self.road[i])
        if edge is not None:
            now = self.traci.simulation.getTime() - STEP_LENGTH_S
            self.edge_times[i].append((edge, now - self.left_at[i]))
            self.left_at[i] = now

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
            if distance <= self.lookahead[edge]:
                found.append(i)
        return found
    def at_node(self, i: int, origin: bool) -> float:
        """Robot ``i``'s time at the node it decides for: now plus the drive from its decision
        point to the junction at its current speed (the graph model's arrival time)."""
        now = self.now()
        if origin:
            return now
        vehicle, edge = self.vehicles[i], self.last_edge[i]
        distance = self.traci.vehicle.getDrivingDistance(vehicle, self.view.ids[edge],
                                                         float(self.view.length_m[edge]))
        speed = max(self.traci.vehicle.getSpeed(vehicle), 1.0)
        return now + float(self.units.from_seconds(max(distance, 0.0) / speed))

    def arrive(self, robots: list[int], origin: bool = False) -> None:
        """``robots`` reach their next node now: all reveal first, then decide in robot order.

        Their clock reads the projected arrival at the node (:meth:`at_node`), so time-dependent
        policies see the times the graph model would give them."""
        net, team = self.net, self.team
        times = {i: self.at_node(i, origin) for i in robots}
        for i in robots:
            now = times[i]
            node = self.scenario.robots[i].origin if origin else int(net.head[self.last_edge[i]])
            team.node[i], team.next_node[i], team.since[i] = node, -1, now
            team.status[i] = DECIDING
            out = net.out_of(node)
            observed = np.ones(net.num_edges, dtype=bool)
            observed[out] = [edge_is_open(self.traci, self.view.ids[e]) for e in out]
            for e in self.knowledge.reveal(out, observed):
                self.reveals.append(Reveal(edge=e, time=now, open=bool(observed[e]), robot=i))
        for i in robots:
            self.decide(i, times[i], origin)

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
            traci.vehicle.setSpeedFactor(vehicle, self.speed_factor(i))
            self.road[i] = sumo_edge
        else:
            route = traci.vehicle.getRoute(vehicle)[traci.vehicle.getRouteIndex(vehicle):]
            traci.vehicle.setRoute(vehicle, [*route, sumo_edge])
        self.last_edge[i] = edge

    def finish(self, i: int) -> None:
        """Robot ``i``'s vehicle left SUMO: arrived at its destination, or vanished."""
        outcome, robot = self.outcomes[i], self.scenario.robots[i]
        self.active[i] = False
        self.left(i)
        if self.last_edge[i] < 0 or int(self.net.head[self.last_edge[i]]) != robot.destination:
            # the vehicle reached the end of its route: its decision point went by unseen
            outcome.failure = MISSED_TURN
            self.team.status[i] = FAILED
            log.warning("robot %s passed its decision point before node %s within one step "
                        "(lookahead %.0f m); raise --lookahead", robot.id,
                        self.net.node_ids[self.net.head[self.last_edge[i]]],
                        self.lookahead[self.last_edge[i]])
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


def traffic_summary(traffic: list[Traffic]) -> dict:
    """The JSON ``traffic`` block of ``simulate``: totals and means over episodes."""
    delays = [d for t in traffic for d in t.robot_insertion_delay_s]
    losses = [x for t in traffic for x in t.robot_time_loss_s]
    return {"episodes": len(traffic),
            "teleports": sum(t.teleports for t in traffic),
            "dropped_unroutable": sum(t.dropped for t in traffic),
            "cleared_from_closed_edges": sum(t.cleared for t in traffic),
            "rerouted_around_closures": sum(t.rerouted for t in traffic),
            "robot_insertion_delay_s": {"mean": float(np.mean(delays)) if delays else 0.0,
                                        "max": float(np.max(delays)) if delays else 0.0},
            "robot_time_loss_s": {"mean": float(np.mean(losses)) if losses else 0.0,
                                  "max": float(np.max(losses)) if losses else 0.0}}


