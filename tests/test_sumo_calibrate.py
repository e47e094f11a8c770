"""`calibrate`: per-link travel-time moments measured by probe robots in the SUMO engine, in a
file that scenarios name and that ties them to the bundle they were measured in."""

from __future__ import annotations

import numpy as np
import pytest

from marvel_sumo.scenario import load_scenario
from marvel_sumo.sumo import convert_network
from marvel_sumo.sumo.calibrate import calibrate, write_calibration
from marvel_sumo.sumo.consistency import cost_model_mismatch
from marvel_sumo.sumo.convert import ConvertOptions
from marvel_sumo.sumo.rebudget import calibrated_scenario
from marvel_sumo.network import open_network

pytestmark = pytest.mark.sumo

SCENARIO = """
name = "calibrated_illustrative"
network = "illustrative"
[cost]
mean = "calibrated"
calibration = "calibration.json"
[uncertain]
edges = { "13-4" = 0.5 }
[[robots]]
id = "A"
origin = 9
destination = 12
budget_factor = 1.2
weight = 1.0
"""


@pytest.fixture(scope="module")
def matched(tmp_path_factory):
    return convert_network(open_network("illustrative"), tmp_path_factory.mktemp("b") / "b",
                           options=ConvertOptions(match_times="free-flow"))


def test_calibration_feeds_a_scenario(matched, b_first, tmp_path):
    document = calibrate(matched, b_first, episodes=8, min_samples=5)
    edges = document["edges"]
    assert len(edges) == 17 and document["bundle_id"] == matched.identity
    assert sorted(document["measured"] + document["assumed"]) == sorted(edges)
    assert document["too_few"] == len(document["assumed"])
    assert all(edges[label]["samples"] < 5 for label in document["assumed"])
    assert len(document["measured"]) >= 10, "coverage walks should drive most links"
    for label in document["measured"]:  # about the (matched) free-flow time or more, in minutes
        # (per-edge speed factors of sd 0.1 over a handful of traversals: a few % below is fine)
        assert edges[label]["mean"] >= 0.9 * matched.links[label]["free_flow_s"] / 60
        assert edges[label]["std"] > 0
    write_calibration(document, tmp_path / "calibration.json")
    (tmp_path / "mission.toml").write_text(SCENARIO)
    scenario = load_scenario(tmp_path / "mission.toml")
    labels = [scenario.network.edge_label(e) for e in range(scenario.network.num_edges)]
    assert np.allclose(scenario.mu, [edges[label]["mean"] for label in labels])
    assert np.allclose(scenario.sigma, [edges[label]["std"] for label in labels])
    assert cost_model_mismatch(scenario, matched) is None
    other = convert_network(open_network("illustrative"), tmp_path / "other")
    assert "was not measured in bundle" in cost_model_mismatch(scenario, other)
    moved = calibrated_scenario(b_first, tmp_path / "calibration.json")
    for before, after in zip(b_first.robots, moved.robots):  # the same tf on the new costs
        ratio = moved.let_time(after.origin, after.destination) / \
            b_first.let_time(before.origin, before.destination)
        assert after.budget == pytest.approx(before.budget * ratio)


def test_free_flow_budgets_need_a_matched_bundle(b_first, matched, tmp_path):
    assert cost_model_mismatch(b_first, matched) is None
    plain = convert_network(open_network("illustrative"), tmp_path / "plain")
    assert "--match-free-flow" in cost_model_mismatch(b_first, plain)
    uncongested = [link["uncongested_s"] / link["free_flow_s"] for link in matched.links.values()]
    assert np.median(uncongested) == pytest.approx(1.0, abs=0.005)
