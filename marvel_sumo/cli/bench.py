"""`marvel-sumo bench`: print the core engine's speed and memory figures."""

from __future__ import annotations

import os

from marvel_sumo import validate
from marvel_sumo.benchmarks import core_benchmark
from marvel_sumo.cli.common import print_json


def register(sub) -> None:
    parser = sub.add_parser("bench", help="measure engine speed and memory (prints figures)")
    parser.add_argument("--networks", nargs="+", default=["SiouxFalls", "Winnipeg"])
    parser.add_argument("--policy", default="let")
    parser.add_argument("--episodes", type=validate.count, default=10_000)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args) -> int:
    # One core, as the targets are stated (numpy's BLAS threads are not used by the engine).
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    rows = core_benchmark(tuple(args.networks), args.policy, args.episodes, progress=True)
    if args.json:
        print_json({"benchmark": "core", "rows": rows})
        return 0
    print(f"{'network':<14}{'policy':<10}{'episodes':>9}{'wall s':>9}{'ep/s':>8}{'team SOTA':>11}"
          f"{'peak MiB 1/10':>15}{'peak MiB all':>14}")
    for r in rows:
        print(f"{r['network']:<14}{r['policy']:<10}{r['episodes']:>9}{r['wall_s']:>9.2f}"
              f"{r['episodes_per_s']:>8}{r['team_sota']:>11.4f}{r['peak_mib_small']:>15.2f}"
              f"{r['peak_mib_large']:>14.2f}")
    return 0
