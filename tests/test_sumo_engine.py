"""The SUMO engine: the reveal rule at decision points, closures for all traffic, seeds,
agreement with the graph engine, clean failure, parallel workers and bounded memory."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from marvel_sumo.engine import UNKNOWN, GraphEngine
from marvel_sumo.engine.sumo import MISSED_TURN, SumoEngine, robot_vehicle
from marvel_sumo.errors import MarvelError
from marvel_sumo.engine.world import sample_open
from marvel_sumo.evaluate import episode_seeds, evaluate
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.let import LET
from marvel_sumo.network import open_network
from marvel_sumo.sumo import session
from marvel_sumo.sumo.bundle import shipped_bundle
from marvel_sumo.sumo.session import Simulation, close_edges, sumo_command
from marvel_sumo.sumo.warm import state_file

from sumo_support import bundle_for, random_mission

pytestmark = pytest.mark.sumo


@pytest.fixture(scope="module")
def illustrative(tmp_path_factory):
    return bundle_for("illustrative", tmp_path_factory.getbasetemp())


@pytest.fixture(scope="module")
def shipped_illustrative():
    bundle = shipped_bundle(open_network("illustrative"))
    assert bundle is not None, "the illustrative network ships its SUMO bundle"
    return bundle


@dataclass
class Probe:
    """LET that checks, at every decision, where the robot's vehicle really is in SUMO."""

    engine: SumoEngine
    name: str = "probe"
    inner: LET = field(default_factory=LET)
    records: list = field(default_factory=list)

    def reset(self, scenario, seed):
        # ``seed`` is the policy's derived seed; the test sets ``closed`` from the episode's.
        self.inner.reset(scenario, seed)
        self.scenario = scenario
        self.reached: set[int] = set()

    def decide(self, obs):
        import libsumo
        net = self.scenario.network
        view = self.engine._view(self.scenario)
        distance = None
        if obs.time > 0:
            into = net.edge(obs.path[-2], obs.node)
            distance = libsumo.vehicle.getDrivingDistance(
                robot_vehicle(self.scenario.robots[obs.robot].id), view.ids[into],
                float(view.length_m[into]))
        self.records.append((obs.robot, obs.time, obs.node, distance))
        self.reached.add(obs.node)
        known = np.flatnonzero(obs.knowledge.state[self.scenario.uncertain_edges] != UNKNOWN)
        tails = set(net.tail[self.scenario.uncertain_edges[known]].tolist())
        assert tails <= self.reached | set(obs.team.node.tolist())
        for e in self.closed:  # no vehicle at all, robot or background, on a closed edge
            assert libsumo.edge.getLastStepVehicleNumber(view.ids[e]) == 0
        return self.inner.decide(obs)


def _check_reveals(engine, scenario, seeds) -> list:
    """Runs the probe over ``seeds``; returns every reveal seen."""
    probe = Probe(engine)
    reveals = []
    for seed in seeds:
        probe.records.clear()
        is_open = sample_open(scenario, seed)
        probe.closed = np.flatnonzero(~is_open)
        result = engine.run_episode(scenario, probe, seed)
        net = scenario.network
        for outcome in result.robots:
            edges = [net.edge(u, v) for u, v in zip(outcome.path, outcome.path[1:])]
            assert all(is_open[edges]), "a robot entered a closed edge"
        by_decision = {(r, t, n): d for r, t, n, d in probe.records}
        for reveal in result.reveals:
            key = (reveal.robot, reveal.time, int(net.tail[reveal.edge]))
            assert key in by_decision, f"reveal {reveal} happened away from a decision point"
            distance = by_decision[key]
            assert reveal.time == 0 or 0 <= distance <= engine.lookahead_m
            assert reveal.open == bool(is_open[reveal.edge])
        reveals += result.reveals
    return reveals


def test_reveals_only_at_decision_points_illustrative(b_first, illustrative):
    engine = SumoEngine(bundle=str(illustrative.directory))
    _check_reveals(engine, b_first, range(6))


def test_reveals_only_at_decision_points_sioux_falls(networks_dir, tmp_path_factory):
    bundle = bundle_for("SiouxFalls", tmp_path_factory.getbasetemp())
    scenario = random_mission("SiouxFalls")
    engine = SumoEngine(bundle=str(bundle.directory), warmup_s=120)
    assert len(scenario.uncertain_edges) > 10
    reveals = _check_reveals(engine, scenario, [5, 6])
    assert any(not r.open for r in reveals), "the seeds should reveal some closure"


def test_same_seed_same_result(b_first, illustrative):
    engine = SumoEngine(bundle=str(illustrative.directory))
    policy = PolicySpec("reliable").build()
    first = engine.run_episode(b_first, policy, 3)
    again = engine.run_episode(b_first, policy, 3)
    assert first == again
    times = {tuple(o.arrival_time for o in engine.run_episode(b_first, policy, s).robots)
             for s in range(5)}
    assert len(times) > 1, "background traffic and speed deviation should vary the outcomes"


@pytest.mark.parametrize("name", ["let", "reliable", "hop"])
def test_graph_and_sumo_make_the_same_decisions(b_first, shipped_illustrative, name):
    """Without traffic and speed noise, SUMO's robots on the free-flow-matched bundle drive the
    graph model's mean times, so even time-dependent policies decide alike (budgets loosened
    10 % so no decision sits on a tie)."""
    scenario = replace(b_first, cost=replace(b_first.cost, cv=0.0), robots=tuple(
        replace(r, budget=1.1 * r.budget) for r in b_first.robots))
    engine = SumoEngine(bundle=str(shipped_illustrative.directory), background=False,
                        robot_speed_dev=0.0)
    graph, policy = GraphEngine(), PolicySpec(name).build()
    closed_seen = set()
    for seed in range(6):
        in_sumo = engine.run_episode(scenario, policy, seed)
        on_graph = graph.run_episode(scenario, policy, seed)
        assert [o.path for o in in_sumo.robots] == [o.path for o in on_graph.robots]
        assert [(r.edge, r.open, r.robot) for r in in_sumo.reveals] == \
            [(r.edge, r.open, r.robot) for r in on_graph.reveals]
        for a, b in zip(in_sumo.robots, on_graph.robots):
            assert a.arrival_time == pytest.approx(b.arrival_time, rel=0.02)
        closed_seen.add(bool(sample_open(scenario, seed).all()))
    assert closed_seen == {True, False}, "the seeds should cover an open and a closed 13->4"


@dataclass
class Exploding:
    name: str = "exploding"
    calls: int = 0

    def reset(self, scenario, seed):
        self.inner = LET()
        self.inner.reset(scenario, seed)

    def decide(self, obs):
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError("policy failure")
        return self.inner.decide(obs)


def test_a_policy_exception_leaves_no_simulation_running(b_first, illustrative):
    engine = SumoEngine(bundle=str(illustrative.directory))
    with pytest.raises(RuntimeError, match="policy failure"):
        engine.run_episode(b_first, Exploding(), 2)
    assert not session.running()
    policy = PolicySpec("let").build()
    assert engine.run_episode(b_first, Exploding(calls=10), 2) == \
        engine.run_episode(b_first, policy, 2)


def test_background_traffic_is_not_stuck_at_closures(b_first, illustrative):
    closed = ["13-4", "3-14"]
    with Simulation(sumo_command(illustrative, seed=4)) as traci:
        close_edges(traci, closed)
        waiting = 0.0
        while traci.simulation.getMinExpectedNumber() > 0 and traci.simulation.getTime() < 9000:
            traci.simulationStep()
            assert all(traci.edge.getLastStepVehicleNumber(e) == 0 for e in closed)
            for vehicle in traci.vehicle.getIDList():
                waiting = max(waiting, traci.vehicle.getWaitingTime(vehicle))
        assert traci.simulation.getMinExpectedNumber() == 0, "vehicles never arrived"
        assert traci.simulation.getTime() < 7200 + 1200
    assert waiting < 120


def test_workers_give_the_in_process_results(b_first, illustrative):
    spec = PolicySpec("let")
    one = SumoEngine(bundle=str(illustrative.directory))
    two = SumoEngine(bundle=str(illustrative.directory), workers=2)
    assert list(one.episodes(b_first, spec, episode_seeds(1, 4))) == \
        list(two.episodes(b_first, spec, episode_seeds(1, 4)))
    summary = evaluate(b_first, spec, 4, seed=1, engine=two)
    assert summary["engine"] == "sumo" and summary["episodes"] == 4


def test_replayed_episodes_are_the_simulated_ones(b_first, illustrative, tmp_path):
    live = SumoEngine(bundle=str(illustrative.directory))
    replaying = SumoEngine(bundle=str(illustrative.directory), replays=str(tmp_path))
    for seed in range(3):
        for name in ("let", "reliable", "marvel"):
            assert replaying.run_episode(b_first, PolicySpec(name).build(), seed) == \
                live.run_episode(b_first, PolicySpec(name).build(), seed)
    assert replaying.replayed(b_first) > 0, "let and reliable drive alike on some episodes"
    assert live.replayed(b_first) == 0


MEMORY_SCRIPT = """
import json, sys, psutil
from marvel_sumo.engine.sumo import SumoEngine
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import load_scenario
scenario = load_scenario(SHIPPED / "illustrative_b_first.toml")
engine = SumoEngine(bundle=sys.argv[1], warmup_s=60)
policy = PolicySpec("let").build()
rss = []
for seed in range(200):
    engine.run_episode(scenario, policy, seed)
    if seed in (19, 199):
        rss.append(psutil.Process().memory_info().rss)
print(json.dumps(rss))
"""


@pytest.mark.slow
def test_two_hundred_episodes_in_one_worker_keep_memory_flat(illustrative):
    done = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, str(illustrative.directory)],
                          capture_output=True, text=True, check=True)
    after_20, after_200 = json.loads(done.stdout.strip().splitlines()[-1])
    assert after_200 < 1.10 * after_20


def test_lookahead_is_validated_and_never_skips_a_decision(b_first, shipped_illustrative):
    with pytest.raises(MarvelError, match="lookahead"):
        SumoEngine(lookahead_m=0)
    engine = SumoEngine(bundle=str(shipped_illustrative.directory), lookahead_m=1.0)
    view = engine._view(b_first)
    engine.run_episode(b_first, PolicySpec("let").build(), 0)  # reads the net as SUMO built it
    top = view.speed_ms * (1 + 2 * engine.robot_speed_dev)
    assert np.all(engine.lookahead(view) >= 2 * top)  # two steps at the fastest a robot drives
    for seed in range(4):  # even a 1 m request decides in time: no robot misses its turn
        result = engine.run_episode(b_first, PolicySpec("let").build(), seed)
        assert all(o.failure != MISSED_TURN for o in result.robots)
        assert all(o.arrival_time is not None for o in result.robots)


def test_warm_state_is_made_once_and_episodes_start_from_it(b_first, shipped_illustrative,
                                                            tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    engine = SumoEngine(bundle=str(shipped_illustrative.directory), warmup_s=600)
    engine.prepare(b_first)
    state = state_file(shipped_illustrative, 600)
    assert state.exists() and state.is_relative_to(tmp_path)
    made = state.stat().st_mtime_ns
    first = engine.run_episode(b_first, PolicySpec("let").build(), 5)
    assert engine.run_episode(b_first, PolicySpec("let").build(), 5) == first
    assert state.stat().st_mtime_ns == made
    assert first.traffic.robot_insertion_delay_s == [0.0, 0.0]
