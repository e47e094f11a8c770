"""Benchmark the paper's baselines: time per decision and per episode, DOT's table memory.

    MARVEL_NETWORKS=../shared/networks python tools/bench_baselines.py \
        [--networks SiouxFalls Winnipeg] [--episodes 10000 20] [--methods dot hop ...]

Each network gets the team `marvel-sumo scenario NETWORK` makes (2 robots, tf = 1, seed 0).
Every method runs its episodes in one process on one core (caches warm up as in a real
evaluation; "first" is the first episode's ms, which pays the cold caches and, with numba, loading
the compiled kernels); the figures printed are measured, never projected, except the "10k s" column,
which scales the measured per-episode time to 10,000 episodes.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.evaluate import Scoreboard, episode_seeds
from marvel_sumo.network import open_network
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import Scenario, team_scenario

METHODS = ("fma", "fma-path", "pql", "dot", "dot-path", "rao", "ddp", "hop", "let")


class TimedPolicy:
    """Wraps a policy and records the wall time of every ``decide`` with two or more choices
    (a lone choice is returned at once by every method; it would flatter the median)."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.name = policy.name
        self.times: list[float] = []
        self.single = 0

    def reset(self, scenario, seed) -> None:
        self.policy.reset(scenario, seed)

    def decide(self, obs) -> int:
        started = time.perf_counter()
        edge = self.policy.decide(obs)
        if len(obs.choices) > 1:
            self.times.append(time.perf_counter() - started)
        else:
            self.single += 1
        return edge


def team(network_name: str) -> Scenario:
    """The team that `marvel-sumo scenario NETWORK` writes (2 robots, tf = 1, seed 0)."""
    return team_scenario(open_network(network_name))


def bench(scenario: Scenario, method: str, episodes: int) -> dict:
    timed = TimedPolicy(PolicySpec(method).build())
    engine = GraphEngine()
    board = Scoreboard(scenario)
    episode_s = []
    started = time.perf_counter()
    for seed in episode_seeds(0, episodes):
        t = time.perf_counter()
        board.add(engine.run_episode(scenario, timed, seed))
        episode_s.append(time.perf_counter() - t)
    wall = time.perf_counter() - started
    decisions = np.array(timed.times) * 1e3
    row = {"method": method, "episodes": episodes, "wall_s": wall,
           "episode_ms": 1e3 * wall / episodes,
           "episode_p95_ms": 1e3 * float(np.percentile(episode_s, 95)),
           "first_ms": 1e3 * episode_s[0],
           "decisions_per_episode": (len(decisions) + timed.single) / episodes,
           "choices_per_episode": len(decisions) / episodes,
           "decision_median_ms": float(np.median(decisions)) if len(decisions) else 0.0,
           "decision_p95_ms": float(np.percentile(decisions, 95)) if len(decisions) else 0.0,
           "team_sota": board.team_sota}
    tables = getattr(timed.policy, "_tables", None)
    if method.startswith("dot") and tables is not None:
        sizes = [t.nbytes for t in tables.tables]
        row["dot_tables"] = len(sizes)
        row["dot_table_mb"] = max(sizes) / 2 ** 20 if sizes else 0.0
        row["dot_cache_mb"] = sum(sizes) / 2 ** 20
        row["dot_delta"] = tables.costs.grid.delta
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--networks", nargs="+", default=["SiouxFalls", "Winnipeg"])
    parser.add_argument("--episodes", nargs="+", type=int, default=[10_000, 20],
                        help="episodes per network, in the order of --networks")
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    args = parser.parse_args()
    if not os.environ.get("MARVEL_NETWORKS"):
        parser.error("set MARVEL_NETWORKS (e.g. ../shared/networks)")
    try:
        import torch
        torch.set_num_threads(1)
    except ImportError:
        pass
    for network, episodes in zip(args.networks, args.episodes):
        scenario = team(network)
        print(f"\n{scenario.name}: {scenario.network.num_nodes} nodes, "
              f"{scenario.network.num_edges} edges, {len(scenario.uncertain_edges)} uncertain, "
              f"budgets {[round(r.budget, 2) for r in scenario.robots]}, {episodes} episodes")
        print("decisions: those with >= 2 open choices (dec/ep counts all, in brackets those)")
        print(f"{'method':<10}{'wall s':>9}{'ep ms':>9}{'first':>9}{'ep p95':>9}{'dec/ep':>13}"
              f"{'dec med':>9}{'dec p95':>9}{'10k s':>9}{'J':>8}  DOT tables")
        for method in args.methods:
            row = bench(scenario, method, episodes)
            extra = ""
            if "dot_tables" in row:
                extra = (f"  δ={row['dot_delta']:.4f}, {row['dot_tables']} tables, largest "
                         f"{row['dot_table_mb']:.2f} MB, cached {row['dot_cache_mb']:.1f} MB")
            print(f"{method:<10}{row['wall_s']:>9.2f}{row['episode_ms']:>9.2f}"
                  f"{row['first_ms']:>9.1f}"
                  f"{row['episode_p95_ms']:>9.2f}{row['decisions_per_episode']:>6.1f}"
                  f" ({row['choices_per_episode']:>4.1f})"
                  f"{row['decision_median_ms']:>9.3f}{row['decision_p95_ms']:>9.2f}"
                  f"{row['episode_ms'] * 10:>9.1f}{row['team_sota']:>8.4f}{extra}", flush=True)


if __name__ == "__main__":
    main()
