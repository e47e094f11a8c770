"""`marvel-sumo bench`: engine speed figures (the default), the paper-scale suite and its report.

    marvel-sumo bench [--networks ...] [--policy P] [--episodes N] [--json]  # core speed, as before
    marvel-sumo bench suite -o DIR [--networks ...] [--cases N] [--episodes N] [--workers N]
                            [--quick] [--policies ...] [--sumo] [--report DIR]
    marvel-sumo bench report DIR [--report DIR]      # rewrite the report from the cells on disk
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from marvel_sumo import validate
from marvel_sumo.cli.common import print_json
from marvel_sumo.errors import MarvelError

_WHOLE = validate.option_type(validate.Range(0, integer=True))  # counts that may be 0


def register(sub) -> None:
    parser = sub.add_parser("bench", help="engine speed figures; `bench suite`: the paper's "
                            "comparison and its report")
    parser.add_argument("--networks", nargs="+", default=["SiouxFalls", "Winnipeg"])
    parser.add_argument("--policy", default="let")
    parser.add_argument("--episodes", type=validate.count, default=10_000)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run_core)
    family = parser.add_subparsers(dest="bench_command", metavar="{suite,report}")
    _register_suite(family)
    _register_report(family)


def _register_suite(family) -> None:
    from marvel_sumo.bench.suite import (ALL_POLICIES, OTHER_SIZE, PAPER_NETWORKS, SIZES,
                                        SuiteConfig)
    d = SuiteConfig()
    p = family.add_parser("suite", help="every policy on the paper's networks, resumable; writes "
                          "the cells and the report")
    p.add_argument("-o", "--output", type=Path, required=True,
                   help="the run's folder (cells/, cells.csv; resumes from what is there)")
    p.add_argument("--networks", nargs="+", default=list(PAPER_NETWORKS))
    sizes = "; ".join(f"{n} {z.cases}/{z.scouts}/{z.mirrors}" for n, z in SIZES.items())
    p.add_argument("--cases", type=_WHOLE, default=None, help="team cases per tf on every "
                   f"network (default per network, cases/scouts/mirrors: {sizes}; "
                   f"others {OTHER_SIZE.cases}/{OTHER_SIZE.scouts}/{OTHER_SIZE.mirrors})")
    p.add_argument("--episodes", type=validate.count, default=d.episodes,
                   help=f"episodes per cell (default {d.episodes})")
    p.add_argument("--screened", nargs="*", default=list(d.screened),
                   help=f"policies run on fewer episodes (default {' '.join(d.screened)})")
    p.add_argument("--screen-episodes", type=validate.count, default=d.screen_episodes,
                   help=f"episodes per cell of a screened policy (default {d.screen_episodes})")
    p.add_argument("--scouts", type=_WHOLE, default=None,
                   help="scout missions on every network (default per network)")
    p.add_argument("--mirrors", type=_WHOLE, default=None,
                   help="mirror missions (scouting does not pay) on every network (default per "
                   "network)")
    p.add_argument("--illustrative-episodes", type=_WHOLE, default=d.illustrative_episodes)
    p.add_argument("--policies", nargs="+", default=list(ALL_POLICIES))
    p.add_argument("--tf", type=validate.positive, nargs="+", default=list(d.tfs),
                   help="robot A's budget factors (default 0.95 1.0 1.05)")
    p.add_argument("--workers", type=validate.count, default=1, help="worker processes (default 1)")
    p.add_argument("--seed", type=validate.seed, default=0, help="the seed teams are drawn from")
    p.add_argument("--ablations", default=d.ablations,
                   help="folder of <Network>_<variant>.pt ablation checkpoints")
    p.add_argument("--sumo", action="store_true", help="also run a few cases in SUMO (slow)")
    p.add_argument("--sumo-bundle", type=Path, default=None,
                   help="bundle folder for the SUMO cells (default: the network's own)")
    p.add_argument("--sumo-cases", type=validate.count, default=d.sumo_cases,
                   help=f"tf = 1.0 team cases run in SUMO (default {d.sumo_cases})")
    p.add_argument("--sumo-scouts", type=_WHOLE, default=d.sumo_scouts,
                   help=f"scout missions run in SUMO (default {d.sumo_scouts})")
    p.add_argument("--quick", action="store_true",
                   help="SiouxFalls, 1 case per tf, 20 episodes (a few minutes)")
    p.add_argument("--report", type=Path, default=None,
                   help="folder for results.md and figures/ (default: the run's folder)")
    p.add_argument("--plan", action="store_true",
                   help="print the cells still to run and their projected wall time; run nothing")
    p.add_argument("--timings", type=Path, nargs="*", default=[],
                   help="other suite folders whose cells' timings inform --plan")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    p.set_defaults(func=run_suite)


def _register_report(family) -> None:
    p = family.add_parser("report", help="write results.md, figures and cells.csv from a run")
    p.add_argument("folder", type=Path, help="a `bench suite` folder")
    p.add_argument("--report", type=Path, default=None,
                   help="folder for results.md and figures/ (default: the run's folder)")
    p.set_defaults(func=run_report)


def run_suite(args) -> int:
    from marvel_sumo.bench.report import write_report
    from marvel_sumo.bench.runner import run_cells
    from marvel_sumo.bench.store import CellStore
    from marvel_sumo.bench.suite import SuiteConfig, prepare_sumo, suite_cells
    if args.workers < 1 or args.episodes < 1 or (args.cases or 0) < 0:
        raise MarvelError("--workers and --episodes must be at least 1, --cases at least 0")
    from marvel_sumo.policies.base import available
    unknown = sorted(set(args.policies) - set(available()))
    if unknown:
        raise MarvelError(f"unknown policies {', '.join(unknown)}; available: "
                          f"{', '.join(sorted(available()))}")
    if args.sumo_bundle is not None:
        from marvel_sumo.sumo.bundle import Bundle
        Bundle.load(args.sumo_bundle)  # one clear error for a folder that is not a bundle
    chosen = dict(policies=tuple(args.policies), ablations=args.ablations, sumo=args.sumo,
                  sumo_bundle=None if args.sumo_bundle is None else str(args.sumo_bundle),
                  seed=args.seed, tfs=tuple(args.tf), screened=tuple(args.screened))
    if args.quick:
        config = SuiteConfig.quick(**chosen)
    else:
        config = SuiteConfig(networks=tuple(args.networks), cases=args.cases,
                             episodes=args.episodes, scouts=args.scouts, mirrors=args.mirrors,
                             screen_episodes=args.screen_episodes,
                             illustrative_episodes=args.illustrative_episodes,
                             sumo_cases=args.sumo_cases, sumo_scouts=args.sumo_scouts,
                             **chosen)
    from marvel_sumo.network import resolve_network
    for network in config.networks:  # one clear error for one that is not there, before --plan
        resolve_network(network)
    cells = suite_cells(config)
    store = CellStore(args.output)
    if args.plan:
        return _plan(cells, store, args)
    store.add_run(config.as_dict(), [c.key for c in cells])
    started = time.perf_counter()
    prepare_sumo(cells)  # `kill` is Ctrl-C (`children.handle_sigterm`): finished cells stay
    outcome = run_cells(cells, store, args.workers, progress=args.progress)
    store.finish_run(outcome.computed, time.perf_counter() - started)
    print(f"{outcome.computed} cells computed, {outcome.skipped} already on disk, in "
          f"{args.output}")
    path = write_report(store, args.report or args.output)
    print(f"report: {path}")
    return 0


def _plan(cells, store, args) -> int:
    from collections import Counter

    from marvel_sumo.bench.runner import projected_seconds
    from marvel_sumo.bench.store import CellStore
    done = store.done()
    pending = [c for c in cells if c.key not in done]
    records = store.records() + [r for folder in args.timings for r in CellStore(folder).records()]
    projected, matched = projected_seconds(pending, records)
    seconds = sum(projected.values())
    counts = Counter((c.case.network, c.case.kind) for c in pending)
    for (network, kind), n in sorted(counts.items()):
        print(f"{network:<24}{kind:<14}{n:>6} cells to run")
    print("largest shares of the projected time:")
    for (network, policy), s in sorted(projected.items(), key=lambda kv: -kv[1])[:10]:
        print(f"  {network:<24}{policy:<22}{s / 3600:8.2f} cell-hours")
    print(f"{len(pending)} of {len(cells)} cells to run ({matched} with measured timings); "
          f"projected {seconds / 3600:.2f} cell-hours, about {seconds / args.workers / 60:.0f} "
          f"min with {args.workers} worker(s)")
    return 0


def run_report(args) -> int:
    from marvel_sumo.bench.report import write_report
    from marvel_sumo.bench.store import CellStore
    if not (args.folder / "cells").is_dir():
        raise MarvelError(f"{args.folder}: not a `bench suite` folder (no cells/)")
    print(f"report: {write_report(CellStore(args.folder), args.report or args.folder)}")
    return 0


def run_core(args) -> int:
    from marvel_sumo.bench.core import core_benchmark
    # One core, as the targets are stated (numpy's BLAS threads are not used by the engine).
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    rows = core_benchmark(tuple(args.networks), args.policy, args.episodes, progress=True)
    if args.json:
        print_json({"benchmark": "core", "rows": rows})
        return 0
    print(f"{'network':<14}{'policy':<10}{'episodes':>9}{'wall s':>9}{'ep/s':>8}{'team SOTA':>11}"
          f"{'peak MiB 1/10':>15}{'peak MiB all':>14}")
    for r in rows:
        print(f"{r['network']:<14}{r['policy']:<10}{r['episodes']:>9}{r['wall_s']:>9.2f}"
              f"{r['episodes_per_s']:>8}{r['team_sota']:>11.4f}{r['peak_mib_small']:>15.2f}"
              f"{r['peak_mib_large']:>14.2f}")
    return 0
