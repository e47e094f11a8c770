"""`marvel-sumo convert | simulate | calibrate`: TNTP networks in SUMO (DESIGN §3).

``convert NETWORK -o DIR [--demand-scale F] [--seed S]`` writes a SUMO bundle;
``simulate SCENARIO [--policy NAME] [--episodes N] [--seed S] [--workers W] [--json] [--keep DIR]
[--backend process|ray] [--ray-address ADDR]``
evaluates a policy in SUMO, with the same output as ``evaluate`` (``"engine": "sumo"``);
``calibrate BUNDLE [--seeds N] [-o FILE]`` measures each link's travel time in SUMO.
"""

from __future__ import annotations

import time
from pathlib import Path

from marvel_sumo.cli.backend import add_backend_options, backend_from
from marvel_sumo.cli.common import (add_policy_options, add_run_options, policy_spec, print_json,
                                    print_summary)
from marvel_sumo import validate
from marvel_sumo.errors import MarvelError
from marvel_sumo.network import open_network


def register(sub) -> None:
    convert = sub.add_parser("convert", help="write a SUMO bundle (net, demand, map) of a network")
    convert.add_argument("network", help="a folder, a *_net.tntp file, or a network name")
    convert.add_argument("-o", "--output", type=Path, required=True, help="bundle folder")
    convert.add_argument("--demand-scale", type=validate.non_negative, default=None,
                         help="share of the trip table simulated (default: the units table's)")
    convert.add_argument("--seed", type=validate.seed, default=0,
                         help="seed of od2trips and the layout")
    convert.add_argument("--json", action="store_true", help="print the bundle's map as JSON")
    convert.add_argument("--force", action="store_true",
                         help="replace an existing bundle (its calibration.json is lost)")
    convert.set_defaults(func=_convert)

    simulate = sub.add_parser("simulate", help="Monte Carlo evaluation in SUMO (libsumo)")
    simulate.add_argument("scenario", help="a scenario file (TOML)")
    add_policy_options(simulate, default="let")
    add_run_options(simulate, episodes=20)
    add_backend_options(simulate)
    simulate.add_argument("--keep", type=Path, default=None,
                          help="keep SUMO's outputs (tripinfo, edge data) in this folder")
    simulate.add_argument("--bundle", type=Path, default=None,
                          help="a bundle folder (default: converted on demand and cached)")
    simulate.add_argument("--demand-scale", type=validate.non_negative, default=None,
                          help="share of the trip table when the bundle is converted on demand")
    simulate.add_argument("--no-background", action="store_true", help="robots only")
    simulate.add_argument("--speed-dev", type=validate.non_negative, default=0.1,
                          help="standard deviation of the robots' speed factor (default 0.1)")
    simulate.set_defaults(func=_simulate)

    calibrate = sub.add_parser("calibrate",
                               help="measure each link's travel-time mean and std in SUMO")
    calibrate.add_argument("bundle", type=Path, help="a bundle folder (marvel-sumo convert)")
    calibrate.add_argument("--seeds", type=validate.count, default=3, help="SUMO runs (default 3)")
    calibrate.add_argument("-o", "--output", type=Path, default=None,
                           help="calibration file (default BUNDLE/calibration.json)")
    calibrate.add_argument("--min-samples", type=validate.count, default=5,
                           help="traversals needed to trust a link's figures (default 5)")
    calibrate.add_argument("--workers", type=validate.count, default=1, help="parallel SUMO runs")
    calibrate.set_defaults(func=_calibrate)


def _convert(args) -> int:
    from marvel_sumo.sumo import convert_network
    started = time.perf_counter()
    validate.check_output(args.output, "--output", kind="folder")
    if args.output.is_dir() and any(args.output.iterdir()) and not args.force:
        raise MarvelError(f"--output {args.output}: a bundle (or other files) is already there; "
                          "give --force to replace it (its calibration.json is lost)")
    network = open_network(args.network)
    bundle = convert_network(network, args.output, args.demand_scale, args.seed)
    demand = bundle.document["demand"]
    if args.json:
        document = {k: v for k, v in bundle.document.items() if k != "edges"}
        print_json({"output": str(args.output), "wall_s": round(time.perf_counter() - started, 3),
                    **document})
        return 0
    print(f"{network.name}: {network.num_edges} links, {network.num_nodes} nodes -> "
          f"{bundle.file('net')}")
    print(f"  units: {bundle.units.note}")
    print(f"  layout: {bundle.document['layout']}")
    print(f"  background: {demand['trips']} trips (scale {demand['scale']:g})")
    print(f"  wrote {args.output} in {time.perf_counter() - started:.1f} s")
    return 0


def _simulate(args) -> int:
    from marvel_sumo.engine.sumo import SumoEngine
    from marvel_sumo.evaluate import evaluate
    from marvel_sumo.scenario import load_scenario
    if args.workers < 1 or args.episodes < 1:
        raise MarvelError("--workers and --episodes must be at least 1")
    if args.keep is not None:
        validate.check_output(args.keep, "--keep", kind="folder")
    scenario = load_scenario(args.scenario)
    policy_spec(args).validate()
    engine = SumoEngine(bundle=str(args.bundle) if args.bundle else None,
                        demand_scale=args.demand_scale, background=not args.no_background,
                        robot_speed_dev=args.speed_dev,
                        keep=str(args.keep) if args.keep else None)
    summary = evaluate(scenario, policy_spec(args), args.episodes, args.seed, engine=engine,
                       progress=not args.json, backend=backend_from(args))
    print_json(summary) if args.json else print_summary(summary)
    return 0


def _calibrate(args) -> int:
    from marvel_sumo.sumo import Bundle
    from marvel_sumo.sumo.calibrate import calibrate, write_calibration
    if args.seeds < 1:
        raise MarvelError("--seeds must be at least 1")
    bundle = Bundle.load(args.bundle)
    validate.check_output(args.output or bundle.directory / "calibration.json", "--output")
    document = calibrate(bundle, args.seeds, min_samples=args.min_samples,
                         workers=args.workers, progress=True)
    path = write_calibration(document, args.output or bundle.directory / "calibration.json")
    print(f"calibrated {len(document['edges'])} links of {bundle.name} over {args.seeds} SUMO "
          f"runs; {document['too_few']} had too few observations")
    print(f"  assumed for those: {document['assumption']}")
    print(f"  wrote {path} (use it with [cost] mean = \"calibrated\", calibration = "
          f"\"{path.name}\")")
    return 0
