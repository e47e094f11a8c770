"""Scout and mirror missions: the rule holds, seeds reproduce, splits are disjoint, the CLI."""

from __future__ import annotations

import numpy as np
import pytest

from marvel_sumo.cli import main
from marvel_sumo.network import open_network
from marvel_sumo.scenario import Scenario, load_scenario
from marvel_sumo.scenario.missions import mission, mission_and_situation
from marvel_sumo.scenario.split import HELD_OUT, TRAIN, held_out_edge


@pytest.fixture(scope="module")
def sioux_falls(networks_dir):
    network = open_network(str(networks_dir / "SiouxFalls"))
    return Scenario(name="SiouxFalls", network=network, robots=())


def _route_nodes(scenario, robot):
    r = scenario.robots[robot]
    distance, _ = scenario.reverse_graph.cost_to_go(scenario.mu, r.destination)
    from marvel_sumo.network.paths import follow_path
    edges = follow_path(scenario.network, scenario.mu, distance, r.origin, r.destination)
    return edges, [r.origin] + [int(scenario.network.head[e]) for e in edges]


@pytest.mark.parametrize("seed", range(6))
def test_scout_mission_follows_the_rule(sioux_falls, seed):
    scenario, situation = mission_and_situation(sioux_falls, "scout", seed)
    net = scenario.network
    high, scout = scenario.robots
    assert high.weight == pytest.approx(0.7) and scout.weight == pytest.approx(0.3)
    assert scenario.p[situation.edge] == pytest.approx(situation.p) and 0.4 <= situation.p <= 0.8
    edges, nodes = _route_nodes(scenario, 0)
    assert situation.edge in edges[1:]          # x lies on H's LET route, not at its origin
    tail = int(net.tail[situation.edge])
    assert situation.branch in nodes[1:nodes.index(tail)]   # H commits before reaching x
    _, scout_nodes = _route_nodes(scenario, 1)
    assert tail not in scout_nodes              # scouting is a decision: LET never passes a
    assert 0 < situation.scout_detour <= 0.25 * scenario.let_time(scout.origin, scout.destination)
    assert situation.gain >= 0.06 and situation.team_gain >= 0.02
    factor = high.budget / scenario.let_time(high.origin, high.destination)
    assert min(abs(factor - f) for f in (0.9, 0.95, 1.0, 1.05, 1.1, 1.2)) < 1e-9


def test_missions_are_seeded_and_split_by_edge(sioux_falls):
    a, sa = mission_and_situation(sioux_falls, "scout", 7)
    b, sb = mission_and_situation(sioux_falls, "scout", 7)
    assert a.robots == b.robots and sa == sb and np.array_equal(a.p, b.p)
    for seed in range(8):
        _, train = mission_and_situation(sioux_falls, "scout", seed, split=TRAIN)
        _, held = mission_and_situation(sioux_falls, "scout", seed, split=HELD_OUT)
        assert not held_out_edge(sioux_falls, train.edge, 0.2)
        assert held_out_edge(sioux_falls, held.edge, 0.2)


def test_mirror_missions_take_the_reason_to_scout_away(sioux_falls):
    kinds = set()
    for seed in range(12):
        scenario, situation = mission_and_situation(sioux_falls, "mirror", seed)
        how = scenario.name.split("_")[1]
        kinds.add(how)
        high, scout = scenario.robots
        if how == "mirror-weights":
            assert scout.weight == pytest.approx(0.7) and high.weight == pytest.approx(0.3)
        elif how == "mirror-certain":
            assert scenario.p[situation.edge] >= 0.95
        else:
            assert scout.budget == pytest.approx(
                scenario.let_time(scout.origin, scout.destination))
    assert kinds == {"mirror-weights", "mirror-certain", "mirror-tight"}


def test_mixed_draws_every_kind(sioux_falls):
    names = {mission(sioux_falls, "mixed", seed).name.split("_")[1] for seed in range(30)}
    assert {"random", "scout"} <= names and any(n.startswith("mirror") for n in names)


def test_scenario_command_writes_a_scout_mission(tmp_path, networks_dir, capsys):
    out = tmp_path / "scout.toml"
    assert main(["scenario", str(networks_dir / "SiouxFalls"), "--kind", "scout", "--seed", "3",
                 "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "situation: edge" in printed and "predicted team gain" in printed
    loaded = load_scenario(out)
    expected, situation = mission_and_situation(
        Scenario(name="x", network=loaded.network, robots=(), seed=3), "scout", 3)
    assert [(r.origin, r.destination) for r in loaded.robots] == \
        [(r.origin, r.destination) for r in expected.robots]
    assert loaded.p[situation.edge] == pytest.approx(situation.p)
