"""Measure the SUMO traffic against the network's: validation tables, graph-vs-SUMO agreement of
calibrated scenarios, episode wall times (warm starts, workers) and co-simulation overhead.

Run (MARVEL_NETWORKS set):
  python tools/bench_sumo_traffic.py validate SiouxFalls Anaheim Berlin-Friedrichshain
  python tools/bench_sumo_traffic.py --match-times equilibrium validate SiouxFalls
  python tools/bench_sumo_traffic.py agreement [--teams 3] [--sumo-episodes 40]
  python tools/bench_sumo_traffic.py --match-times equilibrium agreement --uncalibrated
  python tools/bench_sumo_traffic.py episodes [--episodes 10]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.sumo import SumoEngine, sumo_seed
from marvel_sumo.engine.world import sample_open
from marvel_sumo.evaluate import evaluate
from marvel_sumo.network import open_network
from marvel_sumo.policies import PolicySpec
from marvel_sumo.scenario import CostModel, team_scenario
from marvel_sumo.sumo.calibrate import calibrate, write_calibration
from marvel_sumo.sumo.convert import ConvertOptions, convert_network
from marvel_sumo.sumo.rebudget import calibrated_scenario
from marvel_sumo.sumo.session import Simulation, close_edges, sumo_command
from marvel_sumo.sumo.warm import episode_options


def _bundle(name: str, folder: Path, scale: float | None, validate: bool = True,
            match_times: str = "free-flow"):
    started = time.perf_counter()
    bundle = convert_network(open_network(name), folder / name, demand_scale=scale,
                             options=ConvertOptions(match_times=match_times, validate=validate))
    return bundle, time.perf_counter() - started


def validate(args) -> None:
    print(f"{'network':<24}{'scale':>7}{'trips':>8}{'GEH<5':>8}{'|t/c-1|':>9}{'t/c':>7}"
          f"{'teleports':>10}{'signals':>8}{'convert s':>10}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.networks:
            bundle, seconds = _bundle(name, Path(tmp), args.demand_scale,
                                      match_times=args.match_times)
            v = bundle.document["validation"]
            print(f"{name:<24}{bundle.document['demand']['scale']:>7g}"
                  f"{bundle.document['demand']['trips']:>8}{100 * v['geh_below_5']:>7.1f}%"
                  f"{v['median_abs_time_error']:>9.3f}{v['median_time_ratio']:>7.3f}"
                  f"{v['teleports']:>10}{bundle.document['signals']:>8}{seconds:>10.1f}")


def _team(network, seed: int, mean: str = "free_flow"):
    return team_scenario(network, 3, 1.2, seed, cost=CostModel(mean=mean, cv=0.1),
                         rng=np.random.default_rng(seed), name=f"SiouxFalls_team{seed}")


def agreement(args) -> None:
    network = open_network("SiouxFalls")
    with tempfile.TemporaryDirectory() as tmp:
        bundle, _ = _bundle("SiouxFalls", Path(tmp), args.demand_scale, validate=False,
                            match_times=args.match_times)
        engine = SumoEngine(bundle=str(bundle.directory))
        print(f"{'team':<8}{'graph let':>10}{'SUMO let':>10}{'|diff|':>8}{'SUMO CI95':>18}"
              f"{'assumed':>9}")
        for seed in range(1, args.teams + 1):
            if args.uncalibrated:  # the μ the bundle's speeds were matched to
                scenario = _team(network, seed, {"equilibrium": "flow"}.get(args.match_times,
                                                                            "free_flow"))
                document = {"too_few": "-"}
            else:
                team = _team(network, seed)
                document = calibrate(bundle, team, args.calibration_episodes, seed=1000 * seed)
                path = write_calibration(document, Path(tmp) / f"calibration{seed}.json")
                scenario = calibrated_scenario(team, path)
            graph = evaluate(scenario, PolicySpec("let"), args.graph_episodes, seed=0,
                             engine=GraphEngine())
            sumo = evaluate(scenario, PolicySpec("let"), args.sumo_episodes, seed=0,
                            engine=engine)
            low, high = sumo["team_sota_ci95"]
            print(f"{seed:<8}{graph['team_sota']:>10.3f}{sumo['team_sota']:>10.3f}"
                  f"{abs(graph['team_sota'] - sumo['team_sota']):>8.3f}"
                  f"{f'{low:.3f}-{high:.3f}':>18}{document['too_few']:>9}", flush=True)


def episodes(args) -> None:
    network = open_network("SiouxFalls")
    scenario = _team(network, 1)
    policy = PolicySpec("let")
    with tempfile.TemporaryDirectory() as tmp:
        bundle, _ = _bundle("SiouxFalls", Path(tmp), args.demand_scale, validate=False)
        engine = SumoEngine(bundle=str(bundle.directory))
        engine.prepare(scenario)
        seeds = list(range(args.episodes))
        walls, steps = [], []
        built = policy.build()
        for seed in seeds:
            started = time.perf_counter()
            result = engine.run_episode(scenario, built, seed)
            walls.append(time.perf_counter() - started)
            steps.append(max(o.arrival_time or 0 for o in result.robots))
        print(f"SiouxFalls (scale {bundle.document['demand']['scale']:g}), 3 robots, let: "
              f"{np.mean(walls):.2f} s wall per episode (median {np.median(walls):.2f}, max "
              f"{np.max(walls):.2f}) over {len(seeds)} episodes on one core")
        plain = []
        for seed, wall, robot_time in zip(seeds, walls, steps):
            seconds = float(bundle.units.seconds(robot_time)) + 1
            command = sumo_command(bundle, sumo_seed(seed), extra=episode_options(
                bundle, engine.warmup_s))
            started = time.perf_counter()
            with Simulation(command) as traci:
                close_edges(traci, [engine._view(scenario).ids[e]
                                    for e in np.flatnonzero(~sample_open(scenario, seed))])
                traci.simulationStep(traci.simulation.getTime() + seconds)
            plain.append(time.perf_counter() - started)
        ratio = np.sum(walls) / np.sum(plain)
        print(f"  plain libsumo (same warm state, closures and simulated time, no robots): "
              f"{np.mean(plain):.2f} s -> co-simulation overhead x{ratio:.2f}")
        for workers in (1, 2):
            started = time.perf_counter()
            list(SumoEngine(bundle=str(bundle.directory), workers=workers).episodes(
                scenario, policy, range(100, 100 + args.episodes)))
            print(f"  --workers {workers}: {time.perf_counter() - started:.1f} s for "
                  f"{args.episodes} episodes", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demand-scale", type=float, default=None)
    parser.add_argument("--match-times", choices=("none", "free-flow", "equilibrium"),
                        default="free-flow", help="link speed target (convert --match-times)")
    sub = parser.add_subparsers(dest="command", required=True)
    v = sub.add_parser("validate")
    v.add_argument("networks", nargs="+")
    v.set_defaults(func=validate)
    a = sub.add_parser("agreement")
    a.add_argument("--teams", type=int, default=3)
    a.add_argument("--calibration-episodes", type=int, default=20)
    a.add_argument("--sumo-episodes", type=int, default=40)
    a.add_argument("--graph-episodes", type=int, default=4000)
    a.add_argument("--uncalibrated", action="store_true",
                   help="budgets on the μ the speeds were matched to (free-flow times, or the "
                        "equilibrium costs with --match-times equilibrium), no calibration")
    a.set_defaults(func=agreement)
    e = sub.add_parser("episodes")
    e.add_argument("--episodes", type=int, default=10)
    e.set_defaults(func=episodes)
    args = parser.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
