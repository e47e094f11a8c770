"""`marvel-sumo evaluate SCENARIO --policy NAME [--episodes N] [--seed S] [--json]
[--backend process|ray] [--workers W] [--ray-address ADDR]`."""

from __future__ import annotations

from marvel_sumo.cli.backend import add_backend_options, backend_from
from marvel_sumo.cli.common import (add_policy_options, add_run_options, policy_spec, print_json,
                                    print_summary)
from marvel_sumo.evaluate import evaluate
from marvel_sumo.scenario import load_scenario


def register(sub) -> None:
    parser = sub.add_parser("evaluate", help="Monte Carlo evaluation on the graph engine")
    parser.add_argument("scenario", help="a scenario file (TOML)")
    add_policy_options(parser)
    add_run_options(parser, episodes=10_000)
    add_backend_options(parser)
    parser.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    summary = evaluate(scenario, policy_spec(args), args.episodes, args.seed,
                       progress=not args.json, backend=backend_from(args))
    print_json(summary) if args.json else print_summary(summary)
    return 0
