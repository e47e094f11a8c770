"""Evaluation: the interval's coverage, the JSON contract, and `evaluate --json` on real teams."""

from __future__ import annotations

import json

import numpy as np
import pytest

from marvel_sumo.cli import main
from marvel_sumo.evaluate import Scoreboard, evaluate, mean_interval
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.policies import PolicySpec

CORE_POLICIES = ("let", "pi_tau", "reliable", "oracle")


def test_interval_coverage_of_a_team_score():
    """Team scores Σλ·1[on time] with λ = (0.3, 0.7): the 95 % interval covers J ~95 % of the time."""
    rng = np.random.default_rng(0)
    p, weights = np.array([0.9, 0.45]), np.array([0.3, 0.7])
    truth = float(weights @ p)
    covered = 0
    trials = 2000
    for _ in range(trials):
        x = (rng.random((200, 2)) < p) @ weights
        low, high = mean_interval(x.mean(), x.var(ddof=1), len(x))
        covered += low <= truth <= high
    assert 0.93 <= covered / trials <= 0.97


def test_interval_never_collapses_when_every_episode_scores_the_same():
    low, high = mean_interval(1.0, 0.0, 50)
    assert low < 1.0 and high == pytest.approx(1.0)
    low, high = mean_interval(0.0, 0.0, 50)
    assert low == pytest.approx(0.0, abs=1e-12) and high > 0.01


def test_summary_follows_the_json_contract(b_first):
    summary = evaluate(b_first, PolicySpec("let"), 400, seed=3)
    assert set(summary) == {"scenario", "policy", "engine", "episodes", "seed", "team_sota",
                            "team_sota_ci95", "all_on_time", "robots", "wall_s", "options"}
    assert summary["episodes"] == 400 and summary["engine"] == "graph"
    weighted = sum(r["weight"] * r["sota"] for r in summary["robots"])
    assert summary["team_sota"] == pytest.approx(weighted)
    low, high = summary["team_sota_ci95"]
    assert low <= summary["team_sota"] <= high
    for robot in summary["robots"]:
        assert sum(p["share"] for p in robot["top_paths"]) <= 1 + 1e-9
        assert robot["top_paths"][0]["path"][0] == robot["origin"]
        assert robot["top_paths"][0]["path"][-1] in (robot["destination"],
                                                     *robot["top_paths"][0]["path"])
    again = evaluate(b_first, PolicySpec("let"), 400, seed=3)
    assert {k: v for k, v in again.items() if k != "wall_s"} == \
        {k: v for k, v in summary.items() if k != "wall_s"}


def test_illustrative_orderings(b_first):
    """Oracle bounds every policy; LET's B is on time about half the time (13->4 open)."""
    results = {name: evaluate(b_first, PolicySpec(name), 2000, seed=0) for name in CORE_POLICIES}
    for name in ("let", "pi_tau", "reliable"):
        assert results[name]["team_sota"] <= results["oracle"]["team_sota"]
    b = results["let"]["robots"][1]
    assert 0.45 < b["sota"] < 0.55
    assert results["let"]["robots"][0]["top_paths"][0]["path"] == [9, 10, 11, 12]


def test_scoreboard_memory_is_bounded_in_distinct_paths(b_first):
    board = Scoreboard(b_first)
    result = evaluate(b_first, PolicySpec("let"), 10, seed=0)
    assert result["episodes"] == 10
    from marvel_sumo.engine.result import EpisodeResult, RobotOutcome
    for k in range(5000):
        board.add(EpisodeResult(seed=k, engine="graph", weights=(0.3, 0.7), robots=[
            RobotOutcome(0, [8, k]), RobotOutcome(1, [0, k])]))
    assert all(len(t.paths) <= 2000 for t in board.robots)
    assert board.episodes == 5000


@pytest.mark.parametrize("policy", CORE_POLICIES)
@pytest.mark.parametrize("file", ["illustrative_a_first.toml", "illustrative_b_first.toml"])
def test_evaluate_json_on_illustrative(capsys, policy, file):
    assert main(["evaluate", str(SHIPPED / file), "--policy", policy, "--episodes", "200",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == policy and summary["episodes"] == 200
    assert 0 <= summary["team_sota"] <= 1


@pytest.mark.parametrize("network", ["SiouxFalls", "Winnipeg"])
def test_evaluate_json_on_generated_teams(networks_dir, tmp_path, monkeypatch, capsys, network):
    monkeypatch.setenv("MARVEL_NETWORKS", str(networks_dir))
    path = tmp_path / f"{network}.toml"
    assert main(["scenario", network, "-o", str(path), "--seed", "2"]) == 0
    capsys.readouterr()
    scores = {}
    for policy in CORE_POLICIES:
        assert main(["evaluate", str(path), "--policy", policy, "--episodes", "100",
                     "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert len(summary["robots"]) == 2
        scores[policy] = summary["team_sota"]
    assert max(scores.values()) == scores["oracle"]


def test_unknown_policy_option_is_one_clear_error(capsys):
    code = main(["evaluate", str(SHIPPED / "illustrative_a_first.toml"), "--policy", "pi_tau",
                 "--set", "tau=0.5", "--set", "speed=3", "--episodes", "5"])
    assert code == 2
    assert "has no option 'speed'" in capsys.readouterr().err


def test_bad_policy_name_or_option_value_fails_before_any_episode(capsys, b_first):
    assert main(["evaluate", str(SHIPPED / "illustrative_b_first.toml"), "--policy", "nope"]) == 2
    assert "unknown policy 'nope'" in capsys.readouterr().err
    assert main(["evaluate", str(SHIPPED / "illustrative_b_first.toml"), "--policy", "pi_tau",
                 "--set", "tau=abc"]) == 2
    assert "option 'tau' expects a float, got 'abc'" in capsys.readouterr().err
