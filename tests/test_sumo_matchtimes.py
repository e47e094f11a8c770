"""`convert --match-times`: SUMO's uncongested robot-type link times set to a target.

The equilibrium target runs on the illustrative network with 20x its trip table and the
matching equilibrium (Frank-Wolfe on BPR, :func:`sumo_support.network_with_equilibrium`):
costs 1.0-3.4x free flow, so speeds must go *below* the TNTP speeds. No background traffic
(demand scale 0): only the link times are under test.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from marvel_sumo.errors import InputError
from marvel_sumo.network import open_network
from marvel_sumo.sumo import convert_network
from marvel_sumo.sumo.bundle import shipped_bundle
from marvel_sumo.sumo.consistency import cost_model_mismatch
from marvel_sumo.sumo.convert import ConvertOptions
from marvel_sumo.sumo.matchtimes import MIN_SPEED_FACTOR

from sumo_support import network_with_equilibrium

pytestmark = pytest.mark.sumo
SHIPPED = Path(__file__).parents[1] / "scenarios"


def test_equilibrium_target_is_met_with_speeds_below_the_tntp_speeds(tmp_path, b_first):
    network = open_network(network_with_equilibrium("illustrative", tmp_path, 20.0))
    bundle = convert_network(network, tmp_path / "eq", demand_scale=0.0,
                             options=ConvertOptions(match_times="equilibrium"))
    match = bundle.time_match
    assert match["target"] == "equilibrium" and "speed limit" in match["note"]
    assert match["floored_links"] == 0 and match["capped_links"] == 0
    links = [bundle.links[network.edge_label(e)] for e in range(network.num_edges)]
    target = np.array([link["target_s"] for link in links])
    assert target == pytest.approx(60.0 * network.flow_cost, rel=1e-4)  # minutes -> s
    measured = np.array([link["uncongested_s"] for link in links])
    assert np.median(np.abs(measured / target - 1)) <= 0.005
    # SUMO's exit times come in 1 s steps: every link within a step (or 1 %)
    assert np.all(np.abs(measured - target) <= np.maximum(1.0, 0.01 * target)), measured - target
    factor = np.array([link["speed_ms"] * link["free_flow_s"] / link["length_m"]
                       for link in links])
    assert factor.min() < 0.4 and factor.min() >= MIN_SPEED_FACTOR  # the 3.4x links
    # a free-flow scenario does not describe these times
    assert "--match-times equilibrium" in cost_model_mismatch(b_first, bundle)


def test_equilibrium_target_needs_a_flow_file(tmp_path):
    with pytest.raises(InputError, match="match-times"):
        convert_network(open_network("illustrative"), tmp_path / "b", demand_scale=0.0,
                        options=ConvertOptions(match_times="equilibrium"))
    with pytest.raises(InputError, match="match-times"):
        ConvertOptions(match_times="congested").check()


def test_bundles_from_before_the_option_still_read_as_free_flow_matched(b_first):
    bundle = shipped_bundle(open_network("illustrative"))
    assert "time_match" not in bundle.document  # written with --match-free-flow
    assert bundle.time_match["target"] == "free-flow"
    assert cost_model_mismatch(b_first, bundle) is None
    # its identity is unchanged, so the shipped calibration still names it
    calibration = json.loads((SHIPPED / "illustrative" / "calibration.json").read_text())
    assert bundle.identity == calibration["bundle_id"]
