"""DDP's ζ tied to the budget, and the report when its decision lists do not settle (issue 9)."""

from __future__ import annotations

import logging

import pytest

from helpers import random_scenario
from marvel_sumo.evaluate import evaluate
from marvel_sumo.policies import PolicySpec
from test_baselines_fma import two_routes
from test_baselines_sota import origin_observation


@pytest.mark.parametrize("tf", [0.95, 1.1])
def test_budget_tied_zeta_takes_the_spread_below_the_mean_and_the_narrow_route_above(tf):
    s = two_routes(tf)
    obs = origin_observation(s)
    ddp = PolicySpec("ddp").build()
    ddp.reset(s, 0)
    zeta = ddp.robot_zeta(obs)
    assert (zeta < 0) if tf < 1 else (zeta > 0)
    score = {name: evaluate(s, PolicySpec(*spec), episodes=2000, seed=0)["team_sota"]
             for name, spec in {"ddp": ("ddp",), "fixed": ("ddp", {"zeta_from_budget": False}),
                                "dot": ("dot",)}.items()}
    assert score["ddp"] == pytest.approx(score["dot"], abs=0.02)
    if tf < 1:
        assert score["ddp"] > score["fixed"] + 0.1  # ζ = 1 prefers the narrow route: late


def test_unsettled_lists_are_counted_and_logged(caplog):
    s = random_scenario(3, nodes=8, robots=1)
    ddp = PolicySpec("ddp", {"max_it": 1}).build()
    with caplog.at_level(logging.WARNING, logger="marvel_sumo.policies.ddp"):
        evaluate_with(ddp, s)
    assert ddp.unsettled > 0 and ddp.solves >= ddp.unsettled
    assert "did not settle" in caplog.text
    settled = PolicySpec("ddp").build()
    evaluate_with(settled, random_scenario(5, nodes=8, robots=1))
    assert settled.solves > 0 and settled.unsettled == 0


def evaluate_with(policy, scenario, episodes: int = 20) -> None:
    from marvel_sumo.engine.graph import GraphEngine
    engine = GraphEngine()
    for k in range(episodes):
        engine.run_episode(scenario, policy, k)
