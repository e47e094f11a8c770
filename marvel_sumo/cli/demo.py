"""`marvel-sumo demo`: the paper's illustrative mission in SUMO, headless and seeded, explained.

The mission runs in the shipped illustrative bundle (free-flow-matched speeds, light background
traffic) with its costs and budgets moved onto SUMO's own travel times
(``illustrative_b_first_sumo.toml``: calibrated in that bundle, budgets rescaled by each robot's
calibrated / nominal least-expected time). Two SUMO episodes of the shipped MARVEL policy are
narrated; then LET and MARVEL are compared in SUMO (the headline: A detours via 13 to reveal
13->4 for B), and every policy on the graph engine (where the clairvoyant bound is exact).
"""

from __future__ import annotations

import contextlib
import sys
import tempfile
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
from marvel_sumo.sumo.consistency import cost_model_mismatch

DEMO_POLICIES = ("let", "pi_tau", "reliable", "hop", "marvel")
SUMO_POLICIES = ("let", "marvel")
NARRATED_SEEDS = (0, 1)
SCENARIO = "illustrative_b_first_sumo.toml"
DETOUR = [9, 10, 13, 11, 12]  # node ids of robot A's detour through 13


def register(sub) -> None:
    parser = sub.add_parser("demo", help="run the illustrative scenario in SUMO and explain it")
    parser.add_argument("--sumo-episodes", type=validate.count, default=200,
                        help="SUMO episodes per policy for the comparison (default 200)")
    parser.add_argument("--episodes", type=validate.count, default=2000,
                        help="graph-engine episodes per policy for the comparison (default 2000)")
    parser.add_argument("--json", action="store_true",
                        help="print the comparisons as one JSON object (the account goes to stderr)")
    parser.set_defaults(func=run)


def _detour_share(scenario, summary: dict) -> float:
    robot = summary["robots"][0]
    return sum(p["share"] for p in robot["top_paths"] if p["path"] == DETOUR)


def run(args) -> int:
    if not args.json:
        _run(args)
        return 0
    with contextlib.redirect_stdout(sys.stderr):
        document = _run(args)
    print_json(document)
    return 0


def _run(args) -> dict:
    # SUMO episodes one policy drives exactly as another did are not simulated twice
    with tempfile.TemporaryDirectory(prefix="marvel-demo-replays-") as replays:
        return _explain(args, SumoEngine(replays=replays))


def _explain(args, engine: SumoEngine) -> dict:
    started = time.perf_counter()
    scenario = load_scenario(SHIPPED / SCENARIO)
    print(f"Scenario {scenario.name}: robot B has priority; costs and budgets are SUMO's own "
          "(calibrated in the shipped bundle).")
    for i in range(len(scenario.robots)):
        print("  " + scenario.describe_robot(i))
    print("  Edge 13->4 is closed with probability 0.5; it is revealed when a robot reaches 13.")
    bundle = engine.prepare(scenario)
    mismatch = cost_model_mismatch(scenario, bundle)
    print(f"  SUMO bundle {bundle.directory} ({bundle.document['demand']['trips']} background "
          f"trips; robots start from a {engine.warmup_s:g} s warm state)"
          f"{'; WARNING: ' + mismatch if mismatch else ''}\n")
    print("The shipped MARVEL policy drives both robots (with B first, A should detour via 13 to "
          "reveal 13->4 for B):")
    policy = PolicySpec("marvel").build()
    for seed in NARRATED_SEEDS:
        print(narrate(scenario, engine.run_episode(scenario, policy, seed)))
    print(f"\nIn SUMO ({args.sumo_episodes} episodes per policy, seed 0):")
    in_sumo = [evaluate(scenario, PolicySpec(name), args.sumo_episodes, seed=0, engine=engine)
               for name in SUMO_POLICIES]
    print(comparison_table(in_sumo))
    gain = in_sumo[1]["team_sota"] - in_sumo[0]["team_sota"]
    print(f"  MARVEL - LET = {gain:+.3f}; robot A takes the detour 9-10-13-11-12 in "
          f"{100 * _detour_share(scenario, in_sumo[1]):.0f} % of MARVEL's episodes")
    print(f"\nOn the graph engine ({args.episodes} episodes per policy; oracle = clairvoyant "
          "bound):")
    graph = GraphEngine()
    on_graph = [evaluate(scenario, PolicySpec(name), args.episodes, seed=0, engine=graph)
                for name in (*DEMO_POLICIES, "oracle")]
    print(comparison_table(on_graph))
    print(f"\ndemo finished in {time.perf_counter() - started:.1f} s")
    return {"sumo": in_sumo, "graph": on_graph,
            "wall_s": round(time.perf_counter() - started, 1)}
