"""Run the cells that are not on disk yet, writing each one the moment it finishes.

An interrupted run loses only the cells that were running; the next run with the same cells
skips every finished one (they are recognised by key, `CellStore.has`). The progress bar counts
estimated work, not cells, so that its ETA is not fooled by cells of very different cost:
a cell's weight is episodes × (network size) × a per-policy factor measured on this machine.
"""

from __future__ import annotations

import logging
from collections import defaultdict
from dataclasses import dataclass
from functools import partial
from typing import Callable, Iterable

from tqdm import tqdm

from marvel_sumo.bench.cases import Case
from marvel_sumo.bench.cells import SUMO, Cell, run_cell
from marvel_sumo.bench.pool import run_unordered
from marvel_sumo.bench.store import CellStore
from marvel_sumo.policies.base import PolicySpec

log = logging.getLogger(__name__)

#: Relative seconds per episode-decision of each policy (SiouxFalls and Winnipeg, one core).
POLICY_WEIGHT = {"pql": 40.0, "rollout": 60.0, "dot-rollout": 60.0, "marvel": 60.0, "dot": 10.0,
                 "dot-path": 4.0, "hop": 4.0, "reliable": 3.0, "rao": 8.0, "oracle": 0.2}
NETWORK_WEIGHT = {"SiouxFalls": 1.0, "Berlin-Friedrichshain": 4.0, "Anaheim": 8.0,
                  "Winnipeg": 20.0}
SUMO_WEIGHT = 2000.0


def cell_weight(cell: Cell) -> float:
    """Estimated relative cost of a cell (for ordering and for the bar's ETA)."""
    if cell.unavailable:
        return 0.01
    weight = cell.episodes * POLICY_WEIGHT.get(cell.spec.name, 1.0)
    weight *= NETWORK_WEIGHT.get(cell.case.network, 0.2)
    return weight * (SUMO_WEIGHT if cell.engine == SUMO else 1.0)


@dataclass
class RunOutcome:
    computed: int
    skipped: int


def run_cells(cells: Iterable[Cell], store: CellStore, workers: int = 1, progress: bool = True,
              on_cell: Callable[[Cell, dict], None] | None = None) -> RunOutcome:
    """Compute every cell of ``cells`` missing from ``store`` (the costliest first).

    ``on_cell`` is called after each cell is stored (the tests use it to interrupt a run).
    """
    cells = list({cell.key: cell for cell in cells}.values())
    done = store.done()
    pending = sorted((c for c in cells if c.key not in done), key=cell_weight, reverse=True)
    skipped = len(cells) - len(pending)
    if skipped:
        log.info("%d of %d cells already on disk", skipped, len(cells))
    bar = tqdm(total=round(sum(map(cell_weight, pending))), disable=not progress, unit="w",
               desc=f"{len(pending)} cells", bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} "
               "work [{elapsed}<{remaining}]{postfix}")
    computed = 0
    try:
        run = partial(run_cell, replays=str(store.folder / "replays"))
        for cell, (record, on_time) in run_unordered(run, pending, workers):
            store.put({**record, "commit": store.commit}, on_time)
            computed += 1
            bar.update(round(cell_weight(cell)))
            bar.set_postfix_str(f"{computed}/{len(pending)} cells, last: {cell.policy} on "
                                f"{cell.case.label}")
            if on_cell is not None:
                on_cell(cell, record)
    finally:
        bar.close()
    return RunOutcome(computed, skipped)


def projected_seconds(pending: list[Cell], records: list[dict]) -> tuple[dict, int]:
    """Projected compute seconds of ``pending`` per (network, policy), from cells already run
    (in this folder or another one), and how many pending cells had a measured (network,
    policy, engine) to go by.

    Per (network, policy, engine, case kind), else per (network, policy, engine): seconds to
    the first episode (setup) plus seconds per further episode (a scout mission can cost a
    planner ten times a random team). Cells with no measured match are projected by
    `cell_weight` times the median seconds per weight unit of the measured cells.
    """
    rates: dict = {}
    for r in records:
        if r.get("status") != "ok" or r["definition"]["episodes"] < 2:
            continue
        d = r["definition"]
        first = r.get("first_episode_s", 0.0)
        per_episode = (r["wall_s"] - first) / (d["episodes"] - 1)
        kind = (d["case"]["network"], d["spec"]["name"], d["engine"])
        for key in (kind, (*kind, d["case"]["kind"])):
            setup, per, n = rates.get(key, (0.0, 0.0, 0))
            rates[key] = (setup + first, per + per_episode, n + 1)
    per_weight = []
    for r in records:
        if r.get("status") == "ok" and r.get("wall_s"):
            d = r["definition"]
            probe = Cell(Case(**d["case"]), d["policy"], PolicySpec(d["spec"]["name"]),
                         d["episodes"], d["engine"])
            per_weight.append(r["wall_s"] / max(cell_weight(probe), 1e-9))
    fallback = float(sorted(per_weight)[len(per_weight) // 2]) if per_weight else 0.0
    seconds: dict = defaultdict(float)
    matched = 0
    for cell in pending:
        if cell.unavailable:
            continue
        key = (cell.case.network, cell.spec.name, cell.engine)
        key = (*key, cell.case.kind) if (*key, cell.case.kind) in rates else key
        where = (cell.case.network, cell.policy)
        if key in rates:
            setup, per, n = rates[key]
            seconds[where] += setup / n + per / n * max(cell.episodes - 1, 0)
            matched += 1
        else:
            seconds[where] += fallback * cell_weight(cell)
    return dict(seconds), matched
