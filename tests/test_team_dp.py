"""The exact team program (`team-dp`): the illustrative optimum, its decisions, its limits."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import at_node_10

from marvel_sumo.errors import MarvelError
from marvel_sumo.evaluate import episode_seeds, run_episodes
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.policies.team_dp import TeamDP


def _program_value(scenario, bins: int) -> float:
    policy = TeamDP(bins=bins)
    policy.reset(scenario, 0)
    return policy.team_value()


def test_program_gives_the_independent_bayes_optimal_values(b_first, a_first):
    # 0.7345 / 0.8740 were computed independently by quadrature (the decision notes)
    assert abs(_program_value(b_first, 120) - 0.7345) < 0.002
    assert abs(_program_value(a_first, 120) - 0.8740) < 0.002


def test_a_detours_only_while_it_can_afford_to(b_first, a_first):
    policy = TeamDP(bins=120)
    net = b_first.network
    policy.reset(b_first, 0)
    heads = {t: int(net.node_ids[net.head[policy.decide(at_node_10(b_first, t))]])
             for t in (0.9, 1.0, 1.15, 1.3)}
    # B first: the reveal pays while A reaches node 10 early, not once A is late
    assert heads[0.9] == 13 and heads[1.0] == 13
    assert heads[1.15] == 11 and heads[1.3] == 11
    policy.reset(a_first, 0)  # A first: A goes straight
    assert int(net.node_ids[net.head[policy.decide(at_node_10(a_first, 0.9))]]) == 11


def test_engine_episodes_beat_let_on_common_seeds(b_first):
    seeds = list(episode_seeds(3, 600))
    dp = np.array([r.team_sota for r in run_episodes(b_first, PolicySpec("team-dp",
                                                                         {"bins": "120"}), seeds)])
    let = np.array([r.team_sota for r in run_episodes(b_first, PolicySpec("let"), seeds)])
    diff = dp - let
    assert diff.mean() - 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) > 0


def test_too_large_or_too_coarse_fails_clearly(b_first):
    policy = TeamDP(bins=120, max_states=1000)
    policy.reset(b_first, 0)
    with pytest.raises(MarvelError, match="small scenarios"):
        policy.team_value()
    with pytest.raises(MarvelError, match="less than one bin"):
        TeamDP(bins=10).reset(b_first, 0)
