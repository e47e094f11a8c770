"""A scenario moved onto calibrated costs: the same mission, budgets in the calibrated engine's
time (the function behind ``marvel-sumo scenario --calibration FILE``).

A budget means "tf times the least-expected-time path" (DESIGN §1, T_i = tf · t_LET). Told
SUMO's own link times, a robot keeps its tf: ``T_i' = T_i · t_LET'(O_i, D_i) / t_LET(O_i, D_i)``,
t_LET' under the calibrated μ. Every relation the mission was built on (B's budget equal to its
detour, A's slack) then holds in the calibrated engine as it held on the graph.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from marvel_sumo.scenario.model import Scenario


def calibrated_scenario(scenario: Scenario, calibration: str | Path,
                        name: str | None = None) -> Scenario:
    """``scenario`` with ``mean = "calibrated"`` from ``calibration`` and rescaled budgets."""
    cost = replace(scenario.cost, mean="calibrated", calibration=str(Path(calibration).resolve()))
    moved = replace(scenario, cost=cost, name=name or f"{scenario.name}_calibrated")
    robots = tuple(replace(r, budget=r.budget * moved.let_time(r.origin, r.destination)
                           / scenario.let_time(r.origin, r.destination))
                   for r in scenario.robots)
    return replace(moved, robots=robots)
