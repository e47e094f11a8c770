"""Options and output shared by several commands."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from marvel_sumo.errors import MarvelError
from marvel_sumo.policies.base import PolicySpec, available
from marvel_sumo.validate import count, seed


def add_policy_options(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    names = ", ".join(sorted(available()))
    parser.add_argument("--policy", default=default, required=default is None,
                        help=f"policy name ({names})")
    parser.add_argument("--set", dest="options", action="append", default=[], metavar="KEY=VALUE",
                        help="a policy option, e.g. --set tau=0.6 (repeatable)")
    parser.add_argument("--checkpoint", type=Path, default=None,
                        help="a trained policy file (for learned policies)")
    parser.add_argument("--allow-other-network", action="store_true",
                        help="run a checkpoint trained on another network")


def policy_spec(args: argparse.Namespace) -> PolicySpec:
    options: dict[str, object] = {}
    for item in args.options:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise MarvelError(f"--set expects KEY=VALUE, got {item!r}")
        options[key.strip()] = value.strip()
    if args.checkpoint is not None:
        options["checkpoint"] = str(args.checkpoint)
    if args.allow_other_network:
        options["allow_other_network"] = True
    return PolicySpec(args.policy, options)


def add_run_options(parser: argparse.ArgumentParser, episodes: int) -> None:
    parser.add_argument("--episodes", type=count, default=episodes,
                        help=f"number of episodes (default {episodes})")
    parser.add_argument("--seed", type=seed, default=0, help="evaluation seed (default 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


#: What the figures mean, printed under every table (DESIGN §1).
LEGEND = ("  team SOTA = J = sum of weight x P(robot on time): the team's stochastic on-time "
          "arrival score;\n  all on time = share of episodes where every robot met its budget. "
          "Budgets and times are in\n  the network's free-flow time unit (minutes for most TNTP "
          "networks, 0.01 h for SiouxFalls;\n  'marvel-sumo convert' prints the unit it assumes).")


def print_json(document: dict) -> None:
    json.dump(document, sys.stdout, indent=None)
    sys.stdout.write("\n")


def print_summary(summary: dict) -> None:
    """The evaluation summary as a readable table."""
    low, high = summary["team_sota_ci95"]
    options = ", ".join(f"{k}={v}" for k, v in summary.get("options", {}).items())
    print(f"{summary['policy']}{f' ({options})' if options else ''} on {summary['scenario']} "
          f"({summary['engine']} engine, {summary['episodes']} episodes, seed {summary['seed']}, "
          f"{summary['wall_s']:.1f} s)")
    print(f"  team SOTA   {summary['team_sota']:.4f}  (95% CI {low:.4f} - {high:.4f})")
    print(f"  all on time {summary['all_on_time']:.4f}")
    print(f"  {'robot':<6}{'od':>14}{'budget':>9}{'weight':>8}{'sota':>8}{'mean time':>11}"
          "  most frequent path")
    for r in summary["robots"]:
        od = f"{r['origin']}->{r['destination']}"
        mean = "-" if r["mean_travel_time"] is None else f"{r['mean_travel_time']:.3f}"
        top = r["top_paths"][0] if r["top_paths"] else None
        path = f"{'-'.join(map(str, top['path']))} ({top['share']:.0%})" if top else "-"
        print(f"  {r['id']:<6}{od:>14}{r['budget']:>9.3f}{r['weight']:>8.2f}{r['sota']:>8.4f}"
              f"{mean:>11}  {path}")
    print(LEGEND)
