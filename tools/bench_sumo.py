"""Benchmark the SUMO co-simulation: conversion time per network, simulated seconds per wall
second, and the co-simulation overhead (engine with robots under LET / plain libsumo stepping).

Run: MARVEL_NETWORKS=../shared/networks python tools/bench_sumo.py [--episodes N]
       [--demand-scale F] [--robots K]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

from marvel_sumo.engine.sumo import SumoEngine
from marvel_sumo.network import open_network
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import CostModel, team_scenario
from marvel_sumo.bench.sumo import conversion_time, overhead, stepping_rate
from marvel_sumo.sumo.convert import convert_network

NETWORKS = ("illustrative", "SiouxFalls", "Anaheim", "Winnipeg", "Barcelona",
            "Eastern-Massachusetts", "Berlin-Friedrichshain", "Berlin-Mitte-Center")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--demand-scale", type=float, default=0.02)
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--stepping-s", type=float, default=1800.0)
    args = parser.parse_args()
    names = NETWORKS if os.environ.get("MARVEL_NETWORKS") else NETWORKS[:1]
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'network':<24}{'convert s':>10}{'trips':>8}{'sim s/wall s':>14}"
              f"{'vehicles':>10}{'speed/limit':>13}")
        for name in names:
            seconds, bundle = conversion_time(name, Path(tmp) / name)
            rate = stepping_rate(bundle, args.stepping_s)
            print(f"{name:<24}{seconds:>10.2f}{bundle.document['demand']['trips']:>8}"
                  f"{rate.rate:>14.0f}{rate.mean_vehicles:>10.0f}{rate.speed_ratio:>13.2f}")
        if "SiouxFalls" not in names:
            return
        network = open_network("SiouxFalls")
        bundle = convert_network(network, Path(tmp) / "sf", demand_scale=args.demand_scale)
        scenario = team_scenario(network, args.robots, 1.2, seed=1, name="SiouxFalls_bench",
                                 cost=CostModel(mean="free_flow"), rng=np.random.default_rng(1))
        engine = SumoEngine(bundle=str(bundle.directory))
        rate = stepping_rate(bundle, args.stepping_s)
        result = overhead(engine, scenario, PolicySpec("let").build(), range(args.episodes))
        print(f"\nSiouxFalls at demand scale {args.demand_scale:g}: "
              f"{rate.mean_vehicles:.0f} vehicles on average, mean speed "
              f"{rate.speed_ratio:.2f} of the limit")
        print(f"co-simulation: {result.episodes} episodes, {args.robots} robots under let, "
              f"{result.arrived}/{result.robots} arrived, {result.simulated_s:.0f} simulated s")
        print(f"  engine {result.engine_wall_s:.2f} s, plain stepping {result.plain_wall_s:.2f} s"
              f" -> overhead ratio {result.ratio:.3f}")
        print(f"  engine speed {result.simulated_s / result.engine_wall_s:.0f} simulated s per "
              "wall s")


if __name__ == "__main__":
    main()
