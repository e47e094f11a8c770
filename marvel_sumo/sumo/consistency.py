"""Budgets consistent with the engine that runs them (DESIGN §1, cost model).

A scenario's budgets are multiples of least-expected-time paths under its μ; run in SUMO they
mean something only if SUMO's traffic has those μ. A scenario matches a bundle when

- ``mean = "calibrated"``: its calibration was measured in this very bundle (the calibration
  names the bundle's :attr:`~marvel_sumo.sumo.bundle.Bundle.identity`);
- ``mean = "free_flow"``: the bundle's speeds were set so that SUMO's uncongested link times are
  the free-flow times (``convert --match-times free-flow``, alias ``--match-free-flow``);
- ``mean = "flow"`` (or ``"auto"`` on a network with a flow file): the bundle's traffic was
  validated against the equilibrium and met both targets (``convert --validate``; on a lightly
  scaled network this takes ``--match-times equilibrium``, which puts the congestion delay in
  the speed limits).

``simulate`` refuses a mismatch unless told ``--allow-mismatch``.
"""

from __future__ import annotations

import json
from pathlib import Path

from marvel_sumo.scenario.model import Scenario
from marvel_sumo.sumo.bundle import Bundle


def cost_model_mismatch(scenario: Scenario, bundle: Bundle) -> str | None:
    """Why ``scenario``'s cost model does not describe ``bundle``'s traffic (None: it does)."""
    cost = scenario.cost
    mean = cost.mean
    if mean == "auto":
        mean = "flow" if scenario.network.flow_cost is not None else "free_flow"
    if mean == "calibrated":
        try:
            made_in = json.loads(Path(cost.calibration).read_text()).get("bundle_id")
        except (OSError, json.JSONDecodeError, AttributeError):
            made_in = None
        if made_in == bundle.identity:
            return None
        return (f"the calibration {cost.calibration} was not measured in bundle "
                f"{bundle.directory} (identity {bundle.identity}); run 'marvel-sumo calibrate "
                f"{bundle.directory} --scenario SCENARIO' and use its file")
    if mean == "free_flow":
        match = bundle.time_match
        if match and match.get("target") == "free-flow":
            return None
        how = f"with --match-times {match['target']}" if match else "without --match-times"
        return (f"the scenario's μ are free-flow times but bundle {bundle.directory} was "
                f"converted {how}, so SUMO's link times differ from them (convert "
                "--match-times free-flow, alias --match-free-flow)")
    validation = bundle.document.get("validation") or {}
    if validation.get("volumes_pass") and validation.get("times_pass"):
        return None
    return (f"the scenario's μ are the TNTP equilibrium costs but bundle {bundle.directory} "
            "was not validated against them (convert --validate), or failed: "
            f"GEH<5 on {validation.get('geh_below_5', '?')} of links, median |time/cost - 1| "
            f"{validation.get('median_abs_time_error', '?')} (convert --match-times "
            "equilibrium --validate sets speeds to the equilibrium costs)")
