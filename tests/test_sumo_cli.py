"""The SUMO commands as a user runs them: convert, simulate, calibrate, demo."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import sumolib

from marvel_sumo.cli import main
from marvel_sumo.network.locate import SHIPPED

pytestmark = pytest.mark.sumo


def test_convert_simulate_calibrate(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative paths, as a user types them
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    bundle = Path("bundle")
    assert main(["convert", "illustrative", "-o", str(bundle), "--demand-scale", "0.5",
                 "--match-free-flow"]) == 0
    out = capsys.readouterr().out
    assert "background" in out and "free-flow match" in out
    scenario = str(SHIPPED / "illustrative_b_first.toml")
    assert main(["simulate", scenario, "--episodes", "3", "--seed", "2", "--bundle",
                 str(bundle), "--keep", "keep", "--fcd", "fcd", "--warmup", "300",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["engine"] == "sumo" and summary["policy"] == "let"
    assert summary["episodes"] == 3 and 0 <= summary["team_sota"] <= 1
    traffic = summary["traffic"]
    assert traffic["episodes"] == 3 and traffic["teleports"] >= 0
    assert {"dropped_unroutable", "robot_insertion_delay_s", "robot_time_loss_s"} <= set(traffic)
    assert summary["bundle"]["cost_model_mismatch"] is None
    assert len(list((tmp_path / "keep").glob("tripinfo.*.xml"))) == 3
    fcd = sorted((tmp_path / "fcd").glob("fcd.*.xml"))
    assert len(fcd) == 3
    seen = {v.id for step in sumolib.xml.parse(str(fcd[0]), "timestep") for v in step.vehicle or ()}
    assert seen == {"robot.A", "robot.B"}, "the FCD holds the robots only"
    routes = list(sumolib.xml.parse(str(sorted((tmp_path / "fcd").glob("vehroutes.*"))[0]),
                                    "vehicle"))
    assert {v.id for v in routes} <= {"robot.A", "robot.B"} and routes
    assert main(["calibrate", str(bundle), "--episodes", "2"]) == 0
    assert "probe episodes" in capsys.readouterr().out
    assert (bundle / "calibration.json").exists()


def test_simulate_refuses_a_mismatched_cost_model(tmp_path, capsys):
    assert main(["convert", "illustrative", "-o", str(tmp_path / "plain")]) == 0
    capsys.readouterr()
    scenario = str(SHIPPED / "illustrative_b_first.toml")
    assert main(["simulate", scenario, "--episodes", "1", "--bundle",
                 str(tmp_path / "plain")]) == 2
    err = capsys.readouterr().err
    assert "--match-free-flow" in err and "--allow-mismatch" in err
    assert len(err.strip().splitlines()) == 1


def test_errors_are_one_line(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not a SUMO bundle" in err and len(err.strip().splitlines()) == 1


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="sumo-gui needs a display")
def test_gui_runs_one_episode(capsys):
    scenario = str(SHIPPED / "illustrative_b_first_sumo.toml")
    assert main(["simulate", scenario, "--episodes", "1", "--gui", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["episodes"] == 1


def test_gui_wants_one_episode(capsys):
    scenario = str(SHIPPED / "illustrative_b_first_sumo.toml")
    assert main(["simulate", scenario, "--episodes", "2", "--gui"]) == 2
    assert "one episode" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_runs_in_sumo(tmp_path_factory, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
    assert main(["demo", "--sumo-episodes", "4", "--episodes", "50"]) == 0
    out = capsys.readouterr().out
    assert "(sumo engine)" in out and "revealed edge 13-4" in out and "oracle" in out
    assert "MARVEL - LET" in out and "WARNING" not in out
