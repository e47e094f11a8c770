"""The paper-scale suite: cell keys, atomic store, resuming an interrupted run, the report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from marvel_sumo.bench.cases import TEAM, Case, illustrative_cases
from marvel_sumo.bench.cells import Cell, case_seed, run_cell
from marvel_sumo.bench.report import write_report
from marvel_sumo.bench.runner import run_cells
from marvel_sumo.bench.stats import estimate, gap_share, paired
from marvel_sumo.bench.store import CellStore
from marvel_sumo.bench.suite import SuiteConfig, _runs, suite_cells
from marvel_sumo.cli import build_parser, main
from marvel_sumo.policies.base import PolicySpec

FAST = ("let", "pi_tau", "reliable", "oracle")


def _illustrative_cells(episodes: int = 30) -> list[Cell]:
    config = SuiteConfig(networks=(), policies=FAST, illustrative_episodes=episodes, screened=(),
                         ablations="/nonexistent")
    return suite_cells(config)


class _Stop(KeyboardInterrupt):
    pass


def _stop_after(n: int):
    seen = []

    def on_cell(cell, record):
        seen.append(cell.key)
        if len(seen) == n:
            raise _Stop
    return on_cell


def test_cell_key_follows_its_definition():
    case = Case("illustrative_b_first", "illustrative")
    a = Cell(case, "let", PolicySpec("let"), 100)
    assert a.key == Cell(case, "let", PolicySpec("let"), 100).key
    assert a.key != Cell(case, "let", PolicySpec("let"), 101).key
    assert a.key != Cell(case, "hop", PolicySpec("hop"), 100).key
    # Common random numbers: every policy of a case, and every tf of a team, share the seed.
    assert a.seed == Cell(case, "hop", PolicySpec("hop"), 5).seed
    assert case_seed(Case("X", TEAM, 0.95, 3)) == case_seed(Case("X", TEAM, 1.05, 3))
    assert case_seed(Case("X", TEAM, 1.0, 3)) != case_seed(Case("X", TEAM, 1.0, 4))


def test_store_counts_only_complete_cells(tmp_path):
    store = CellStore(tmp_path)
    cell = _illustrative_cells(10)[0]
    record, on_time = run_cell(cell)
    store.put(record, on_time)
    assert store.done() == {cell.key}
    (store.cells / "abc.npy").write_bytes(b"half a cell")  # a cell cut short before its record
    (store.cells / ".def.json.x1y2.tmp").write_text("{")  # an unfinished atomic write
    assert store.done() == {cell.key}
    assert np.array_equal(store.on_time(cell.key), on_time)


def test_interrupted_suite_resumes_without_recomputing(tmp_path):
    cells = _illustrative_cells()
    store = CellStore(tmp_path / "run")
    with pytest.raises(_Stop):
        run_cells(cells, store, workers=1, progress=False, on_cell=_stop_after(3))
    first = {key: (store.cells / f"{key}.json").stat().st_mtime_ns for key in store.done()}
    assert len(first) == 3
    computed = []
    outcome = run_cells(cells, store, workers=1, progress=False,
                        on_cell=lambda cell, record: computed.append(cell.key))
    assert (outcome.computed, outcome.skipped) == (len(cells) - 3, 3)
    assert not set(computed) & set(first)
    assert {k: (store.cells / f"{k}.json").stat().st_mtime_ns for k in first} == first
    assert store.done() == {c.key for c in cells}
    # The resumed run holds exactly what an uninterrupted run gives.
    whole = CellStore(tmp_path / "whole")
    run_cells(cells, whole, workers=1, progress=False)
    for cell in cells:
        assert np.array_equal(store.on_time(cell.key), whole.on_time(cell.key))
    assert run_cells(cells, store, workers=1, progress=False).computed == 0


def test_worker_processes_give_the_same_cells(tmp_path):
    cells = _illustrative_cells(20)
    one, two = CellStore(tmp_path / "one"), CellStore(tmp_path / "two")
    run_cells(cells, one, workers=1, progress=False)
    with pytest.raises(_Stop):  # interrupting a pool stops it and keeps what finished
        run_cells(cells, two, workers=2, progress=False, on_cell=_stop_after(2))
    assert len(two.done()) >= 2
    run_cells(cells, two, workers=2, progress=False)
    for cell in cells:
        assert np.array_equal(one.on_time(cell.key), two.on_time(cell.key))
        assert one.record(cell.key)["team_sota"] == two.record(cell.key)["team_sota"]


def test_paired_difference_and_gap_share():
    rng = np.random.default_rng(0)
    base = {f"c{i}": rng.integers(0, 2, 400) * 0.7 for i in range(8)}
    better = {k: np.maximum(v, (rng.random(400) < 0.05) * 0.7) for k, v in base.items()}
    d = paired(better, base)
    assert d.cases == 8 and d.episodes == 3200
    assert d.mean > 0 and d.half > 0 and d.half_episode > 0
    assert d.mean == pytest.approx(np.mean([better[k].mean() - base[k].mean() for k in base]))
    assert paired(base, base).mean == 0.0
    assert estimate([np.ones(10)]).mean == 1.0
    assert gap_share(0.55, 0.5, 0.6) == pytest.approx(0.5)


def test_report_from_illustrative_cells(tmp_path):
    cells = _illustrative_cells(40)
    store = CellStore(tmp_path)
    run_cells(cells, store, progress=False)
    text = write_report(store, tmp_path / "docs", cells).read_text()
    assert "0.7345" in text and "0.8740" in text and "0.8237" in text and "0.9243" in text
    assert "## Headline" in text and "Not run" in text  # no team cells, ablations, SUMO
    rows = (tmp_path / "docs" / "cells.csv").read_text().splitlines()
    assert len(rows) == 1 + len(cells)
    assert (tmp_path / "cells.csv").is_file()


def test_exact_team_policy_runs_on_the_illustrative_cases_only(tmp_path):
    config = SuiteConfig(networks=(), policies=("let", "team-dp"), illustrative_episodes=20,
                         ablations="/nonexistent")
    assert {c.policy for c in suite_cells(config)} == {"let", "team-dp"}
    assert not _runs(config, "team-dp", Case("SiouxFalls", TEAM, 1.0))
    assert _runs(config, "let", Case("SiouxFalls", TEAM, 1.0))
    case = illustrative_cases()[0]
    cells = [Cell(case, "let", PolicySpec("let"), 20),
             Cell(case, "team-dp", PolicySpec("team-dp", {"bins": 60}), 20)]
    store = CellStore(tmp_path)
    run_cells(cells, store, progress=False)
    text = write_report(store, tmp_path / "docs", cells).read_text()
    assert "| team-dp |" in text and "MARVEL − team-dp, paired" in text


def test_bench_keeps_its_old_form_and_gains_a_family():
    parser = build_parser()
    old = parser.parse_args(["bench", "--episodes", "5", "--networks", "SiouxFalls"])
    assert old.func.__name__ == "run_core" and old.episodes == 5
    suite = parser.parse_args(["bench", "suite", "-o", "x", "--networks", "Anaheim",
                               "--episodes", "7"])
    assert suite.func.__name__ == "run_suite"
    assert (suite.networks, suite.episodes) == (["Anaheim"], 7)


def test_unavailable_policy_is_a_cell_not_a_crash(tmp_path):
    case = illustrative_cases()[0]
    cell = Cell(case, "marvel", PolicySpec("marvel"), 5, unavailable="no checkpoint")
    store = CellStore(tmp_path)
    run_cells([cell], store, progress=False)
    assert store.record(cell.key)["status"] == "unavailable"


@pytest.mark.slow
def test_quick_suite_runs_and_resumes(tmp_path, networks_dir, capsys):
    out = tmp_path / "quick"
    assert main(["bench", "suite", "--quick", "--no-progress", "-o", str(out)]) == 0
    first = capsys.readouterr().out
    assert "0 already on disk" in first
    text = (out / "results.md").read_text()
    assert "### SiouxFalls" in text and "team_sota_SiouxFalls.png" in text
    assert (out / "figures" / "team_sota_SiouxFalls.png").stat().st_size > 0
    assert (out / "figures" / "on_time_vs_budget.png").is_file()
    assert main(["bench", "suite", "--quick", "--no-progress", "-o", str(out)]) == 0
    assert "0 cells computed" in capsys.readouterr().out
    runs = CellStore(out).runs()
    assert runs[0]["computed"] > 0 and runs[1]["computed"] == 0  # each run's end is recorded
    assert runs[0]["wall_s"] > runs[1]["wall_s"] >= 0
    assert main(["bench", "report", str(out), "--report", str(tmp_path / "docs")]) == 0
    assert (tmp_path / "docs" / "results.md").read_text().count("### SiouxFalls") == 1


def fake_scout_mission(base, kind, seed, **options):
    """Stands in for the scenario package's generator: the illustrative B-first mission."""
    return illustrative_cases()[0].build()


def test_scout_cases_call_the_generator_and_reach_the_report(tmp_path, monkeypatch):
    import marvel_sumo.bench.cases as cases
    monkeypatch.setattr(cases, "SCOUT_GENERATOR", f"{__name__}:fake_scout_mission")
    cases._build.cache_clear()
    scouts = cases.scout_cases("illustrative", 2)
    cells = [Cell(case, name, PolicySpec(name), 20) for case in scouts for name in FAST]
    store = CellStore(tmp_path)
    run_cells(cells, store, progress=False)
    text = write_report(store, tmp_path, cells).read_text()
    assert "**Scout missions** (illustrative: 2 missions" in text
    cases._build.cache_clear()


def test_report_takes_every_run_and_the_latest_cell_of_each(tmp_path):
    from marvel_sumo.bench.report import latest_cells
    from marvel_sumo.bench.stats import load_cells
    old, new = _illustrative_cells(10), _illustrative_cells(12)[:3]
    store = CellStore(tmp_path)
    for cells in (old, new):
        store.add_run({}, [c.key for c in cells])
        run_cells(cells, store, progress=False)
    kept = latest_cells(load_cells(store), store.runs())
    assert len(kept) == len(old)  # one per (case, policy): the new episodes where re-run
    episodes = sorted(c.record["definition"]["episodes"] for c in kept)
    assert episodes == [10] * (len(old) - 3) + [12] * 3


def test_report_header_counts_cells_per_commit_and_flags_copied_ones(tmp_path):
    import shutil
    cells = _illustrative_cells(10)
    ran, copied = CellStore(tmp_path / "ran"), CellStore(tmp_path / "copied")
    ran.add_run({}, [c.key for c in cells])
    run_cells(cells, ran, progress=False)
    ran.finish_run(len(cells), 4000.0)
    commit = ran.runs()[0]["commit"]
    for path in (tmp_path / "ran" / "cells").iterdir():  # into a folder with no run recorded
        (tmp_path / "copied" / "cells").mkdir(parents=True, exist_ok=True)
        shutil.copy(path, tmp_path / "copied" / "cells" / path.name)
    ran_text = write_report(ran, tmp_path / "ran").read_text()
    copied_text = write_report(copied, tmp_path / "copied").read_text()
    assert f"`{commit}` ({len(cells)} cells)" in ran_text and "copied in" not in ran_text
    assert f", {len(cells)} cells computed in 1 h 7 min wall" in ran_text
    assert f"`{commit}` ({len(cells)} cells, by a run not recorded in this folder: copied in)" \
        in copied_text


def test_screened_policies_run_a_prefix_of_the_episodes():
    config = SuiteConfig(networks=(), policies=("let", "rollout"), illustrative_episodes=40,
                         episodes=50, screen_episodes=25, ablations="/nonexistent")
    episodes = {c.policy: c.episodes for c in suite_cells(config)}
    assert episodes == {"let": 40, "rollout": 20}
    long, short = np.arange(40.0), np.arange(20.0)
    assert paired({"c": long}, {"c": short}).episodes == 20  # paired on the common episodes


def test_sizes_are_per_network_and_rollout_skips_the_costly_networks():
    config = SuiteConfig(networks=("SiouxFalls", "Winnipeg"), policies=("let", "rollout"),
                         illustrative_episodes=0, ablations="/nonexistent")
    cells = suite_cells(config)
    teams = {n: {c.case for c in cells if c.case.network == n and c.case.kind == TEAM}
             for n in config.networks}
    assert len(teams["SiouxFalls"]) == 3 * config.size("SiouxFalls").cases
    assert len(teams["Winnipeg"]) == 3 * config.size("Winnipeg").cases
    assert config.size("SiouxFalls").cases > config.size("Winnipeg").cases
    rollout = [c for c in cells if c.policy == "rollout"]
    assert {c.case.network for c in rollout} == {"SiouxFalls"}
    assert {c.case.kind for c in rollout} == {TEAM, "scout", "mirror"}
    assert all(c.spec.options == {"samples": 8, "scouts": 1} for c in rollout)
    # on a `missions_only` network the teachers skip the team cases
    anaheim = suite_cells(SuiteConfig(networks=("Anaheim",), cases=1, scouts=1, mirrors=1,
                                      policies=("let", "rollout"), illustrative_episodes=0,
                                      ablations="/nonexistent"))
    assert {c.case.kind for c in anaheim if c.policy == "rollout"} == {"scout", "mirror"}
    assert {c.case.kind for c in anaheim if c.policy == "let"} == {TEAM, "scout", "mirror"}
    # --cases N overrides every network's default
    override = suite_cells(SuiteConfig(networks=("SiouxFalls", "Winnipeg"), cases=2,
                                       policies=("let",), illustrative_episodes=0,
                                       ablations="/nonexistent", scouts=0, mirrors=0))
    assert len(override) == 2 * 2 * 3


def test_share_by_time_plot(tmp_path):
    from marvel_sumo.bench.plots import share_by_time
    rng = np.random.default_rng(0)
    times = rng.uniform(0.8, 1.2, 2000)
    path = tmp_path / "timing.png"
    share_by_time(times, {"marvel": times < 1.0, "expert": np.ones(2000, bool)},
                  np.arange(0.8, 1.21, 0.05), "t", "x", "y", path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [f.name for f in tmp_path.iterdir()] == ["timing.png"]  # no temporary left


def test_sumo_cells_cover_team_cases_and_scout_missions():
    config = SuiteConfig(networks=("SiouxFalls",), cases=1, scouts=1, mirrors=0,
                         policies=("let",), illustrative_episodes=0, ablations="/nonexistent",
                         sumo=True, sumo_policies=("let",), sumo_cases=1, sumo_scouts=2)
    cells = suite_cells(config)
    sumo = [c for c in cells if c.engine == "sumo"]
    assert sorted((c.case.kind, c.case.index) for c in sumo) == [("scout", 0), ("scout", 1),
                                                                 (TEAM, 0)]
    # the graph side of scout 1 is not in the main comparison (1 scout), so it is added
    extra = [c for c in cells if c.engine == "graph" and c.case.kind == "scout"]
    assert sorted((c.case.index, c.episodes) for c in extra) == [(0, config.episodes),
                                                                  (1, config.sumo_episodes)]


def test_sumo_section_gives_marvel_s_lead_in_both_engines(tmp_path, monkeypatch):
    import marvel_sumo.bench.cases as cases
    from marvel_sumo.bench.cells import GRAPH, SUMO
    monkeypatch.setattr(cases, "SCOUT_GENERATOR", f"{__name__}:fake_scout_mission")
    cases._build.cache_clear()
    scout = cases.scout_cases("illustrative", 1)[0]
    cells = [Cell(scout, name, PolicySpec(name), 4, engine) for name in ("let", "marvel")
             for engine in (GRAPH, SUMO)]
    store = CellStore(tmp_path)
    run_cells(cells, store, progress=False)
    cases._build.cache_clear()
    text = write_report(store, tmp_path / "docs", cells).read_text()
    rows = {line.split(" | ")[2]: line.split(" | ") for line in text.splitlines()
            if line.startswith("| illustrative | scout missions |")}
    assert set(rows) == {"let", "marvel"}
    assert rows["marvel"][-2:] == ["–", "– |"]  # no lead over itself
    assert "- In SUMO, scout missions of illustrative (1 × 4): MARVEL − let" in text
    scores = {(c.policy, c.engine): store.record(c.key)["team_sota"] for c in cells}
    for column, engine in ((-2, GRAPH), (-1, SUMO)):
        lead = float(rows["let"][column].split()[0])
        assert lead == pytest.approx(scores[("marvel", engine)] - scores[("let", engine)],
                                     abs=1e-3)
    # every SUMO episode was simulated once and recorded, or taken from another's record
    replayed = sum(store.record(c.key)["replayed"] for c in cells if c.engine == SUMO)
    assert len(list((tmp_path / "replays").rglob("*.pkl"))) == 8 - replayed
    assert "The 2 SUMO cells ran 8 episodes in" in text and f"; {replayed} of them were" in text


def test_ablations_run_on_the_tf_1_teams_and_the_scout_missions(tmp_path, networks_dir):
    """Each ablation checkpoint gets the first `ablation_cases` tf = 1.0 team cases (Table I)
    and the network's scout missions (where a departure from DOT pays), under its own label."""
    shipped = Path(__file__).resolve().parents[1] / "policy" / "SiouxFalls.pt"
    (tmp_path / "SiouxFalls_no_ce.pt").write_bytes(shipped.read_bytes())
    config = SuiteConfig(networks=("SiouxFalls",), cases=3, scouts=2, mirrors=1,
                         policies=("let",), illustrative_episodes=0, ablations=str(tmp_path),
                         ablation_cases=2)
    ablated = [c for c in suite_cells(config) if c.policy == "marvel:no_ce"]
    kinds = sorted((c.case.kind, c.case.tf, c.case.index) for c in ablated)
    assert kinds == [("scout", None, 0), ("scout", None, 1), (TEAM, 1.0, 0), (TEAM, 1.0, 1)]
