"""The SUMO commands as a user runs them: convert, simulate, calibrate, demo."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from marvel_sumo.cli import main
from marvel_sumo.network.locate import SHIPPED

pytestmark = pytest.mark.sumo


def test_convert_simulate_calibrate(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative paths, as a user types them
    bundle = Path("bundle")
    assert main(["convert", "illustrative", "-o", str(bundle), "--demand-scale", "0.5"]) == 0
    assert "background" in capsys.readouterr().out
    scenario = str(SHIPPED / "illustrative_b_first.toml")
    assert main(["simulate", scenario, "--episodes", "3", "--seed", "2", "--bundle",
                 str(bundle), "--keep", "keep", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["engine"] == "sumo" and summary["policy"] == "let"
    assert summary["episodes"] == 3 and 0 <= summary["team_sota"] <= 1
    assert len(list((tmp_path / "keep").glob("tripinfo.*.xml"))) == 3
    assert main(["calibrate", str(bundle), "--seeds", "1"]) == 0
    assert "too few observations" in capsys.readouterr().out
    assert (bundle / "calibration.json").exists()


def test_errors_are_one_line(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not a SUMO bundle" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_demo_runs_in_sumo(tmp_path_factory, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
    assert main(["demo", "--sumo-episodes", "2", "--episodes", "50"]) == 0
    out = capsys.readouterr().out
    assert "(sumo engine)" in out and "revealed edge 13-4" in out and "oracle" in out
