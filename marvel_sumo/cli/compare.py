"""`marvel-sumo compare SCENARIO --policies A B ... [--plot FILE]`: several policies, same seeds."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from marvel_sumo import validate
from marvel_sumo.atomic import write_text
from marvel_sumo.cli.common import LEGEND, add_run_options, print_json
from marvel_sumo.evaluate import evaluate
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.report import comparison_table, plot_comparison
from marvel_sumo.scenario import load_scenario


def register(sub) -> None:
    parser = sub.add_parser("compare", help="evaluate several policies on the same episodes")
    parser.add_argument("scenario", help="a scenario file (TOML)")
    parser.add_argument("--policies", nargs="+", default=["let", "pi_tau", "reliable", "oracle"])
    add_run_options(parser, episodes=2000)
    parser.add_argument("--plot", type=Path, default=None, help="write a bar chart (png, svg, pdf)")
    parser.add_argument("--output", type=Path, default=None, help="write the summaries as JSON")
    parser.set_defaults(func=run)


def run(args) -> int:
    # Everything that can be checked is checked before the first episode runs.
    if args.plot is not None:
        validate.check_output(args.plot, "--plot", formats=validate.plot_formats())
    if args.output is not None:
        validate.check_output(args.output, "--output")
    specs = [PolicySpec(name) for name in args.policies]
    for spec in specs:
        spec.validate()
    scenario = load_scenario(args.scenario)
    summaries = [evaluate(scenario, spec, args.episodes, args.seed, progress=not args.json)
                 for spec in specs]
    notes = sys.stderr if args.json else sys.stdout  # keep stdout one JSON object
    if args.json:
        print_json({"comparison": summaries})
    else:
        print(comparison_table(summaries))
        print(LEGEND)
    if args.output is not None:
        write_text(args.output, json.dumps({"comparison": summaries}, indent=1))
        print(f"wrote {args.output}", file=notes)
    if args.plot is not None:
        plot_comparison(summaries, args.plot)
        print(f"wrote {args.plot}", file=notes)
    return 0
