"""DDP's ζ tied to the budget, and the report when its decision lists do not settle (issue 9)."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from helpers import random_scenario
from marvel_sumo.evaluate import evaluate
from marvel_sumo.policies import PolicySpec
from test_baselines_fma import two_routes
from test_baselines_sota import origin_observation


@pytest.mark.parametrize("tf", [0.95, 1.2])
def test_budget_tied_zeta_is_the_budgets_z_score_kept_non_negative(tf):
    s = two_routes(tf)
    obs = origin_observation(s)
    ddp = PolicySpec("ddp").build()
    ddp.reset(s, 0)
    zeta = ddp.robot_zeta(obs)
    solved = ddp.lists(obs, zeta)
    mean, second = solved.mean[obs.node], solved.second[obs.node]
    z = (obs.remaining - mean) / np.sqrt(second - mean ** 2)
    if tf < 1:
        assert z < 0 and zeta == 0.0  # risk-neutral below the mean (a loop's spread never pays)
    else:
        assert zeta > 0.5 and abs(zeta - z) <= 0.25  # a fixed point of ζ = (τ − m)/s
    score = {name: evaluate(s, PolicySpec(*spec), episodes=2000, seed=0)["team_sota"]
             for name, spec in {"ddp": ("ddp",), "dot": ("dot",)}.items()}
    if tf > 1:
        assert score["ddp"] == pytest.approx(score["dot"], abs=0.02)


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
