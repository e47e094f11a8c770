"""A learner on the PettingZoo environment: tabular REINFORCE for the team, in seconds.

Each agent keeps softmax logits θ[agent, node, knowledge] over its D actions, where "knowledge" is
the team's known state of the uncertain edges (read from the observation's ``edge`` block), and
only its legal actions (``infos[agent]["action_mask"]``) get probability. Every agent is updated
with the team's return J = Σ_i λ_i·1[on time] (the sum of all agents' ``on_time`` rewards,
paper eq. 1) minus a running-mean baseline: the REINFORCE gradient
∇ log π(a|s) · (J − b). With a shared return, robot A can learn the paper's Fig. 1 detour, which
costs A on-time chance but reveals 13→4 for the more important robot B.

Training plays episodes 0, 1, 2, ... of ``evaluate --seed 0``; the greedy policy is then scored on
episodes of ``--seed 1`` and compared with LET on exactly the same episodes (common random
numbers). Run:

    python tools/train_env_example.py [--episodes 3000] [--scenario FILE] [--lr 0.5]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from marvel_sumo.env import parallel_env
from marvel_sumo.env.observations import EDGE_FEATURES
from marvel_sumo.evaluate import evaluate
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import load_scenario

_KNOWN = [EDGE_FEATURES.index(f) for f in ("open", "closed", "unknown")]


@dataclass
class Config:
    """REINFORCE settings (every field is a command-line option)."""

    scenario: str = str(SHIPPED / "illustrative_b_first.toml")
    episodes: int = 3000        # training episodes
    eval_episodes: int = 1000   # greedy-policy episodes, scored against LET on the same seeds
    lr: float = 0.5             # step size on the logits
    baseline_decay: float = 0.99
    seed: int = 0               # the learner's own sampling seed


def state_key(agent: str, obs: dict, uncertain: np.ndarray) -> tuple:
    """(agent, node, known state of each uncertain edge): the tabular policy's state."""
    node = int(np.flatnonzero(obs["node"][:, 0])[0])
    known = obs["edge"][uncertain][:, _KNOWN].argmax(axis=1)
    return agent, node, tuple(known.tolist())


def masked_softmax(logits: np.ndarray, mask: np.ndarray) -> np.ndarray:
    z = np.where(mask > 0, logits, -np.inf)
    z = np.exp(z - z.max())
    return z / z.sum()


def play(env, theta, uncertain, rng, greedy: bool, seed: int | None = None):
    """One episode; returns the team return J and the (state, action, probabilities) taken."""
    observations, infos = env.reset(seed=seed)
    trace, team_return = [], 0.0
    while env.agents:
        actions = {}
        for agent in env.agents:
            if not infos[agent]["acting"]:
                continue
            key = state_key(agent, observations[agent], uncertain)
            probs = masked_softmax(theta[key], infos[agent]["action_mask"])
            action = int(probs.argmax()) if greedy else int(rng.choice(len(probs), p=probs))
            trace.append((key, action, probs))
            actions[agent] = action
        observations, rewards, _, _, infos = env.step(actions)
        team_return += sum(rewards.values())
    return team_return, trace


def main(config: Config) -> None:
    scenario = load_scenario(config.scenario)
    env = parallel_env(scenario)
    degree = env.action_space(env.possible_agents[0]).n
    theta: defaultdict = defaultdict(lambda: np.zeros(degree))
    uncertain = scenario.uncertain_edges
    rng = np.random.default_rng(config.seed)
    baseline, steps, started = 0.0, 0, time.perf_counter()
    for episode in range(config.episodes):
        team_return, trace = play(env, theta, uncertain, rng, greedy=False)
        advantage = team_return - baseline
        baseline = config.baseline_decay * baseline + (1 - config.baseline_decay) * team_return
        for key, action, probs in trace:
            gradient = -probs
            gradient[action] += 1.0
            theta[key] += config.lr * advantage * gradient
        steps += len(trace)
        if (episode + 1) % 500 == 0:
            rate = steps / (time.perf_counter() - started)
            print(f"episode {episode + 1:>6}  baseline J {baseline:.3f}  {rate:,.0f} decisions/s")
    scored = parallel_env(scenario, evaluation_seed=1)
    learned = np.mean([play(scored, theta, uncertain, rng, greedy=True, seed=k)[0]
                       for k in range(config.eval_episodes)])
    let = evaluate(scenario, PolicySpec("let"), config.eval_episodes, seed=1)["team_sota"]
    oracle = evaluate(scenario, PolicySpec("oracle"), config.eval_episodes, seed=1)["team_sota"]
    print(f"greedy REINFORCE team SOTA {learned:.3f}   LET {let:.3f}   clairvoyant {oracle:.3f}  "
          f"({config.eval_episodes} episodes of seed 1, {time.perf_counter() - started:.1f} s)")


def parse() -> Config:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for name, value in vars(Config()).items():
        parser.add_argument(f"--{name.replace('_', '-')}", type=type(value), default=value)
    return Config(**vars(parser.parse_args()))


if __name__ == "__main__":
    main(parse())
