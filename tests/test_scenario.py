"""Scenario files: the shipped ones, validation that names file and key, save/load, random teams."""

from __future__ import annotations

import numpy as np
import pytest

from marvel_sumo.cli import main
from marvel_sumo.errors import ScenarioError
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.scenario import Scenario, load_scenario, random_team, save_scenario
from marvel_sumo.scenario.model import CostModel, UncertainSpec

GOOD = """
name = "toy"
network = "{network}"
seed = 3
[cost]
mean = "free_flow"
cv = 0.1
[uncertain]
edges = {{ "13-4" = 0.5 }}
[[robots]]
id = "A"
origin = 9
destination = 12
budget = 4.8
weight = 0.3
[[robots]]
id = "B"
origin = 1
destination = 8
budget_factor = 1.2
weight = 0.7
"""


def write(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_shipped_illustrative(b_first, a_first):
    assert [r.weight for r in b_first.robots] == [0.3, 0.7]
    assert [r.weight for r in a_first.robots] == [0.7, 0.3]
    net = b_first.network
    assert b_first.uncertain_edges.tolist() == [net.edge_by_ids(13, 4)]
    assert np.allclose(b_first.sigma, 0.1 * b_first.mu)
    assert b_first.let_time(net.index(9), net.index(12)) == pytest.approx(4.0)
    assert b_first.let_time(net.index(1), net.index(8)) == pytest.approx(6.5)


def test_budget_factor_multiplies_the_let_time(tmp_path):
    s = load_scenario(write(tmp_path, GOOD.format(network=SHIPPED / "illustrative")))
    assert s.robots[1].budget == pytest.approx(1.2 * 6.5)


BAD = [
    ('weight = 0.3', 'weight = 0.5', "robots", "weights must sum to 1"),
    ('origin = 9', 'origin = 99', "robots[0].origin", "node 99 is not a node"),
    ('budget = 4.8', 'budget = -1', "robots[0].budget", "must be > 0"),
    ('budget = 4.8', 'budget = 4.8\nbudget_factor = 1', "robots[0].budget", "exactly one"),
    ('"13-4" = 0.5', '"13-5" = 0.5', "uncertain.edges.13-5", "not a link"),
    ('"13-4" = 0.5', '"13-4" = 1.5', "uncertain.edges.13-4", "must be <= 1"),
    ('mean = "free_flow"', 'mean = "fast"', "cost.mean", "must be one of"),
    ('cv = 0.1', 'cv = [0.4, 0.1]', "cost.cv", "exceeds high"),
    ('seed = 3', 'seed = 3\ncolour = "red"', "colour", "unknown key"),
    ('destination = 12', 'destination = 9', "robots[0].destination", "equals the origin"),
    ('destination = 12', 'destination = 1', "robots[0].destination", "not reachable"),
]


@pytest.mark.parametrize("old,new,key,reason", BAD)
def test_validation_names_file_key_and_reason(tmp_path, old, new, key, reason):
    text = GOOD.format(network=SHIPPED / "illustrative").replace(old, new, 1)
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == key and reason in info.value.reason
    assert str(path) in str(info.value)


def test_bad_toml_and_unknown_network(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, "name = "))
    with pytest.raises(ScenarioError, match="key 'network'.*no such network"):
        load_scenario(write(tmp_path, GOOD.format(network="Atlantis")))


def test_save_load_round_trip(tmp_path, b_first):
    save_scenario(b_first, tmp_path / "copy.toml", network=str(SHIPPED / "illustrative"))
    again = load_scenario(tmp_path / "copy.toml")
    assert again.robots == b_first.robots
    assert np.array_equal(again.p, b_first.p) and np.array_equal(again.sigma, b_first.sigma)


def test_cost_model_and_uncertain_edges_are_seeded(networks_dir):
    from marvel_sumo.network import load_network
    net = load_network(networks_dir / "SiouxFalls")
    one = Scenario("a", net, (), CostModel(), UncertainSpec(fraction=0.1), seed=5)
    two = Scenario("b", net, (), CostModel(), UncertainSpec(fraction=0.1), seed=5)
    other = Scenario("c", net, (), CostModel(), UncertainSpec(fraction=0.1), seed=6)
    assert np.array_equal(one.sigma, two.sigma) and np.array_equal(one.p, two.p)
    assert not np.array_equal(one.p, other.p)
    assert len(one.uncertain_edges) == 8  # round(0.1 * 76)
    assert np.all((one.p[one.uncertain_edges] >= 0.5) & (one.p[one.uncertain_edges] < 1))
    cv = one.sigma / one.mu
    assert np.all((cv >= 0) & (cv <= 0.4))
    assert np.array_equal(one.mu, net.flow_cost)  # "auto" takes the equilibrium cost


def test_random_team_is_reachable_nontrivial_and_seeded(networks_dir):
    from marvel_sumo.network import load_network
    net = load_network(networks_dir / "Winnipeg")
    base = Scenario("w", net, ())
    team = random_team(base, 3, 0.95, np.random.default_rng(1))
    assert team == random_team(base, 3, 0.95, np.random.default_rng(1))
    assert [r.weight for r in team] == pytest.approx([0.7, 0.15, 0.15])
    for i, robot in enumerate(team):
        let = base.let_time(robot.origin, robot.destination)
        assert np.isfinite(let) and let > 0
        assert net.is_zone[robot.origin] and net.is_zone[robot.destination]
        assert robot.budget == pytest.approx((0.95 if i == 0 else 1.2) * let)


def test_scenario_command_writes_a_loadable_file(networks_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MARVEL_NETWORKS", str(networks_dir))
    out = tmp_path / "sf.toml"
    assert main(["scenario", "SiouxFalls", "-o", str(out), "--robots", "2", "--tf", "1.05",
                 "--seed", "4"]) == 0
    s = load_scenario(out)
    assert len(s.robots) == 2 and [r.weight for r in s.robots] == pytest.approx([0.7, 0.3])
    assert s.robots[0].budget == pytest.approx(1.05 * s.let_time(s.robots[0].origin,
                                                                 s.robots[0].destination))


def test_shipped_calibrated_scenario_reads_sumo_travel_times(b_first):
    calibrated = load_scenario(SHIPPED / "illustrative_b_first_sumo.toml")
    net = calibrated.network
    assert calibrated.cost.mean == "calibrated"
    # Budgets keep each robot's tf on the calibrated costs (marvel_sumo.sumo.rebudget).
    from marvel_sumo.sumo.rebudget import calibrated_scenario
    moved = calibrated_scenario(b_first, calibrated.cost.calibration)
    assert [r.budget for r in calibrated.robots] == \
        pytest.approx([r.budget for r in moved.robots], abs=1e-3)
    # The bundle's speeds are free-flow matched and its traffic light: links stay within 10 %
    # of their free-flow times; σ comes from the file.
    assert np.all(np.abs(calibrated.mu / net.free_flow_time - 1) < 0.1)
    assert not np.allclose(calibrated.sigma, 0.1 * calibrated.mu)
