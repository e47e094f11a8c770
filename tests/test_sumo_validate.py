"""`convert --validate`: SUMO's traffic against the equilibrium, on a small network in CI.

The illustrative network gets a trip table (twice the shipped one) and its user equilibrium
(Frank-Wolfe on the BPR costs, written as ``_flow.tntp``); the bundle routes the background to
it with routeSampler and its validation table must meet the targets the real networks are held
to: GEH < 5 on at least 85 % of links, median |SUMO time / equilibrium cost - 1| <= 0.2.
"""

from __future__ import annotations

import csv

import pytest

from marvel_sumo.cli import main
from marvel_sumo.network import open_network
from marvel_sumo.sumo import Bundle

from sumo_support import network_with_equilibrium, user_equilibrium

pytestmark = pytest.mark.sumo


def test_the_generated_flows_are_an_equilibrium(tmp_path):
    network = open_network(network_with_equilibrium("illustrative", tmp_path))
    assert network.flow_volume is not None
    volume, cost = user_equilibrium(network)
    assert volume == pytest.approx(network.flow_volume, rel=1e-6)
    # demand out of each origin is conserved on its out-links
    assert volume[network.out_of(network.index(1))].sum() == pytest.approx(2 * 180)


def test_validation_table_meets_its_targets(tmp_path, capsys):
    folder = network_with_equilibrium("illustrative", tmp_path)
    assert main(["convert", str(folder), "-o", str(tmp_path / "bundle"), "--match-free-flow",
                 "--validate"]) == 0
    out = capsys.readouterr().out
    assert "GEH < 5 on" in out and "meets the 85 % target" in out
    bundle = Bundle.load(tmp_path / "bundle")
    validation = bundle.document["validation"]
    assert validation["volumes_pass"] and validation["times_pass"], validation
    assert validation["geh_below_5"] >= 0.85 and validation["median_abs_time_error"] <= 0.2
    assert validation["teleports"] == 0
    assert bundle.document["demand"]["assignment"]["method"].startswith("routeSampler")
    with (bundle.directory / validation["table"]).open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 17
    used = [r for r in rows if float(r["equilibrium_veh_h"]) > 0]
    assert used and all(float(r["geh"]) < 5 for r in used)


@pytest.mark.slow
def test_sioux_falls_background_reproduces_the_equilibrium_volumes(networks_dir, tmp_path):
    from marvel_sumo.sumo import convert_network
    from marvel_sumo.sumo.convert import ConvertOptions
    bundle = convert_network(open_network("SiouxFalls"), tmp_path / "sf",
                             options=ConvertOptions(validate=True))
    validation = bundle.document["validation"]
    assert validation["volumes_pass"] and validation["geh_below_5"] >= 0.85
    assert validation["teleports"] == 0


@pytest.mark.slow
def test_sioux_falls_meets_both_targets_with_equilibrium_speeds(networks_dir, tmp_path):
    """With --match-times equilibrium the congestion delay is in the speed limits: SUMO's link
    times then match the equilibrium costs as well as its volumes (about 40 s)."""
    from marvel_sumo.sumo import convert_network
    from marvel_sumo.sumo.convert import ConvertOptions
    bundle = convert_network(open_network("SiouxFalls"), tmp_path / "sf",
                             options=ConvertOptions(match_times="equilibrium", validate=True))
    validation = bundle.document["validation"]
    assert validation["volumes_pass"] and validation["times_pass"], validation
    assert validation["median_abs_time_error"] <= 0.1 and validation["teleports"] == 0
    assert "speed limits" in validation["link_speeds"]
