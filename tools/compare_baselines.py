"""Team SOTA of every baseline on the illustrative and SiouxFalls teams, per episode, paired.

    # record per-episode team scores of the code on PYTHONPATH (e.g. an older commit's tree)
    MARVEL_NETWORKS=../shared/networks python tools/compare_baselines.py record before.npz \
        [--episodes 10000] [--max-seconds 40] [--methods let dot ...]
    # the table: each method's J in both files and the paired difference with a 95 % interval
    python tools/compare_baselines.py table before.npz after.npz

Every cell runs episodes 0, 1, ... of seed 0 (common random numbers, `evaluate.episode_seeds`)
until ``--episodes`` are done or ``--max-seconds`` have passed; the table pairs the episodes both
files hold. A difference whose interval holds 0 is printed as a tie ("=").
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

METHODS = ("let", "pi_tau", "reliable", "dot", "dot-path", "fma", "fma-path", "pql", "rao",
           "ddp", "hop", "oracle")
ILLUSTRATIVE = ("scenarios/illustrative_b_first.toml", "scenarios/illustrative_a_first.toml")
SIOUX_TEAMS = tuple((tf, seed) for tf in (0.95, 1.0, 1.05) for seed in (1, 2))


def scenarios():
    from marvel_sumo.network import open_network
    from marvel_sumo.scenario import load_scenario, team_scenario
    root = Path(__file__).resolve().parent.parent
    out = [load_scenario(root / path) for path in ILLUSTRATIVE]
    network = open_network("SiouxFalls")
    out += [team_scenario(network, robots=2, tf=tf, seed=seed) for tf, seed in SIOUX_TEAMS]
    return out


def record(path: Path, methods, episodes: int, max_seconds: float) -> None:
    from tqdm import tqdm
    from marvel_sumo.evaluate import episode_seeds, run_episodes
    from marvel_sumo.policies import PolicySpec
    data = dict(np.load(path)) if path.exists() else {}
    for scenario in scenarios():
        for method in methods:
            key = f"{scenario.name}|{method}"
            if key in data:
                continue
            scores, started = [], time.perf_counter()
            bar = tqdm(run_episodes(scenario, PolicySpec(method), episode_seeds(0, episodes)),
                       total=episodes, desc=key, leave=False)
            for result in bar:
                scores.append(result.team_sota)
                if time.perf_counter() - started > max_seconds:
                    break
            bar.close()
            data[key] = np.array(scores)
            data[key + "|s"] = np.array([time.perf_counter() - started])
            print(f"{key:<40} {len(scores):>6} ep  J={np.mean(scores):.4f}  "
                  f"{time.perf_counter() - started:.1f} s", flush=True)
            tmp = path.with_suffix(".tmp.npz")
            np.savez(tmp, **data)
            os.replace(tmp, path)


def table(before: Path, after: Path) -> None:
    a, b = dict(np.load(before)), dict(np.load(after))
    names = sorted({k.split("|")[0] for k in b if not k.endswith("|s")},
                   key=lambda s: (not s.startswith("illustrative"), s))
    print("| scenario | method | n | before | after | after − before [95 %] | "
          "after − let [95 %] |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        let = b.get(f"{name}|let")
        for method in METHODS:
            key = f"{name}|{method}"
            if key not in a or key not in b:
                continue
            n = min(len(a[key]), len(b[key]))
            versus = paired(b[key], let) if let is not None and method != "let" else ""
            print(f"| {name} | {method} | {n} | {a[key][:n].mean():.4f} | "
                  f"{b[key][:n].mean():.4f} | {paired(b[key], a[key])} | {versus} |")


def paired(x: np.ndarray, y: np.ndarray) -> str:
    """mean(x − y) ± the 95 % half-width over the episodes both hold; "=" marks a tie."""
    n = min(len(x), len(y))
    d = x[:n] - y[:n]
    half = 1.96 * d.std(ddof=1) / math.sqrt(n) if n > 1 else float("inf")
    mark = "=" if abs(d.mean()) <= half else ("+" if d.mean() > 0 else "−")
    return f"{d.mean():+.4f} ± {half:.4f} {mark}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("out", type=Path)
    rec.add_argument("--episodes", type=int, default=10_000)
    rec.add_argument("--max-seconds", type=float, default=40.0)
    rec.add_argument("--methods", nargs="+", default=list(METHODS))
    tab = sub.add_parser("table")
    tab.add_argument("before", type=Path)
    tab.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.command == "record":
        record(args.out, args.methods, args.episodes, args.max_seconds)
    else:
        table(args.before, args.after)


if __name__ == "__main__":
    main()
