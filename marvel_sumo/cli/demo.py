"""`marvel-sumo demo`: the paper's illustrative mission in SUMO, headless and seeded, explained.

Two SUMO episodes of the shipped MARVEL policy are narrated (each robot's route, what was
revealed when, arrival against budget, the team result); light background traffic and the robots' speed deviation make outcomes
differ between seeds. Then the policies are compared in SUMO, in SUMO again with the cost model
calibrated from SUMO, and, with many more episodes, on the graph engine (where the clairvoyant
bound is exact).
"""

from __future__ import annotations

import contextlib
import sys
import time

from marvel_sumo import validate
from marvel_sumo.cli.common import print_json
from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.sumo import SumoEngine
from marvel_sumo.evaluate import evaluate
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.report import comparison_table, narrate
from marvel_sumo.scenario import load_scenario

DEMO_POLICIES = ("let", "pi_tau", "reliable", "hop", "marvel")
NARRATED_SEEDS = (0, 1)
CALIBRATED = "illustrative_b_first_sumo.toml"


def register(sub) -> None:
    parser = sub.add_parser("demo", help="run the illustrative scenario in SUMO and explain it")
    parser.add_argument("--sumo-episodes", type=validate.count, default=30,
                        help="SUMO episodes per policy for the comparison (default 30)")
    parser.add_argument("--episodes", type=validate.count, default=2000,
                        help="graph-engine episodes per policy for the comparison (default 2000)")
    parser.add_argument("--json", action="store_true",
                        help="print the comparisons as one JSON object (the account goes to stderr)")
    parser.set_defaults(func=run)


def run(args) -> int:
    if not args.json:
        _run(args)
        return 0
    with contextlib.redirect_stdout(sys.stderr):
        document = _run(args)
    print_json(document)
    return 0


def _run(args) -> dict:
    started = time.perf_counter()
    scenario = load_scenario(SHIPPED / "illustrative_b_first.toml")
    print(f"Scenario {scenario.name}: robot B has priority.")
    for i in range(len(scenario.robots)):
        print("  " + scenario.describe_robot(i))
    print("  Edge 13->4 is closed with probability 0.5; it is revealed when a robot reaches 13.")
    engine = SumoEngine()
    bundle = engine.resolve_bundle(scenario)
    print(f"  SUMO bundle {bundle.directory} ({bundle.document['demand']['trips']} background "
          f"trips; robots start after {engine.warmup_s:g} s of traffic)\n")
    print("The shipped MARVEL policy drives both robots (with B first, A should detour via 13 to "
          "reveal 13->4 for B):")
    policy = PolicySpec("marvel").build()
    for seed in NARRATED_SEEDS:
        print(narrate(scenario, engine.run_episode(scenario, policy, seed)))
    print(f"\nIn SUMO ({args.sumo_episodes} episodes per policy):")
    in_sumo = [evaluate(scenario, PolicySpec(name), args.sumo_episodes, seed=0, engine=engine)
               for name in DEMO_POLICIES]
    print(comparison_table(in_sumo))
    print("  (SUMO's travel times include junctions and traffic, so they differ from the graph "
          "model's means;\n   policies trained or tuned on the graph model can lose there.)")
    calibrated = load_scenario(SHIPPED / CALIBRATED)
    print(f"\nIn SUMO again, the policies told SUMO's own travel times ({CALIBRATED}, from "
          "'marvel-sumo calibrate'):")
    in_sumo_calibrated = [evaluate(calibrated, PolicySpec(name), args.sumo_episodes, seed=0,
                                   engine=engine) for name in ("let", "marvel")]
    print(comparison_table(in_sumo_calibrated))
    print(f"\nOn the graph engine ({args.episodes} episodes per policy; oracle = clairvoyant "
          "bound):")
    graph = GraphEngine()
    on_graph = [evaluate(scenario, PolicySpec(name), args.episodes, seed=0, engine=graph)
                for name in (*DEMO_POLICIES, "oracle")]
    print(comparison_table(on_graph))
    print(f"\ndemo finished in {time.perf_counter() - started:.1f} s")
    return {"sumo": in_sumo, "sumo_calibrated": in_sumo_calibrated, "graph": on_graph,
            "wall_s": round(time.perf_counter() - started, 1)}
