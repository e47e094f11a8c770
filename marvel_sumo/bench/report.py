"""The suite's report: ``cells.csv`` (every cell), ``results.md`` and ``figures/*.png``.

Every number is computed here from the cells on disk; the prose around them is the template
``docs/results.template.md`` (``string.Template`` placeholders, one per section). The header
records the exact commands and commits of the runs that wrote the cells.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import time
from collections import Counter, defaultdict
from pathlib import Path
from string import Template

from marvel_sumo.bench.cases import (ILLUSTRATIVE, ILLUSTRATIVE_TARGETS, MIRROR, SCOUT,
                                     SCOUT_GENERATOR, TEAM)
from marvel_sumo.bench.cells import GRAPH, SUMO
from marvel_sumo.bench.plots import grouped_bars, on_time_vs_budget
from marvel_sumo.bench.stats import CellScores, Estimate, estimate, gap_share, load_cells, paired
from marvel_sumo.atomic import write_text
from marvel_sumo.bench.store import CellStore
from marvel_sumo.bench.suite import ALL_POLICIES, BASELINES, EXACT, MARVEL
from marvel_sumo.errors import MarvelError
from marvel_sumo.policies.base import CLAIRVOYANT

TEMPLATE = Path(__file__).resolve().parents[2] / "docs" / "results.template.md"
TARGET_HALF = 0.01
MIN_CASES = 10  # below this, an interval over cases says little (it can even be 0)
#: Paper Table I (SiouxFalls, tf = 1.0): team on-time rate of each variant.
PAPER_ABLATIONS = {"marvel": "63 %", "no_attention": "40 %", "node2vec": "no convergence",
                   "no_entropy": "57 %", "no_ce": "62 %"}

Scores = dict  # case key -> per-episode team scores


def _case_key(cell: CellScores) -> str:
    return json.dumps(cell.case, sort_keys=True)


def _order(methods) -> list[str]:
    rank = {m: i for i, m in enumerate(ALL_POLICIES)}
    return sorted(methods, key=lambda m: (rank.get(m, len(rank)), m))


def _fmt(e: Estimate | None, signed: bool = False) -> str:
    if e is None or e.cases == 0 or math.isnan(e.mean):
        return "–"
    sign = "+" if signed else ""
    half = "" if math.isnan(e.half) else f" ± {e.half:.3f}"
    return f"{e.mean:{sign}.3f}{half}"


class Results:
    """The cells of one run, indexed the ways the sections read them."""

    def __init__(self, cells: list[CellScores]) -> None:
        self.cells = cells
        self.team: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(dict)))
        self.missions: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(dict)))
        self.illustrative: dict = defaultdict(dict)
        self.sumo: dict = defaultdict(lambda: defaultdict(dict))
        self.unavailable: dict = {}
        for cell in cells:
            case = cell.case
            if not cell.ok:
                self.unavailable[(case["network"], cell.policy)] = cell.record.get("reason", "")
                continue
            key = _case_key(cell)
            episodes = cell.record["definition"]["episodes"]
            if cell.engine == GRAPH and case["kind"] == TEAM:
                self.team[case["network"]][case["tf"]][cell.policy].setdefault(episodes, {})[
                    key] = cell
            elif cell.engine == GRAPH and case["kind"] in (SCOUT, MIRROR):
                self.missions[case["kind"]][case["network"]][cell.policy][key] = cell.scores
            elif case["kind"] == ILLUSTRATIVE:
                self.illustrative[case["network"]][cell.policy] = cell
            if cell.engine == SUMO or case["kind"] in (TEAM, SCOUT):
                self.sumo[(case["network"], case["kind"])][(cell.policy, cell.engine)][key] = \
                    cell.scores

    def team_scores(self, network: str, tf: float, policy: str) -> Scores:
        """The main comparison's per-case scores (the most common episode count of the cell)."""
        by_episodes = self.team[network][tf].get(policy, {})
        if not by_episodes:
            return {}
        main = max(by_episodes, key=lambda n: (len(by_episodes[n]), n))
        return {k: c.scores for k, c in by_episodes[main].items()}

    def team_cells(self, network: str, tf: float, policy: str) -> list[CellScores]:
        by_episodes = self.team[network][tf].get(policy, {})
        if not by_episodes:
            return []
        main = max(by_episodes, key=lambda n: (len(by_episodes[n]), n))
        return list(by_episodes[main].values())

    def methods(self, network: str, tf: float) -> list[str]:
        return _order(m for m in self.team[network][tf] if ":" not in m)

    def best_baseline(self, network: str, tf: float) -> tuple[str | None, Estimate | None]:
        scored = [(estimate(list(self.team_scores(network, tf, m).values())), m)
                  for m in BASELINES if self.team_scores(network, tf, m)]
        if not scored:
            return None, None
        best = max(scored, key=lambda pair: pair[0].mean)
        return best[1], best[0]


# -- sections ------------------------------------------------------------------------------

def _team_section(results: Results, figures: Path, relative: str) -> tuple[str, list, dict]:
    """(a): per network a table method × tf, the bound, the paired difference, the gap closed."""
    out, verdicts, curves = [], [], {}
    for network in sorted(results.team):
        tfs = sorted(results.team[network])
        methods = _order({m for tf in tfs for m in results.methods(network, tf)})
        table = {m: {tf: estimate(list(results.team_scores(network, tf, m).values()))
                     for tf in tfs} for m in methods}
        curves[network] = {m: _robot_a(results, network, m, tfs) for m in methods}
        n_cases = max((table[m][tf].cases for m in methods for tf in tfs), default=0)
        out.append(f"### {network}\n\n{n_cases} team cases per tf, episodes per cell "
                   f"{_episode_counts(results, network, tfs, methods)}; team on-time "
                   "probability J, mean over cases ± 95 % half-width (cases as a sample of "
                   "teams).\n")
        out.append("| method | " + " | ".join(f"tf {tf:g}" for tf in tfs) + " |")
        out.append("|---|" + "---|" * len(tfs))
        for m in methods:
            name = f"**{m}**" if m == MARVEL else m
            out.append(f"| {name} | " + " | ".join(_fmt(table[m][tf]) for tf in tfs) + " |")
        rows = {"best baseline": [], "MARVEL − best baseline (paired)": [],
                "  half-width, cases fixed": [], "share of the gap to the bound closed": []}
        for tf in tfs:
            best, best_e = results.best_baseline(network, tf)
            marvel = results.team_scores(network, tf, MARVEL)
            bound = table.get(CLAIRVOYANT, {}).get(tf)
            if best is None or not marvel:
                for values in rows.values():
                    values.append("–")
                verdicts.append((network, tf, None, best, None))
                continue
            diff = paired(marvel, results.team_scores(network, tf, best))
            share = (gap_share(table[MARVEL][tf].mean, best_e.mean, bound.mean) if bound
                     else math.nan)
            rows["best baseline"].append(f"{best} ({best_e.mean:.3f})")
            rows["MARVEL − best baseline (paired)"].append(_fmt(diff, signed=True))
            rows["  half-width, cases fixed"].append(f"{diff.half_episode:.3f}")
            rows["share of the gap to the bound closed"].append(
                "–" if math.isnan(share) else f"{share:.0%}")
            verdicts.append((network, tf, diff, best, share))
        for label, values in rows.items():
            out.append(f"| {label} | " + " | ".join(values) + " |")
        name = f"team_sota_{network}.png"
        bound = table.get(CLAIRVOYANT, {})
        grouped_bars(network, {m: table[m] for m in methods if m != CLAIRVOYANT}, bound,
                     figures / name)
        out.append(f"\n![{network}: team SOTA per method and tf]({relative}/{name})\n")
    if curves:
        on_time_vs_budget(curves, figures / "on_time_vs_budget.png")
        out.append(f"![robot A on time against its budget factor]({relative}/"
                   "on_time_vs_budget.png)\n")
    return "\n".join(out) or "Not run (no team cells).", verdicts, curves


def _episode_counts(results: Results, network: str, tfs, methods) -> str:
    by_count: dict = defaultdict(list)
    for m in methods:
        counts = {len(s) for tf in tfs for s in results.team_scores(network, tf, m).values()}
        by_count[max(counts, default=0)].append(m)
    main = max(by_count, key=lambda n: len(by_count[n]))
    others = "; ".join(f"{', '.join(by_count[n])}: {n}" for n in sorted(by_count) if n != main)
    return f"{main}" + (f" ({others})" if others else "")


def _robot_a(results: Results, network: str, method: str, tfs) -> dict[float, float]:
    points = {}
    for tf in tfs:
        cells = results.team_cells(network, tf, method)
        if cells:
            points[tf] = sum(float(c.on_time[:, 0].mean()) for c in cells) / len(cells)
    return points


def _headline(verdicts: list, results: Results) -> str:
    ahead, tied, behind, missing = [], [], [], []
    for network, tf, diff, best, share in verdicts:
        where = f"{network} tf {tf:g}"
        if diff is None:
            missing.append(where)
        elif _verdict(diff) == "ahead":
            ahead.append(f"{where} ({diff.mean:+.3f} vs {best}, {share:.0%} of the gap)")
        elif _verdict(diff) == "behind":
            behind.append(f"{where} ({diff.mean:+.3f} ± {_half(diff):.3f} vs {best})")
        elif diff.mean == 0 and _half(diff) == 0:
            tied.append(f"{where} (the same score as {best} on every episode)")
        else:
            tied.append(f"{where} ({diff.mean:+.3f} ± {_half(diff):.3f} vs {best})")
    lines = [f"Over {len(verdicts)} network × tf settings of 2-robot teams, MARVEL is ahead of "
             f"the best baseline (chosen after the fact, which favours the baseline) in "
             f"{len(ahead)}, within the 95 % interval in {len(tied)}, behind in {len(behind)}"
             f"{f', and not run in {len(missing)}' if missing else ''}."]
    if ahead:
        lines.append(f"- Ahead: {'; '.join(ahead)}.")
    if behind:
        lines.append(f"- **Behind** (the paired interval excludes 0): {'; '.join(behind)}.")
    if tied:
        lines.append(f"- Within the interval (not ahead): {'; '.join(tied)}.")
    if missing:
        reasons = sorted({results.unavailable.get((w.rsplit(' tf', 1)[0], MARVEL), "no cells")
                          for w in missing})
        lines.append(f"- Not run: {', '.join(missing)} ({'; '.join(reasons)}).")
    for kind in (SCOUT, MIRROR):
        for network, table in sorted(results.missions.get(kind, {}).items()):
            scored = [(estimate(list(table[m].values())).mean, m) for m in BASELINES
                      if m in table]
            if MARVEL in table and scored:
                best = max(scored)[1]
                diff = paired(table[MARVEL], table[best])
                lines.append(f"- {kind.capitalize()} missions, {network}: MARVEL − {best} "
                             f"{_fmt(diff, True)} ({_verdict(diff)}).")
    lines += _sumo_headline(results)
    for name, target in ILLUSTRATIVE_TARGETS.items():
        cells = results.illustrative.get(name, {})
        if MARVEL in cells:
            mean = cells[MARVEL].scores.mean()
            text = (f"- {name}: MARVEL {mean:.4f} against the Bayes-optimal "
                    f"{target['bayes_optimal']:.4f} ({mean - target['bayes_optimal']:+.4f})")
            gap = _exact_gap(cells)
            if gap is not None:
                text += (f"; the optimal policy itself ({EXACT}) scores "
                         f"{cells[EXACT].scores.mean():.4f} on these episodes, MARVEL − {EXACT} "
                         f"{_fmt(gap, True)} paired ({_verdict(gap)})")
            lines.append(text + ".")
    return "\n".join(lines)


def _exact_gap(cells: dict) -> Estimate | None:
    """MARVEL − team-dp on their common episodes of one illustrative scenario, or None."""
    if MARVEL not in cells or EXACT not in cells:
        return None
    a, b = cells[MARVEL].scores, cells[EXACT].scores
    return estimate([a[:len(b)] - b[:len(a)]])


def _verdict(diff: Estimate, few: bool = False) -> str:
    """Ahead, behind or within the interval; ``few``: by the interval `_fmt_few` prints."""
    half = diff.half_episode if few and 0 < diff.cases < MIN_CASES else _half(diff)
    if diff.cases and diff.mean - half > 0:
        return "ahead"
    if diff.cases and diff.mean + half < 0:
        return "behind"
    return "within the interval"


def _half(e: Estimate) -> float:
    return e.half if not math.isnan(e.half) else e.half_episode


def _sizes(verdicts: list) -> str:
    rows = ["| network | tf | cases | episodes | MARVEL − best | half-width (cases) | "
            "half-width (cases fixed) | ≤ 0.01 |", "|---|---|---|---|---|---|---|---|"]
    for network, tf, diff, best, _ in verdicts:
        if diff is None:
            continue
        met = ("too few cases to tell" if diff.cases < MIN_CASES else
               "yes" if _half(diff) <= TARGET_HALF else "no")
        rows.append(f"| {network} | {tf:g} | {diff.cases} | {diff.episodes} | "
                    f"{diff.mean:+.4f} | {_half(diff):.4f} | {diff.half_episode:.4f} | {met} |")
    return "\n".join(rows) if len(rows) > 2 else "No paired differences (MARVEL not run)."


def _scout_section(results: Results) -> str:
    """(b): scout missions (a teammate's detour pays) and mirror missions (it does not)."""
    if not results.missions:
        from marvel_sumo.bench.cases import scout_generator
        if scout_generator() is None:
            return (f"Not run: the scout-mission generator (`{SCOUT_GENERATOR}`) is not on this "
                    "commit.")
        return "Not run (`--scouts 0 --mirrors 0`)."
    return "\n\n".join(_mission_table(kind, results.missions[kind])
                        for kind in (SCOUT, MIRROR) if kind in results.missions)


def _mission_table(kind: str, by_network: dict) -> str:
    networks = sorted(by_network)
    methods = _order({m for n in networks for m in by_network[n] if ":" not in m})
    out = ["| method | " + " | ".join(networks) + " |", "|---|" + "---|" * len(networks)]
    full = {n: max(len(v) for v in by_network[n].values()) for n in networks}
    for m in methods:
        out.append(f"| {m} | " + " | ".join(
            _fmt(estimate(list(by_network[n].get(m, {}).values())))
            + _partial(len(by_network[n].get(m, {})), full[n]) for n in networks) + " |")
    rows = {"MARVEL − best baseline (paired)": [], "MARVEL − dot-rollout (paired)": [],
            "MARVEL − rollout (paired)": [], "MARVEL − let (paired)": []}
    for n in networks:
        table = by_network[n]
        scored = [(estimate(list(table[m].values())).mean, m) for m in BASELINES if m in table]
        best = max(scored)[1] if scored else None
        for label, other in zip(rows, (best, "dot-rollout", "rollout", "let")):
            ok = MARVEL in table and other in table
            rows[label].append(_fmt(paired(table[MARVEL], table[other]), True)
                               + (f" vs {other}" if other == best else "") if ok else "–")
    out += [f"| {label} | " + " | ".join(values) + " |" for label, values in rows.items()]
    counts = ", ".join(f"{n}: {full[n]} missions" for n in networks)
    return f"**{kind.capitalize()} missions** ({counts}; mean over missions ± 95 % half-width)." \
        f"\n\n" + "\n".join(out)


def _partial(count: int, full: int) -> str:
    """A note where a method ran on fewer missions than the others (its mean is over those;
    paired differences use the common ones)."""
    return f" ({count} of {full})" if 0 < count < full else ""


def _illustrative_section(results: Results) -> str:
    if not results.illustrative:
        return "Not run (`--illustrative-episodes 0`)."
    names = [n for n in ILLUSTRATIVE_TARGETS if n in results.illustrative]
    methods = _order({m for n in names for m in results.illustrative[n]})
    out = ["| method | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for m in methods:
        out.append(f"| {m} | " + " | ".join(
            _fmt(estimate([results.illustrative[n][m].scores]))
            if m in results.illustrative[n] else "–" for n in names) + " |")
    for target, label in (("bayes_optimal", "exact Bayes-optimal"),
                          ("clairvoyant", "exact clairvoyant")):
        out.append(f"| *{label}* | " + " | ".join(
            f"{ILLUSTRATIVE_TARGETS[n][target]:.4f}" for n in names) + " |")
    gaps = []
    for n in names:
        cell = results.illustrative[n].get(MARVEL)
        gaps.append("–" if cell is None else
                    f"{cell.scores.mean() - ILLUSTRATIVE_TARGETS[n]['bayes_optimal']:+.4f}")
    out.append("| MARVEL − Bayes-optimal | " + " | ".join(gaps) + " |")
    if any(EXACT in results.illustrative[n] for n in names):
        # the same episodes as the exact policy's: the precise measure of MARVEL's gap
        out.append(f"| MARVEL − {EXACT}, paired | " + " | ".join(
            _fmt(_exact_gap(results.illustrative[n]), signed=True) for n in names) + " |")
    episodes = max(len(c.scores) for n in names for c in results.illustrative[n].values())
    return f"{episodes} episodes per cell, ± episode-level 95 % half-width.\n\n" + "\n".join(out)


def _ablation_section(results: Results, folder: str) -> str:
    """(d): each variant against full MARVEL trained the same way (``<Network>_marvel.pt`` in
    the ablation folder) where there is one, else against the shipped policy — on the tf = 1.0
    team cases (the paper's Table I) and on the scout missions (where a departure from DOT
    pays)."""
    rows, trained = [], set()
    for network in sorted(results.team):
        variants = sorted(m for m in results.team[network].get(1.0, {}) if m.startswith(
            f"{MARVEL}:"))
        if not variants:
            continue
        trained |= {v.partition(":")[2] for v in variants}
        same = f"{MARVEL}:{MARVEL}"
        reference = same if same in variants else MARVEL
        scouts = results.missions.get(SCOUT, {}).get(network, {})
        labels = [MARVEL] + ([same] if same in variants else []) + [
            v for v in variants if v != same]
        for label in labels:
            variant = label.partition(":")[2] or MARVEL
            name = ("marvel (shipped)" if label == MARVEL and reference != MARVEL else
                    "marvel (same training)" if label == same else variant)
            cells = []
            for scores, full in ((results.team_scores(network, 1.0, label),
                                  results.team_scores(network, 1.0, reference)),
                                 (scouts.get(label, {}), scouts.get(reference, {}))):
                cells.append(_fmt(estimate(list(scores.values()))) if scores else "–")
                cells.append("–" if label == reference or not full or not scores else
                             _fmt(paired(scores, full), True))
            paper = "–" if name == "marvel (shipped)" else PAPER_ABLATIONS.get(variant, "–")
            rows.append(f"| {network} | {name} | " + " | ".join(cells) + f" | {paper} |")
    if not rows:
        return (f"Not run: no ablation checkpoints (`<Network>_<variant>.pt`) in `{folder}`. "
                "Train them with `python tools/bench_marvel.py ablations --out "
                f"{folder}` and rerun the suite (finished cells are kept).")
    missing = [v for v in PAPER_ABLATIONS if v != MARVEL and v not in trained]
    if missing:
        rows.append(f"\nNot run (no checkpoint in `{folder}`): {', '.join(missing)}.")
    head = ["| network | variant | teams, tf 1.0 | − full MARVEL, same training (paired) | "
            "scout missions | − full MARVEL (paired) | paper Table I |",
            "|---|---|---|---|---|---|---|"]
    return "\n".join(head + rows)


def _sumo_tables(results: Results):
    """Per (network, mission kind) with SUMO cells: the SUMO scores per policy and the graph
    engine's on the same cases and first episodes."""
    for network, kind in sorted(results.sumo):
        table = results.sumo[(network, kind)]
        sumo_of = {policy: cells for (policy, engine), cells in table.items() if engine == SUMO}
        if sumo_of:
            yield network, kind, sumo_of, {
                policy: {k: v[:len(sumo[k])]
                         for k, v in table.get((policy, GRAPH), {}).items() if k in sumo}
                for policy, sumo in sumo_of.items()}


def _sumo_section(results: Results) -> str:
    """(e): SUMO cells against the graph engine's cells of the same cases, on the same seeds
    (the graph side on the SUMO cells' episodes, the first ones of its own), and MARVEL's
    paired lead over each method in either engine."""
    rows = []
    for network, kind, sumo_of, graph_of in _sumo_tables(results):
        for policy, sumo in sorted(sumo_of.items()):
            graph = graph_of[policy]
            episodes = max(len(v) for v in sumo.values())
            lead = ["–", "–"]
            if policy != MARVEL and MARVEL in sumo_of:
                lead = [_fmt_few(paired(graph_of[MARVEL], graph), True),
                        _fmt_few(paired(sumo_of[MARVEL], sumo), True)]
            rows.append(f"| {network} | {_KIND_NAMES[kind]} | {policy} | {len(sumo)} × "
                        f"{episodes} | {_fmt_few(estimate(list(graph.values())))} | "
                        f"{_fmt_few(estimate(list(sumo.values())))} | "
                        f"{_fmt_few(paired(sumo, graph), True)} | {lead[0]} | {lead[1]} |")
    if not rows:
        return "Not run (pass `--sumo`; SUMO episodes take seconds each)."
    head = [f"± is the 95 % half-width over cases, or, with fewer than {MIN_CASES} cases, with "
            "the cases held fixed (marked *): it then speaks for these missions only.\n",
            "| network | missions | method | cases × episodes | graph engine | SUMO | SUMO − "
            "graph (paired seeds) | MARVEL − method, graph | MARVEL − method, SUMO |",
            "|---|---|---|---|---|---|---|---|---|"]
    return "\n".join(head + rows + ["", _sumo_cost(results)])


def _sumo_cost(results: Results) -> str:
    """What the SUMO cells cost, and how many of their episodes were replays."""
    cells = [c for c in results.cells if c.ok and c.engine == SUMO]
    episodes = sum(len(c.on_time) for c in cells)
    minutes = sum(c.record["wall_s"] for c in cells) / 60
    counted = [c for c in cells if "replayed" in c.record]
    text = (f"The {len(cells)} SUMO cells ran {episodes} episodes in {minutes:.0f} cell-minutes "
            f"of one core")
    if not counted:
        return text + "."
    replayed = sum(c.record["replayed"] for c in counted)
    among = ("them" if len(counted) == len(cells) else
             f"the {sum(len(c.on_time) for c in counted)} episodes of the {len(counted)} cells "
             "that count them")
    return (text + f"; {replayed} of {among} were another method's recorded SUMO episode that "
            "this method drives decision for decision, taken as they are instead of simulated "
            "again (`marvel_sumo/engine/replay.py`: the same results).")


def _sumo_headline(results: Results) -> list[str]:
    """One line per SUMO mission kind: MARVEL against the best other method in SUMO."""
    lines = []
    for network, kind, sumo_of, graph_of in _sumo_tables(results):
        others = [(estimate(list(v.values())).mean, p) for p, v in sumo_of.items()
                  if p != MARVEL]
        if MARVEL not in sumo_of or not others:
            continue
        best = max(others)[1]
        in_sumo = paired(sumo_of[MARVEL], sumo_of[best])
        episodes = max(len(v) for v in sumo_of[MARVEL].values())
        head = f"- In SUMO, {_KIND_NAMES[kind]} of {network} ({in_sumo.cases} × {episodes}): "
        if in_sumo.mean == 0 and in_sumo.half_episode == 0:
            lines.append(head + f"MARVEL has the same score as {best} on every episode.")
        else:
            lines.append(head + f"MARVEL − {best} {_fmt_few(in_sumo, True)} "
                         f"({_verdict(in_sumo, few=True)}; graph engine "
                         f"{_fmt_few(paired(graph_of[MARVEL], graph_of[best]), True)}).")
    return lines


_KIND_NAMES = {TEAM: "2-robot teams, tf 1.0", SCOUT: "scout missions"}


def _fmt_few(e: Estimate, signed: bool = False) -> str:
    """`_fmt`, with the cases-fixed half-width where there are too few cases for the other."""
    if e.cases == 0 or e.cases >= MIN_CASES:
        return _fmt(e, signed)
    sign = "+" if signed else ""
    return f"{e.mean:{sign}.3f} ± {e.half_episode:.3f}*"


def _runtime_section(results: Results) -> str:
    totals: dict = defaultdict(lambda: [0, 0.0, 0.0, 0])
    for cell in results.cells:
        if not cell.ok or cell.engine != GRAPH or cell.case["kind"] == ILLUSTRATIVE:
            continue
        t = totals[(cell.case["network"], cell.policy)]
        t[0] += cell.record["decisions"]
        t[1] += cell.record["wall_s"]
        t[2] += cell.record.get("first_episode_s", 0.0)
        t[3] += 1
    if not totals:
        return "No cells."
    networks = sorted({n for n, _ in totals})
    methods = _order({m for _, m in totals})
    out = ["Decisions per second (all decisions of a method's cells / their wall time, setup "
           "included; cells ran concurrently with the other workers, so these are lower bounds "
           "on one free core), and in brackets the mean seconds to the first episode's end "
           "(building the policy: DP tables, Q-learning, loading a checkpoint).\n",
           "| method | " + " | ".join(networks) + " |", "|---|" + "---|" * len(networks)]
    for m in methods:
        cells = []
        for n in networks:
            d, wall, first, count = totals.get((n, m), (0, 0.0, 0.0, 0))
            cells.append("–" if not count else f"{d / wall:,.0f} ({first / count:.2f} s)")
        out.append(f"| {m} | " + " | ".join(cells) + " |")
    out.append("\nTraining time: only MARVEL is trained before it runs (the other methods plan "
               "at decision time, or, for `pql`, learn at reset, counted above). "
               + _training_times(results))
    return "\n".join(out)


def _training_times(results: Results) -> str:
    found = []
    if not results.team:
        return "No team cells."
    from marvel_sumo.marvel.policy import policy_dirs  # imports torch
    for network in sorted(results.team):
        for directory in policy_dirs():
            card = directory / f"{network}.json"
            if card.is_file():
                wall = json.loads(card.read_text()).get("train_wall_s")
                if wall is not None:
                    found.append(f"{network} {wall / 60:.0f} min")
                break
    return ("MARVEL training wall time from the model cards: " + ", ".join(found) + "."
            if found else "No model card with a training time was found.")


def _finished(run: dict) -> str:
    """", 7474 cells computed in 1 h 14 min wall" for a run that recorded its end."""
    if "wall_s" not in run:
        return ""
    minutes = round(run["wall_s"] / 60)
    wall = f"{minutes // 60} h {minutes % 60} min" if minutes >= 60 else f"{minutes} min"
    return f", {run['computed']} cells computed in {wall} wall"


def _header(store: CellStore, cells: list[CellScores]) -> dict:
    runs = store.runs()
    count = Counter(c.record.get("commit", "unknown") for c in cells)
    recorded = {r["commit"] for r in runs}
    copied = ", by a run not recorded in this folder: copied in"
    commits = ", ".join(f"`{c}` ({n} cells{'' if c in recorded else copied})"
                        for c, n in sorted(count.items()))
    commands = "\n".join(f"    {r['command']}    # {r['started']}, commit {r['commit']}"
                         f"{_finished(r)}" for r in runs) or "    (no run recorded)"
    wall = sum(c.record.get("wall_s", 0.0) for c in cells)
    return {"commands": commands, "commits": commits or "–",
            "written": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python "
                       f"{platform.python_version()}",
            "cells": str(len(cells)), "cell_hours": f"{wall / 3600:.2f}"}


# -- the whole report ----------------------------------------------------------------------

def write_csv(cells: list[CellScores], path: Path) -> None:
    columns = ["key", "network", "kind", "tf", "index", "policy", "engine", "status", "episodes",
               "team_sota", "ci95_low", "ci95_high", "robot_sota", "all_on_time", "decisions",
               "wall_s", "decisions_per_s", "commit", "reason"]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, columns, lineterminator="\n")
    writer.writeheader()
    for cell in cells:
        r, case = cell.record, cell.case
        low, high = r.get("team_sota_ci95", (None, None))
        writer.writerow({"key": r["key"], "network": case["network"], "kind": case["kind"],
                         "tf": case["tf"], "index": case["index"], "policy": cell.policy,
                         "engine": cell.engine, "status": r["status"],
                         "episodes": r["definition"]["episodes"], "team_sota": r.get("team_sota"),
                         "ci95_low": low, "ci95_high": high,
                         "robot_sota": " ".join(f"{p:.4f}" for p in r.get("robot_sota", [])),
                         "all_on_time": r.get("all_on_time"), "decisions": r.get("decisions"),
                         "wall_s": r.get("wall_s"), "decisions_per_s": r.get("decisions_per_s"),
                         "commit": r.get("commit"), "reason": r.get("reason", "")})
    write_text(path, buffer.getvalue())


def write_report(store: CellStore, folder: str | Path, cells=None,
                 template: Path = TEMPLATE) -> Path:
    """Write ``cells.csv``, ``results.md`` and ``figures/`` into ``folder``; returns the .md path.

    ``cells`` (`Cell` objects or keys) restricts the report to those cells. By default it
    reports the cells of every run recorded in the folder (so a suite run in pieces, e.g. one
    network at a time, reports as a whole), and where runs disagree on a (case, policy, engine)
    (a retrained checkpoint, other episodes) the latest run's cell counts.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stored = load_cells(store)
    if cells is not None:
        keys = {c if isinstance(c, str) else c.key for c in cells}
        stored = [c for c in stored if c.record["key"] in keys]
    else:
        stored = latest_cells(stored, store.runs())
    stored.sort(key=lambda c: (c.case["network"], c.case["kind"], c.case["tf"] or 0,
                               c.case["index"], c.policy, c.engine))
    write_csv(stored, folder / "cells.csv")
    if folder.resolve() != store.folder.resolve():
        write_csv(stored, store.folder / "cells.csv")
    results = Results(stored)
    team, verdicts, _ = _team_section(results, folder / "figures", "figures")
    sections = {**_header(store, stored), "headline": _headline(verdicts, results),
                "team": team, "sizes": _sizes(verdicts), "scouts": _scout_section(results),
                "illustrative": _illustrative_section(results),
                "ablations": _ablation_section(results, _ablation_folder(store)),
                "sumo": _sumo_section(results), "runtime": _runtime_section(results)}
    try:
        text = Template(template.read_text()).substitute(sections)
    except OSError as exc:
        raise MarvelError(f"{template}: cannot read the report template ({exc})") from None
    except (KeyError, ValueError) as exc:
        raise MarvelError(f"{template}: bad placeholder {exc}") from None
    path = folder / "results.md"
    write_text(path, text)
    return path


def latest_cells(cells: list[CellScores], runs: list[dict]) -> list[CellScores]:
    """The cells of the recorded runs, one per (case, policy, engine): the latest run's."""
    if not runs:
        return cells
    run_of = {key: i for i, run in enumerate(runs) for key in run.get("cells", [])}
    chosen: dict = {}
    for cell in cells:
        key = cell.record["key"]
        if key not in run_of:
            continue
        group = (_case_key(cell), cell.policy, cell.engine)
        rank = (run_of[key], cell.record["definition"]["episodes"])
        if group not in chosen or rank > chosen[group][0]:
            chosen[group] = (rank, cell)
    return [cell for _, cell in chosen.values()]


def _ablation_folder(store: CellStore) -> str:
    folders = [r["config"].get("ablations") for r in store.runs()]
    folders = [f for f in folders if f and Path(f).is_dir()]  # the runs that had ablations
    folder = folders[-1] if folders else None
    if folder is None:
        from marvel_sumo.bench.suite import ABLATIONS
        folder = str(ABLATIONS)
    root = Path(__file__).resolve().parents[2]
    try:
        return str(Path(folder).resolve().relative_to(root))
    except ValueError:
        return folder
