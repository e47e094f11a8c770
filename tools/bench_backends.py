"""Episodes per second of a SUMO evaluation on each backend: 1 worker, W processes, Ray.

The same evaluation (a random SiouxFalls team, LET, the same seed) runs in this process, in a
pool of ``--workers`` processes and on a local Ray instance with as many CPUs; the summaries must
agree exactly (common random numbers), and the load average is printed next to the figures.
The bundle is converted once (cached) before any timing.

Run: MARVEL_NETWORKS=../shared/networks python tools/bench_backends.py [--episodes N]
       [--workers W] [--network SiouxFalls] [--robots K] [--policy let]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from marvel_sumo.backends import InProcess, ProcessPool, RayCluster
from marvel_sumo.engine.sumo import SumoEngine
from marvel_sumo.evaluate import evaluate
from marvel_sumo.network import open_network
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import team_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--network", default="SiouxFalls")
    parser.add_argument("--robots", type=int, default=2)
    parser.add_argument("--policy", default="let")
    args = parser.parse_args()
    network = open_network(args.network)
    scenario = team_scenario(network, args.robots, 1.0, 0, rng=np.random.default_rng(0),
                             name=f"{args.network}_bench")
    engine = SumoEngine().prepared(scenario)  # converts (or finds) the bundle, untimed
    spec = PolicySpec(args.policy)
    backends = {"1 worker": InProcess(), f"{args.workers} processes": ProcessPool(args.workers),
                f"Ray, {args.workers} CPUs": RayCluster(num_cpus=args.workers)}
    print(f"{args.network}, {args.robots} robots, {args.policy}, {args.episodes} SUMO episodes "
          f"per backend, {os.cpu_count()} cores")
    print(f"{'backend':<16}{'episodes/s':>11}{'wall s':>9}{'team SOTA':>11}{'load before':>13}")
    reference = None
    for label, backend in backends.items():
        if isinstance(backend, RayCluster):
            backend.connect()  # the instance's start-up is not an episode cost
        load = os.getloadavg()[0]
        started = time.perf_counter()
        summary = evaluate(scenario, spec, args.episodes, seed=0, engine=engine,
                           backend=backend)
        wall = time.perf_counter() - started
        summary.pop("wall_s")
        reference = reference or summary
        same = "" if summary == reference else "  DIFFERS from the 1-worker run"
        print(f"{label:<16}{args.episodes / wall:>11.3f}{wall:>9.1f}"
              f"{summary['team_sota']:>11.3f}{load:>13.2f}{same}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
