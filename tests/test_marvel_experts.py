"""The MARVEL experts: path moments, the paper's one-step expert, the team rollout expert."""

from __future__ import annotations

import numpy as np

from helpers import at_node_10

from marvel_sumo.engine import GraphEngine, Knowledge
from marvel_sumo.marvel.rollout import TeamRollout
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.policies.expert import Expert, ToGoCache


def test_to_go_moments_match_the_path(b_first):
    tables = ToGoCache(b_first)
    net = b_first.network
    knowledge = Knowledge(b_first.p)
    togo = tables.get(b_first.robots[1].destination, knowledge)
    start = net.index(1)
    path = togo.tree.path(net, start)
    assert [int(net.node_ids[net.head[e]]) for e in path] == [2, 3, 14, 13, 4, 8]
    assert np.isclose(togo.mu[start], b_first.mu[path].sum())
    assert np.isclose(togo.var[start], (b_first.sigma[path] ** 2).sum())
    assert np.isclose(togo.log_p[start], np.log(0.5))  # 13 -> 4 is the one unknown edge


def test_rollout_expert_detours_when_b_matters_and_not_when_a_does(b_first, a_first):
    for scenario, detour in ((b_first, True), (a_first, False)):
        expert = TeamRollout(samples=64)
        expert.reset(scenario, 0)
        obs = at_node_10(scenario)
        edge = expert.decide(obs)
        assert (int(scenario.network.node_ids[scenario.network.head[edge]]) == 13) is detour


def test_experts_choose_open_out_edges(b_first):
    engine = GraphEngine()
    for spec in (PolicySpec("expert"), PolicySpec("expert", {"surrogate": "normal"}),
                 PolicySpec("rollout", {"samples": "8"})):
        policy = spec.build()
        for seed in range(5):
            result = engine.run_episode(b_first, policy, seed)  # raises on a bad choice
            assert result.robots[0].path[-1] == b_first.robots[0].destination


def test_paper_expert_scores_are_on_the_team_scale(b_first):
    expert = Expert(beta=0.0)
    expert.reset(b_first, 0)
    scores = expert.scores(at_node_10(b_first))
    assert np.all((scores >= 0) & (scores <= 1))
