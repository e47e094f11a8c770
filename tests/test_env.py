"""The PettingZoo environment: the official API test, and episodes equal to the engine's own
(an episode with seed k in the environment is episode k of `evaluate`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

for _module in ("pettingzoo", "greenlet"):
    pytest.importorskip(_module, reason="the env extra is not installed: pip install -e '.[env]'")

from pettingzoo.test import parallel_api_test  # noqa: E402

from marvel_sumo.engine import GraphEngine  # noqa: E402
from marvel_sumo.env import MarvelParallelEnv  # noqa: E402
from marvel_sumo.evaluate import episode_seeds, run_episodes  # noqa: E402
from marvel_sumo.policies import PolicySpec  # noqa: E402
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec  # noqa: E402

from helpers import network_from_edges, random_scenario  # noqa: E402


def play(env: MarvelParallelEnv, policy, seed: int | None = None):
    """Drives ``env`` with one of the project's policies; returns the result and reward sums."""
    observations, infos = env.reset(seed=seed)
    policy.reset(env.scenario, env.episode_seed)
    totals = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:
        actions = {}
        decision = env.decision
        if decision is not None:
            agent = env.possible_agents[decision.robot]
            assert infos[agent]["acting"]
            edge = policy.decide(decision)
            action = int(np.flatnonzero(observations[agent]["out_edges"] == edge)[0])
            assert infos[agent]["action_mask"][action] == 1
            actions = {a: 0 for a in env.agents} | {agent: action}  # the others' are ignored
        observations, rewards, terminations, _, infos = env.step(actions)
        for agent, reward in rewards.items():
            totals[agent] += reward
    return env.result, totals


@pytest.mark.parametrize("reward", ["on_time", "surrogate"])
def test_parallel_api_graph(b_first, reward):
    parallel_api_test(MarvelParallelEnv(b_first, reward=reward), num_cycles=300)


@pytest.mark.parametrize("name", ["let", "expert"])
def test_episode_k_is_episode_k_of_evaluate(b_first, name):
    seed, episodes = 3, 12
    spec = PolicySpec(name)
    evaluated = list(run_episodes(b_first, spec, episode_seeds(seed, episodes)))
    env = MarvelParallelEnv(b_first, evaluation_seed=seed)
    policy = spec.build()
    for k in (0, 5, 11):
        result, totals = play(env, policy, seed=k)
        assert result == evaluated[k]
        assert result == GraphEngine().run_episode(b_first, spec.build(), (seed << 32) | k)
        assert sum(totals.values()) == pytest.approx(result.team_sota)
        for robot, outcome in zip(b_first.robots, result.robots):
            assert totals[robot.id] == (robot.weight if outcome.on_time else 0.0)


def test_reset_without_seed_walks_the_evaluation_in_order():
    scenario = random_scenario(4, nodes=9, robots=3)
    spec = PolicySpec("let")
    evaluated = list(run_episodes(scenario, spec, episode_seeds(0, 4)))
    env, policy = MarvelParallelEnv(scenario), spec.build()
    assert [play(env, policy)[0] for _ in range(4)] == evaluated


def test_surrogate_rewards_sum_to_the_score_minus_the_start_potential(b_first):
    env, policy = MarvelParallelEnv(b_first, reward="surrogate"), PolicySpec("let").build()
    for k in range(4):
        env.reset(seed=k)
        start = sum(w * v for w, v in zip(env.reward.weights, env.reward.value))
        result, totals = play(env, policy, seed=k)
        assert sum(totals.values()) == pytest.approx(result.team_sota - start)


def test_masked_and_missing_actions_are_clear_errors(b_first):
    env = MarvelParallelEnv(b_first)
    _, infos = env.reset(seed=0)
    agent = env.possible_agents[env.decision.robot]
    closed = np.flatnonzero(infos[agent]["action_mask"] == 0)
    with pytest.raises(ValueError, match="not an open out-edge"):
        env.step({agent: int(closed[0])})
    with pytest.raises(ValueError, match="must act"):
        env.step({})
    env.close()


def test_observations_follow_the_documented_layout(b_first):
    env = MarvelParallelEnv(b_first)
    observations, infos = env.reset(seed=2)
    net = b_first.network
    for i, agent in enumerate(env.possible_agents):
        obs = observations[agent]
        assert env.observation_space(agent).contains(obs)
        assert obs["node"][b_first.robots[i].origin, 0] == 1  # here
        assert obs["node"][b_first.robots[i].destination, 2] == 1  # destination
        assert (obs["edge_index"] == np.stack([net.tail, net.head])).all()
        edges = obs["out_edges"][obs["out_edges"] >= 0]
        assert (edges == net.out_of(b_first.robots[i].origin)).all()
    decision = env.decision
    agent = env.possible_agents[decision.robot]
    mask = infos[agent]["action_mask"].astype(bool)
    assert set(observations[agent]["out_edges"][mask]) == set(decision.choices.tolist())
    env.close()


def test_the_training_example_runs():
    script = Path(__file__).resolve().parents[1] / "tools" / "train_env_example.py"
    done = subprocess.run([sys.executable, str(script), "--episodes", "500",
                           "--eval-episodes", "100"], capture_output=True, text=True, check=True)
    assert "greedy REINFORCE team SOTA" in done.stdout


def test_a_robot_stranded_at_its_origin_never_acts_and_terminates():
    network = network_from_edges([(1, 2, 1.0), (2, 1, 1.0)])
    base = Scenario(name="stranded", network=network, robots=(),
                    cost=CostModel(mean="free_flow", cv=(0.0, 0.0)),
                    uncertain=UncertainSpec(edges={0: 1e-9}), seed=0)
    scenario = base.with_robots((Robot(id="solo", origin=0, destination=1, budget=2.0,
                                       weight=1.0),))
    env = MarvelParallelEnv(scenario)
    observations, infos = env.reset(seed=0)
    assert env.decision is None and not infos["solo"]["acting"]
    assert env.observation_space("solo").contains(observations["solo"])
    _, rewards, terminations, _, infos = env.step({})
    assert terminations == {"solo": True} and rewards == {"solo": 0.0}
    assert infos["solo"]["failure"] == "stranded" and env.agents == []
