"""`marvel-sumo scenario NETWORK -o FILE [--kind KIND] [--robots K] [--tf TF] [--seed S]`.

``--kind random`` (the default) writes the paper's random team; ``scout`` a mission where a
low-priority robot can reveal an uncertain edge on the high-priority robot's route in time,
``mirror`` one where it should not, ``mixed`` one of the three as training draws them
(`marvel_sumo.scenario.missions` states the rule).
"""

from __future__ import annotations

from pathlib import Path

from marvel_sumo import validate
from marvel_sumo.errors import MarvelError
from marvel_sumo.network import open_network, resolve_network
from marvel_sumo.cli.common import print_json
from marvel_sumo.scenario import save_scenario, team_scenario
from marvel_sumo.scenario.files import scenario_document
from marvel_sumo.scenario.missions import KINDS


def register(sub) -> None:
    parser = sub.add_parser("scenario", help="write a team mission on a network")
    parser.add_argument("network", help="a folder, a *_net.tntp file, or a network name")
    parser.add_argument("--kind", choices=KINDS, default="random",
                        help="random team (default), scout or mirror mission, or mixed")
    parser.add_argument("-o", "--output", type=Path, required=True, help="scenario file (TOML)")
    parser.add_argument("--robots", type=validate.count, default=2, help="team size (default 2)")
    parser.add_argument("--tf", type=validate.positive, default=1.0,
                        help="budget factor of the high-priority robot (default 1.0; scout and "
                             "mirror missions draw their own)")
    parser.add_argument("--fraction", type=validate.probability, default=0.1,
                        help="fraction of edges that are uncertain (default 0.1)")
    parser.add_argument("--seed", type=validate.seed, default=0,
                        help="seed of the team and cost model")
    parser.add_argument("--calibration", type=Path, default=None,
                        help="a calibration file (marvel-sumo calibrate): costs from it, budgets "
                             "recomputed on them (same tf)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args) -> int:
    validate.check_output(args.output, "--output")
    if args.robots < 1:
        raise MarvelError("--robots must be at least 1")
    from marvel_sumo.scenario.missions import mission_and_situation

    situation = None
    try:
        network = open_network(args.network)
        if args.kind == "random":
            scenario = team_scenario(network, args.robots, args.tf, args.seed,
                                     fraction=args.fraction)
        else:
            base = team_scenario(network, 1, 1.0, args.seed, fraction=args.fraction)
            scenario, situation = mission_and_situation(base.with_robots(()), args.kind,
                                                        args.seed, robots=args.robots,
                                                        tf=(args.tf,))
    except ValueError as exc:
        raise MarvelError(str(exc)) from None
    if args.calibration:
        from marvel_sumo.sumo.rebudget import calibrated_scenario
        scenario = calibrated_scenario(scenario, args.calibration, name=scenario.name)
    spec = args.network
    if Path(spec).exists():
        spec = str(Path(resolve_network(spec)).resolve())
    save_scenario(scenario, args.output, network=spec)
    if args.json:
        extra = {} if situation is None else {"situation": {
            "edge": scenario.network.edge_label(situation.edge), "p": situation.p,
            "branch": int(scenario.network.node_ids[situation.branch]),
            "team_gain": situation.team_gain}}
        print_json({"output": str(args.output), **scenario_document(scenario, spec), **extra})
        return 0
    for i in range(len(scenario.robots)):
        print(scenario.describe_robot(i))
    if situation is not None:
        net = scenario.network
        print(f"situation: edge {net.edge_label(situation.edge)} (p = {situation.p:.2f}) on "
              f"{scenario.robots[0].id}'s route, branch node {net.node_ids[situation.branch]}; "
              f"predicted team gain of scouting {situation.team_gain:+.3f}")
    print(f"wrote {args.output}")
    return 0
