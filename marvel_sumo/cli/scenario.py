"""`marvel-sumo scenario NETWORK -o FILE [--robots K] [--tf TF] [--seed S]`."""

from __future__ import annotations

from pathlib import Path

from marvel_sumo import validate
from marvel_sumo.errors import MarvelError
from marvel_sumo.network import open_network, resolve_network
from marvel_sumo.cli.common import print_json
from marvel_sumo.scenario import save_scenario, team_scenario
from marvel_sumo.scenario.files import scenario_document


def register(sub) -> None:
    parser = sub.add_parser("scenario", help="write a random team mission on a network")
    parser.add_argument("network", help="a folder, a *_net.tntp file, or a network name")
    parser.add_argument("-o", "--output", type=Path, required=True, help="scenario file (TOML)")
    parser.add_argument("--robots", type=validate.count, default=2, help="team size (default 2)")
    parser.add_argument("--tf", type=validate.positive, default=1.0,
                        help="budget factor of the high-priority robot (default 1.0)")
    parser.add_argument("--fraction", type=validate.probability, default=0.1,
                        help="fraction of edges that are uncertain (default 0.1)")
    parser.add_argument("--seed", type=validate.seed, default=0,
                        help="seed of the team and cost model")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args) -> int:
    validate.check_output(args.output, "--output")
    if args.robots < 1:
        raise MarvelError("--robots must be at least 1")
    try:
        scenario = team_scenario(open_network(args.network), args.robots, args.tf, args.seed,
                                 fraction=args.fraction)
    except ValueError as exc:
        raise MarvelError(str(exc)) from None
    spec = args.network
    if Path(spec).exists():
        spec = str(Path(resolve_network(spec)).resolve())
    save_scenario(scenario, args.output, network=spec)
    if args.json:
        print_json({"output": str(args.output), **scenario_document(scenario, spec)})
        return 0
    for i in range(len(scenario.robots)):
        print(scenario.describe_robot(i))
    print(f"wrote {args.output}")
    return 0
