"""MARVEL benchmarks: decision latency, illustrative comparison, SiouxFalls held-out teams.

    python tools/bench_marvel.py latency [--networks SiouxFalls Winnipeg] [--episodes 20]
    python tools/bench_marvel.py illustrative [--episodes 2000] [--policies ...] [--checkpoint F]
                                              [--plot FILE.png]
    python tools/bench_marvel.py heldout [--network SiouxFalls] [--kind random|scout|mirror]
                                         [--teams 20] [--episodes 100] [--checkpoint FILE]
                                         [--cache DIR] [--workers W]
    python tools/bench_marvel.py ablations [--train-episodes 3000] [--out DIR]   # Table I

``heldout`` measures generalisation: missions (random teams per budget factor, or scout / mirror
missions, `marvel_sumo.scenario.missions`) whose every OD pair is in the held-out split and whose
seeds come from a stream training never draws from; for scout and mirror missions it also prints
how often the scout passes the tail of the edge it could reveal (the detour share).

Every comparison uses common random numbers (the same episode seeds for every policy) and prints
team SOTA with its 95 % interval and the paired difference MARVEL − policy with its interval.
Latency is per `decide` call (wall time, and the deciding thread's CPU time, which a busy shared
machine does not inflate) on one core (torch and BLAS threads = 1), embedding updates
included; decisions with a single choice are reported separately (they skip the network).
Needs MARVEL_NETWORKS for the TNTP networks.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from marvel_sumo.backends.process_pool import ProcessPool  # noqa: E402
from marvel_sumo.engine import GraphEngine  # noqa: E402
from marvel_sumo.engine.world import World  # noqa: E402
from marvel_sumo.bench.plots import share_by_time  # noqa: E402
from marvel_sumo.evaluate import episode_seeds, mean_interval, run_episodes  # noqa: E402
from marvel_sumo.scenario.missions import mission_and_situation  # noqa: E402
from marvel_sumo.scenario.split import HELD_OUT  # noqa: E402
from marvel_sumo.network import open_network  # noqa: E402
from marvel_sumo.policies.base import CLAIRVOYANT, PolicySpec, available  # noqa: E402
from marvel_sumo.scenario import Scenario, load_scenario, random_team  # noqa: E402

BASELINES = ("let", "reliable", "hop", "expert", "dot", "rollout", "dot-rollout")
_HELDOUT_STREAM = 4242
#: with B first, the exact team policy (team-dp) detours while A reaches node 10 by about this
_EARLY_AT_10 = 1.04


class _Timed:
    """Wraps a policy and records the wall time of every decision."""

    def __init__(self, policy) -> None:
        self.policy, self.name = policy, policy.name
        self.single: list[float] = []
        self.multi: list[float] = []
        self.cpu: list[float] = []  # CPU time of the deciding thread (robust to a busy machine)

    def reset(self, scenario, seed) -> None:
        self.policy.reset(scenario, seed)

    def decide(self, obs) -> int:
        start, cpu = time.perf_counter(), time.thread_time()
        edge = self.policy.decide(obs)
        (self.multi if len(obs.choices) > 1 else self.single).append(time.perf_counter() - start)
        self.cpu.append(time.thread_time() - cpu)
        return edge


def _ms(values: list[float]) -> str:
    if not values:
        return "-"
    v = np.array(values) * 1e3
    return (f"median {np.median(v):.2f} ms, p95 {np.percentile(v, 95):.2f} ms, "
            f"p99 {np.percentile(v, 99):.1f} ms, mean {v.mean():.2f} ms, max {v.max():.0f} ms "
            f"(n={len(v)})")


def latency(args) -> None:
    torch.set_num_threads(1)
    for name in args.networks:
        network = open_network(name)
        base = Scenario(name=name, network=network, robots=())
        checkpoint = args.checkpoint or f"policy/{name}.pt"
        if not Path(checkpoint).is_file():
            checkpoint = "policy/SiouxFalls.pt"
        print(f"{name}: policy {checkpoint}")
        timed = _Timed(PolicySpec("marvel", {"checkpoint": checkpoint,
                                             "allow_other_network": True}).build())
        engine = GraphEngine()
        started = time.perf_counter()
        for k in range(args.episodes):
            team = random_team(base, 2, 1.0, np.random.default_rng([args.seed, k]))
            engine.run_episode(base.with_robots(team), timed, k)
        everything = timed.single + timed.multi
        print(f"{name}: {args.episodes} episodes in {time.perf_counter() - started:.1f} s")
        print(f"  all decisions        {_ms(everything)}")
        print(f"  >= 2 choices         {_ms(timed.multi)}")
        print(f"  CPU time, all        {_ms(timed.cpu)}")
        print(f"  embedding refits     {timed.policy._embedding.misses} (one per new team "
              "destinations or newly closed edge set)")


def spec_of(text: str) -> PolicySpec:
    """``name`` or ``name:key=value:...`` (e.g. ``rollout:samples=12:scouts=1``)."""
    name, *options = text.split(":")
    return PolicySpec(name, dict(option.split("=", 1) for option in options))


#: per job, (robot, node) whose passage is counted (the detour share), or None
Passes = list[tuple[int, int]] | None


def _outcomes(jobs: list[tuple[Scenario, list[int]]], spec: PolicySpec, passes: Passes,
              backend=None) -> tuple[np.ndarray, np.ndarray | None]:
    """Team scores over all jobs' episodes and, with ``passes``, whether each episode's robot
    passed its node — from one run of the episodes (on ``backend``'s workers, when given: the
    same results)."""
    scores, passed = [], []
    for j, (scenario, seeds) in enumerate(jobs):
        for r in run_episodes(scenario, spec, seeds, backend=backend):
            scores.append(r.team_sota)
            if passes is not None:
                robot, node = passes[j]
                passed.append(node in r.robots[robot].path)
    return np.array(scores), (np.array(passed) if passes is not None else None)


def _line(name: str, scores: np.ndarray, marvel: np.ndarray | None, wall: float,
          subset: np.ndarray | None = None) -> str:
    """One policy's team SOTA and, paired, MARVEL's difference (on ``subset`` of MARVEL's
    episodes when the policy ran only those)."""
    low, high = mean_interval(scores.mean(), scores.var(ddof=1), len(scores))
    text = f"  {name:<12} {scores.mean():.4f} [{low:.4f}, {high:.4f}]"
    if subset is not None:
        text += f" (n={len(scores)})"
    if marvel is not None and name != "marvel":
        diff = (marvel if subset is None else marvel[subset]) - scores
        half = 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else 0.0
        text += f"   marvel - {name}: {diff.mean():+.4f} ± {half:.4f}"
    return text + f"   ({wall:.0f} s)"


def _compare(jobs: list[tuple[Scenario, list[int]]], names: list[str],
             marvel: PolicySpec | None = None, cache: Path | None = None,
             passes: Passes = None, detours: tuple[str, ...] = (),
             split: tuple[str, np.ndarray] | None = None, marvel_key: str = "marvel",
             costly: tuple[str, ...] = (), costly_episodes: int = 0,
             backend=None) -> tuple[dict, dict]:
    """Per policy: the concatenated per-episode team scores over all jobs (same seeds), and
    (with ``passes``) whether each episode's robot passed its node, else None.

    With ``cache``, the scores are kept in ``cache`` (a .npy per policy and job list, and one
    of the passes with ``passes``; MARVEL's under ``marvel_key``, which names its checkpoint's
    digest), so re-running after retraining only evaluates MARVEL again. The ``costly``
    policies run only the first ``costly_episodes`` episodes of each job (when that is fewer);
    MARVEL's difference from them is paired on those episodes. With ``passes``, prints the
    detour share of MARVEL and of the policies in ``detours``, from the same episodes as their
    scores; with ``split`` (a label and a boolean per episode), also among the episodes where
    it holds and where it does not.
    """
    scores: dict[str, np.ndarray] = {}
    passed: dict[str, np.ndarray | None] = {}
    walls: dict[str, float] = {}
    specs = {name: spec_of(name) for name in names}
    if marvel is not None:
        specs = {"marvel": marvel, **specs}
        names = list(specs)
    per_job = len(jobs[0][1])
    short = min(per_job, costly_episodes) if costly_episodes > 0 else per_job
    subsets: dict[str, np.ndarray | None] = {}
    for name in names:
        started = time.perf_counter()
        wanted = passes if name == "marvel" or name in detours else None
        run = jobs
        subsets[name] = None
        if name in costly and short < per_job:
            run = [(scenario, seeds[:short]) for scenario, seeds in jobs]
            subsets[name] = (np.arange(len(jobs))[:, None] * per_job +
                             np.arange(short)[None, :]).ravel()
        tag = f"{run[0][0].name}_{len(run)}x{len(run[0][1])}_{run[0][1][0]}"
        key = marvel_key if name == "marvel" else name
        stored = cache / f"{key}_{tag}.npy" if cache is not None else None
        stored_passes = stored.with_name(f"{stored.stem}_passes.npy") if stored else None
        if stored is not None and stored.is_file() and (wanted is None or
                                                        stored_passes.is_file()):
            scores[name] = np.load(stored)
            passed[name] = np.load(stored_passes) if wanted is not None else None
        else:
            scores[name], passed[name] = _outcomes(run, specs[name], wanted, backend)
            if stored is not None:
                stored.parent.mkdir(parents=True, exist_ok=True)
                np.save(stored, scores[name])
                if wanted is not None:
                    np.save(stored_passes, passed[name])
        walls[name] = time.perf_counter() - started
    marvel = scores.get("marvel")
    for name in names:
        print(_line(name, scores[name], marvel, walls[name], subsets[name]))
    for name in names:
        shares = passed.get(name)
        if shares is None:
            continue
        text = f"  detour share {name:<10} {shares.mean():.1%}"
        if split is not None:
            label, where = split
            text += (f"   {label}: {shares[where].mean():.1%} of {where.sum()}, otherwise "
                     f"{shares[~where].mean():.1%} of {(~where).sum()}")
        print(text)
    return scores, passed


def illustrative(args) -> None:
    torch.set_num_threads(1)
    names = ["marvel"] + (args.policies if args.policies is not None else
                          [n for n in sorted(available()) if n != "marvel"])
    marvel = PolicySpec("marvel", {"checkpoint": args.checkpoint} if args.checkpoint else {})
    for which in ("b_first", "a_first"):
        scenario = load_scenario(f"scenarios/illustrative_{which}.toml")
        seeds = list(episode_seeds(args.seed, args.episodes))
        print(f"illustrative_{which}: {args.episodes} episodes, seed {args.seed}")
        # the detour share: robot A through node 13, also split by when A reaches node 10
        # (team-dp: with B first the detour pays only while A is early there)
        net = scenario.network
        first = net.edge(net.index(9), net.index(10))
        at_10 = np.array([World(scenario, s).cost(0, first, 0) for s in seeds])
        _, passed = _compare([(scenario, seeds)], names[1:], marvel,
                             passes=[(0, net.index(13))], detours=tuple(names[1:]),
                             split=(f"A at node 10 by t = {_EARLY_AT_10:g}",
                                    at_10 <= _EARLY_AT_10))
        if args.plot and which == "b_first":
            share_by_time(at_10, {k: v for k, v in passed.items() if v is not None},
                          np.arange(0.80, 1.26, 0.025),
                          "illustrative, B first: when does robot A detour via node 13?",
                          "time robot A reaches node 10", "share of episodes detouring",
                          Path(args.plot))
            print(f"  wrote {args.plot}")


def _heldout_jobs(args, kind: str, tf: float | None
                  ) -> tuple[list[tuple[Scenario, list[int]]], list[int]]:
    """Held-out missions with their episode seeds, and each mission's scout node (-1: none)."""
    network = open_network(args.network)
    base = Scenario(name=args.network, network=network, robots=())
    jobs, scout_nodes = [], []
    for t in range(args.teams):
        seed = int(np.random.SeedSequence([args.seed, _HELDOUT_STREAM, t,
                                           int(round((tf or 0) * 1000))]).generate_state(1)[0])
        scenario, situation = mission_and_situation(base, kind, seed, split=HELD_OUT,
                                                    holdout=args.holdout,
                                                    **({"tf": (tf,)} if tf else {}))
        seeds = list(episode_seeds(args.seed * 1000 + t, args.episodes))
        jobs.append((scenario.with_robots(scenario.robots, name=f"{scenario.name}_{t}"), seeds))
        scout_nodes.append(int(network.tail[situation.edge]) if situation else -1)
    return jobs, scout_nodes


def heldout(args) -> None:
    torch.set_num_threads(1)
    names = [*args.policies, *args.extra, CLAIRVOYANT]
    marvel, marvel_key = None, "marvel"
    if args.marvel:  # the checkpoint, resolved now: its digest names MARVEL's cached scores
        from marvel_sumo.marvel.policy import shipped_checkpoint
        network = open_network(args.network)
        checkpoint = Path(args.checkpoint) if args.checkpoint else shipped_checkpoint(
            Scenario(name=args.network, network=network, robots=()))
        if not checkpoint.is_file():
            raise SystemExit(f"{checkpoint}: no such checkpoint file")
        marvel = PolicySpec("marvel", {"checkpoint": str(checkpoint)})
        marvel_key = f"marvel-{hashlib.sha256(checkpoint.read_bytes()).hexdigest()[:12]}"
    for tf in (args.tf if args.kind == "random" else [None]):
        jobs, scout_nodes = _heldout_jobs(args, args.kind, tf)
        what = f"tf {tf:g}" if tf else f"{args.kind} missions"
        print(f"{args.network} {what}: {args.teams} held-out missions x {args.episodes} "
              f"episodes (same seeds for every policy)")
        # the detour share: robot 1 passing the tail of the edge it could reveal
        passes = [(1, node) for node in scout_nodes] if args.kind != "random" else None
        _compare(jobs, names, marvel,
                 Path(args.cache) if args.cache else None, passes, tuple(args.policies),
                 marvel_key=marvel_key, costly=tuple(args.costly),
                 costly_episodes=args.costly_episodes,
                 backend=ProcessPool(args.workers) if args.workers > 1 else None)


def ablations(args) -> None:
    """Paper Table I: train each variant the same way, compare on the same held-out teams."""
    from marvel_sumo.cli import main as cli
    variants = {"marvel": [], "no_attention": ["--no-attention"], "node2vec": ["--node2vec"],
                "no_entropy": ["--no-entropy"], "no_ce": ["--no-ce"]}
    out = Path(args.out)
    for name, flags in variants.items():
        path = out / f"SiouxFalls_{name}.pt"
        if not path.is_file():
            cli(["train", "SiouxFalls", "-o", str(path), "--episodes", str(args.train_episodes),
                 "--expert-samples", "16", "--eval-episodes", "0", "--no-progress", *flags])
    args.network = "SiouxFalls"
    for tf in args.tf:
        jobs, _ = _heldout_jobs(args, "random", tf)
        print(f"SiouxFalls tf {tf:g}: {args.teams} held-out teams x {args.episodes} episodes")
        full = None
        for name in variants:
            spec = PolicySpec("marvel", {"checkpoint": str(out / f"SiouxFalls_{name}.pt")})
            scores = _outcomes(jobs, spec, None)[0]
            full = scores if name == "marvel" else full
            print(_line(name, scores, full, 0.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("latency")
    p.add_argument("--networks", nargs="+", default=["SiouxFalls", "Winnipeg"])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--checkpoint", default="",
                   help="default: the network's shipped policy (else SiouxFalls's)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=latency)
    p = sub.add_parser("illustrative")
    p.add_argument("--episodes", type=int, default=2000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policies", nargs="*", default=None,
                   help="policies besides MARVEL (default: every registered one)")
    p.add_argument("--checkpoint", default="")
    p.add_argument("--plot", default="",
                   help="write B first's detour share against A's time at node 10 (PNG)")
    p.set_defaults(func=illustrative)
    p = sub.add_parser("heldout")
    p.add_argument("--network", default="SiouxFalls")
    p.add_argument("--kind", choices=("random", "scout", "mirror"), default="random")
    p.add_argument("--policies", nargs="*", default=list(BASELINES),
                   help=f"baselines (default {' '.join(BASELINES)})")
    p.add_argument("--teams", type=int, default=20)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--tf", type=float, nargs="+", default=[0.95, 1.0, 1.05])
    p.add_argument("--holdout", type=float, default=0.2)
    p.add_argument("--extra", nargs="*", default=[], help="more policies to compare")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--checkpoint", default="")
    p.add_argument("--cache", default="", help="folder keeping the baselines' scores")
    p.add_argument("--no-marvel", dest="marvel", action="store_false",
                   help="only the baselines (e.g. to fill --cache while MARVEL trains)")
    p.add_argument("--costly", nargs="*", default=["rollout", "dot-rollout"],
                   help="policies that run only --costly-episodes per mission")
    p.add_argument("--costly-episodes", type=int, default=0,
                   help="episodes per mission of the --costly policies, paired with the "
                        "first ones of MARVEL's (0: all)")
    p.add_argument("--workers", type=int, default=1,
                   help="worker processes for the episodes (the same results)")
    p.set_defaults(func=heldout)
    p = sub.add_parser("ablations")
    p.add_argument("--train-episodes", type=int, default=3000)
    p.add_argument("--out", default="ablations")
    p.add_argument("--teams", type=int, default=20)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--tf", type=float, nargs="+", default=[0.95, 1.0, 1.05])
    p.add_argument("--holdout", type=float, default=0.2)
    p.add_argument("--seed", type=int, default=1)
    p.set_defaults(func=ablations)
    args = parser.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
