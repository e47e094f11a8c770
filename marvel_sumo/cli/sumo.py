"""`marvel-sumo convert | simulate | calibrate`: TNTP networks in SUMO (DESIGN §3).

``convert NETWORK -o DIR [--demand-scale F] [--seed S] [--lane-capacity C] [--no-signals]
[--assignment auto|flow|none] [--match-times free-flow|equilibrium|none] [--match-free-flow]
[--teleport S] [--validate]`` writes a bundle;
``simulate SCENARIO [--policy NAME] [--episodes N] [--seed S] [--workers W] [--json] [--keep DIR]
[--fcd DIR] [--gui] [--allow-mismatch] [--backend process|ray]`` evaluates a policy in SUMO, with the output of
``evaluate`` (``"engine": "sumo"``) plus a ``traffic`` block;
``calibrate BUNDLE [--scenario FILE] [--episodes N] [-o FILE]`` measures each link in SUMO.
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
    from marvel_sumo.sumo.convert import TELEPORT_S, TIME_TARGETS, VEH_PER_LANE_HOUR
    convert = sub.add_parser("convert", help="write a SUMO bundle (net, demand, map) of a network")
    convert.add_argument("network", help="a folder, a *_net.tntp file, or a network name")
    convert.add_argument("-o", "--output", type=Path, required=True, help="bundle folder")
    convert.add_argument("--demand-scale", type=validate.non_negative, default=None,
                         help="share s of the trip table and of the capacities simulated "
                              "(default: the units table's)")
    convert.add_argument("--seed", type=validate.seed, default=0,
                         help="seed of the layout, od2trips and the assignment")
    convert.add_argument("--lane-capacity", type=validate.positive, default=VEH_PER_LANE_HOUR,
                         help="veh/h per lane: lanes = max(1, round(capacity x s / this)) "
                              f"(default {VEH_PER_LANE_HOUR:g})")
    convert.add_argument("--no-signals", action="store_true",
                         help="no traffic lights (default: netconvert --tls.guess)")
    convert.add_argument("--assignment", choices=("auto", "flow", "none"), default="auto",
                         help="flow: routeSampler to the _flow.tntp equilibrium; none: unrouted "
                              "trips; auto: flow where the network has a flow file")
    convert.add_argument("--match-times", choices=TIME_TARGETS, default="none",
                         help="set speeds so SUMO's uncongested robot-type link times (junctions "
                              "included) equal the free-flow times or the _flow.tntp "
                              "equilibrium costs (then the congestion delay lives in the speed "
                              "limits, not in queues); default none: length / free-flow time")
    convert.add_argument("--match-free-flow", dest="match_times", action="store_const",
                         const="free-flow", help="the same as --match-times free-flow")
    convert.add_argument("--teleport", type=validate.positive, default=TELEPORT_S,
                         help=f"SUMO's time-to-teleport in s (default {TELEPORT_S:g}; counted)")
    convert.add_argument("--validate", action="store_true",
                         help="compare SUMO's link volumes and times with the equilibrium "
                              "(GEH, time ratio) and write validation.csv")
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
    simulate.add_argument("--fcd", type=Path, default=None,
                          help="write the robots' FCD and vehroutes per episode to this folder")
    simulate.add_argument("--gui", action="store_true",
                          help="watch in sumo-gui (through TraCI; one episode; needs a display)")
    simulate.add_argument("--bundle", type=Path, default=None,
                          help="a bundle folder (default: shipped with the network, or "
                               "converted on demand and cached)")
    simulate.add_argument("--demand-scale", type=validate.non_negative, default=None,
                          help="share of the trip table when the bundle is converted on demand")
    simulate.add_argument("--no-background", action="store_true", help="robots only")
    simulate.add_argument("--speed-dev", type=validate.non_negative, default=0.1,
                          help="standard deviation of the robots' per-edge speed factor "
                               "(default 0.1)")
    simulate.add_argument("--lookahead", type=validate.positive, default=150.0,
                          help="least decision distance before a junction in m (default 150)")
    simulate.add_argument("--warmup", type=validate.non_negative, default=900.0,
                          help="seconds of background traffic in the warm state (default 900)")
    simulate.add_argument("--allow-mismatch", action="store_true",
                          help="run even if the scenario's cost model does not describe the "
                               "bundle's traffic")
    simulate.set_defaults(func=_simulate)

    calibrate = sub.add_parser("calibrate",
                               help="measure each link's travel-time mean and std in SUMO")
    calibrate.add_argument("bundle", type=Path, help="a bundle folder (marvel-sumo convert)")
    calibrate.add_argument("--scenario", default=None,
                           help="the team and uncertain edges the probes drive with (default: "
                                "3 random robots, 10 %% uncertain edges)")
    calibrate.add_argument("--episodes", type=validate.count, default=20,
                           help="probe episodes (default 20)")
    calibrate.add_argument("--seed", type=validate.seed, default=0, help="first episode seed")
    calibrate.add_argument("-o", "--output", type=Path, default=None,
                           help="calibration file (default BUNDLE/calibration.json)")
    calibrate.add_argument("--min-samples", type=validate.count, default=5,
                           help="traversals needed to trust a link's figures (default 5)")
    calibrate.set_defaults(func=_calibrate)


def _convert(args) -> int:
    from marvel_sumo.sumo import convert_network
    from marvel_sumo.sumo.convert import ConvertOptions
    started = time.perf_counter()
    validate.check_output(args.output, "--output", kind="folder")
    if args.output.is_dir() and any(args.output.iterdir()) and not args.force:
        raise MarvelError(f"--output {args.output}: a bundle (or other files) is already there; "
                          "give --force to replace it (its calibration.json is lost)")
    network = open_network(args.network)
    options = ConvertOptions(lane_capacity=args.lane_capacity, signals=not args.no_signals,
                             assignment=args.assignment, match_times=args.match_times,
                             teleport_s=args.teleport, validate=args.validate)
    bundle = convert_network(network, args.output, args.demand_scale, args.seed,
                             options=options)
    document = bundle.document
    demand = document["demand"]
    if args.json:
        shown = {k: v for k, v in document.items() if k != "edges"}
        print_json({"output": str(args.output), "wall_s": round(time.perf_counter() - started, 3),
                    **shown})
        return 0
    print(f"{network.name}: {network.num_edges} links, {network.num_nodes} nodes -> "
          f"{bundle.file('net')}")
    print(f"  units: {bundle.units.note}")
    print(f"  layout: {document['layout']}")
    print(f"  lanes: {document['lanes_rule']}; {document['signals']} traffic lights")
    print(f"  background: {demand['trips']} trips (scale {demand['scale']:g}); assignment: "
          f"{demand.get('assignment', {}).get('method', 'none')}")
    if bundle.time_match:
        match = bundle.time_match
        print(f"  {match['target']} match: median |error| {match['median_abs_error']:.4f}, "
              f"max {match['max_abs_error']:.4f}, {match['capped_links']} links capped, "
              f"{match.get('floored_links', 0)} floored")
        if match.get("note"):
            print(f"    ({match['note']})")
    if document.get("validation"):
        print(validation_text(document["validation"]))
    print(f"  wrote {args.output} in {time.perf_counter() - started:.1f} s")
    return 0


def validation_text(v: dict) -> str:
    """The validation summary as ``convert --validate`` prints it."""
    mark = {True: "meets", False: "misses"}
    return (f"  validation (SUMO {v['window_s'][0]:g}-{v['window_s'][1]:g} s vs _flow.tntp):\n"
            f"    GEH < 5 on {100 * v['geh_below_5']:.1f} % of {v['links']} links "
            f"({mark[v['volumes_pass']]} the {100 * v['targets']['geh_below_5']:.0f} % target)\n"
            f"    median |SUMO time / equilibrium cost - 1| = {v['median_abs_time_error']} "
            f"(median ratio {v['median_time_ratio']}; {mark[v['times_pass']]} the "
            f"{v['targets']['median_abs_time_error']:g} target)\n"
            f"    teleports {v['teleports']}, inserted {v['inserted']} of {v['loaded']}, "
            f"mean time loss {v['mean_time_loss_s']} s; per link: {v['table']}"
            + (f"\n    link speeds: {v['link_speeds']}" if v.get("link_speeds") else ""))


def _simulate(args) -> int:
    from marvel_sumo.engine.sumo import SumoEngine, traffic_summary
    from marvel_sumo.evaluate import evaluate
    from marvel_sumo.scenario import load_scenario
    from marvel_sumo.sumo.consistency import cost_model_mismatch
    if args.workers < 1 or args.episodes < 1:
        raise MarvelError("--workers and --episodes must be at least 1")
    if args.keep is not None:
        validate.check_output(args.keep, "--keep", kind="folder")
    if args.gui and args.episodes != 1:
        raise MarvelError("--gui shows one episode: use --episodes 1")
    scenario = load_scenario(args.scenario)
    policy_spec(args).validate()
    engine = SumoEngine(bundle=str(args.bundle) if args.bundle else None,
                        demand_scale=args.demand_scale, background=not args.no_background,
                        robot_speed_dev=args.speed_dev, lookahead_m=args.lookahead,
                        warmup_s=args.warmup,
                        keep=str(args.keep) if args.keep else None,
                        fcd=str(args.fcd) if args.fcd else None, gui=args.gui)
    bundle = engine.resolve_bundle(scenario)
    mismatch = cost_model_mismatch(scenario, bundle)
    if mismatch and not args.allow_mismatch:
        raise MarvelError(f"{args.scenario}: {mismatch} (or pass --allow-mismatch)")
    traffic = []  # each episode's traffic figures, in seed order
    summary = evaluate(scenario, policy_spec(args), args.episodes, args.seed, engine=engine,
                       progress=not args.json, backend=backend_from(args),
                       observe=lambda result: traffic.append(result.traffic))
    summary["bundle"] = {"path": str(bundle.directory), "identity": bundle.identity,
                         "cost_model_mismatch": mismatch}
    summary["traffic"] = traffic_summary(traffic)
    if args.json:
        print_json(summary)
    else:
        print_summary(summary)
        t = summary["traffic"]
        print(f"  traffic: {t['teleports']} teleports, {t['dropped_unroutable']} background "
              f"trips dropped (no route around closures), {t['rerouted_around_closures']} "
              f"rerouted; robot time loss {t['robot_time_loss_s']['mean']:.1f} s mean")
        if mismatch:
            print(f"  warning: {mismatch}")
    return 0


def _calibrate(args) -> int:
    import numpy as np

    from marvel_sumo.scenario import CostModel, load_scenario, team_scenario
    from marvel_sumo.sumo import Bundle
    from marvel_sumo.sumo.calibrate import calibrate, write_calibration
    if args.episodes < 1:
        raise MarvelError("--episodes must be at least 1")
    bundle = Bundle.load(args.bundle)
    if args.scenario:
        scenario = load_scenario(args.scenario)
    else:
        source = bundle.document["sources"].get("net")
        network = open_network(source if source and Path(source).exists() else bundle.name)
        scenario = team_scenario(network, 3, 1.2, args.seed, cost=CostModel(mean="free_flow"),
                                 rng=np.random.default_rng(args.seed),
                                 name=f"{network.name}_calibration")
    validate.check_output(args.output or bundle.directory / "calibration.json", "--output")
    document = calibrate(bundle, scenario, args.episodes, args.seed, args.min_samples)
    path = write_calibration(document, args.output or bundle.directory / "calibration.json")
    print(f"calibrated {len(document['edges'])} links of {bundle.name} over {args.episodes} "
          f"probe episodes: {len(document['measured'])} measured, {document['too_few']} had too "
          "few observations")
    if document["assumed"]:
        print(f"  assumed ({', '.join(document['assumed'][:8])}"
              f"{', ...' if len(document['assumed']) > 8 else ''}): {document['assumption']}")
    print(f"  wrote {path} (use it with [cost] mean = \"calibrated\", calibration = "
          f"\"{path.name}\")")
    return 0
