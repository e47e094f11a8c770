"""The MARVEL experts: path moments, the paper's one-step expert, the team rollout expert."""

from __future__ import annotations

import numpy as np

from helpers import at_node_10, random_scenario

from marvel_sumo.engine import GraphEngine, Knowledge
from marvel_sumo.marvel.let_steps import LetStepsCache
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


class _Values:
    """Wraps a rollout and keeps the choice values of every decision it makes."""

    def __init__(self, rollout: TeamRollout) -> None:
        self.rollout, self.name, self.values = rollout, rollout.name, []

    def reset(self, scenario, seed) -> None:
        self.rollout.reset(scenario, seed)

    def decide(self, obs) -> int:
        if len(obs.choices) > 1:
            self.values.append(self.rollout.values(obs))
        return self.rollout.decide(obs)


def _rollout_values(scenarios, stretches: bool, episodes: int) -> list[np.ndarray]:
    engine = GraphEngine()
    kept = []
    for scenario in scenarios:
        rollout = TeamRollout(samples=6, scouts=1)
        rollout.stretches = stretches
        recorder = _Values(rollout)
        for seed in range(episodes):
            engine.run_episode(scenario, recorder, seed)
        kept += recorder.values
    return kept


def _same_values(scenarios, episodes: int) -> None:
    walked = _rollout_values(scenarios, True, episodes)
    stepped = _rollout_values(scenarios, False, episodes)
    assert len(walked) == len(stepped) > 0
    for a, b in zip(walked, stepped):
        assert np.array_equal(a, b)  # to the last bit


def test_rollout_walks_uneventful_stretches_exactly_as_step_by_step(b_first, a_first):
    # robots cross each other's reveals mid-stretch on these: the re-planning after news
    _same_values([b_first, a_first, *(random_scenario(seed, nodes=14, robots=3)
                                      for seed in range(6))], episodes=4)


def test_rollout_stretches_on_siouxfalls_scout_missions(networks_dir):
    from marvel_sumo.network import open_network
    from marvel_sumo.scenario.missions import mission_and_situation
    from marvel_sumo.scenario.model import Scenario

    network = open_network(str(networks_dir / "SiouxFalls"))
    base = Scenario(name="SiouxFalls", network=network, robots=())
    scenarios = [mission_and_situation(base, "scout", seed)[0] for seed in (3, 4)]
    _same_values(scenarios, episodes=2)


def test_let_steps_are_the_argmin_over_the_open_out_edges():
    scenario = random_scenario(11, nodes=16)
    net = scenario.network
    tables = ToGoCache(scenario)
    steps = LetStepsCache(tables)
    rng = np.random.default_rng(0)
    for _ in range(20):
        closed = tuple(sorted(int(e) for e in rng.choice(net.num_edges, 5, replace=False)))
        target = int(rng.integers(net.num_nodes))
        state = np.zeros(net.num_edges, dtype=np.int8)
        state[list(closed)] = 2  # CLOSED
        tree = tables.tree(target, closed, state)
        made = steps.get(target, closed)
        for node in range(net.num_nodes):
            out = net.out_of(node)
            open_ = out[state[out] != 2]
            total = scenario.mu[open_] + tree.mu[net.head[open_]]
            edge, head, best = made.step(node, state.tolist())
            if len(open_) == 0 or not np.isfinite(total.min()):
                assert edge == -1 and head == -1 and best == np.inf
            else:
                k = int(np.argmin(total))
                assert (edge, head, best) == (int(open_[k]), int(net.head[open_[k]]), total[k])
