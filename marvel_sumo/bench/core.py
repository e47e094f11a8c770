"""Speed and memory figures for the core engine (printed by `marvel-sumo bench`, never asserted).

Targets (issue 2): 10,000 episodes of `let` for a 2-robot SiouxFalls team in ≤ 5 s and for a
2-robot Winnipeg team in ≤ 30 s on one core; memory flat in the number of episodes.
"""

from __future__ import annotations

import resource
import sys
import time
import tracemalloc

from tqdm import tqdm

from marvel_sumo.evaluate import evaluate
from marvel_sumo.network import open_network
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.scenario import Scenario, team_scenario


def _peak_traced(scenario: Scenario, policy: str, episodes: int) -> float:
    tracemalloc.start()
    evaluate(scenario, PolicySpec(policy), episodes, seed=1)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def core_benchmark(networks: tuple[str, ...] = ("SiouxFalls", "Winnipeg"), policy: str = "let",
                   episodes: int = 10_000, progress: bool = False) -> list[dict]:
    """Wall time of ``episodes`` episodes per network, and traced peak memory at 1k vs 10k."""
    rows = []
    # Three timed runs per network (the timing, then memory at 1/10 and at all episodes).
    bar = tqdm(total=len(networks) * 3, desc="bench", unit="run", disable=not progress,
               file=sys.stderr)
    for name in networks:
        scenario = team_scenario(open_network(name))
        started = time.perf_counter()
        summary = evaluate(scenario, PolicySpec(policy), episodes, seed=0)
        wall = time.perf_counter() - started
        bar.update()
        small = _peak_traced(scenario, policy, max(episodes // 10, 1))
        bar.update()
        large = _peak_traced(scenario, policy, episodes)
        bar.update()
        rows.append({"network": name, "policy": policy, "episodes": episodes,
                     "wall_s": round(wall, 2), "episodes_per_s": round(episodes / wall),
                     "team_sota": round(summary["team_sota"], 4),
                     "peak_mib_small": round(small, 2), "peak_mib_large": round(large, 2),
                     "max_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                                          / 1024, 1)})
    bar.close()
    return rows
