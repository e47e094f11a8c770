"""Scenario files (TOML): load with validation that names file, key and reason; save back.

```toml
name = "illustrative_b_first"
network = "illustrative"        # a path relative to this file, or a network name
seed = 0                        # draws cv per edge and (with `fraction`) the uncertain edges

[cost]
mean = "auto"                   # auto | flow | free_flow | calibrated (+ calibration = "file")
cv = 0.1                        # or [low, high]: cv ~ U(low, high) per edge
floor = 0.7                     # draws kept at or above floor * mean ...
truncation = "reject"           # ... by a truncated normal (or "clip": max(x, floor * mean))

[uncertain]
edges = { "13-4" = 0.5 }        # TNTP "u-v" -> open probability; or: fraction = 0.1, p = [0.5, 1]

[[robots]]
id = "A"
origin = 9                      # TNTP node ids
destination = 12
budget = 4.8                    # or budget_factor = 1.05 (times the LET time)
weight = 0.3                    # weights are positive and sum to 1
```
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from marvel_sumo.atomic import write_text
from marvel_sumo.errors import InputError, ScenarioError
from marvel_sumo.network import open_network
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec
from marvel_sumo.scenario.travel_time import TRUNCATIONS
from marvel_sumo.validate import SEED_LIMIT

_TOP_KEYS = {"name", "network", "seed", "cost", "uncertain", "robots"}
_COST_KEYS = {"mean", "cv", "floor", "truncation", "calibration"}
_UNCERTAIN_KEYS = {"edges", "fraction", "p"}
_ROBOT_KEYS = {"id", "origin", "destination", "budget", "budget_factor", "weight"}
_MEANS = ("auto", "flow", "free_flow", "calibrated")


class _Checker:
    """Small typed accessors that raise one `ScenarioError` naming the file and key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.path, reason, key=key)

    def unknown(self, table: dict, allowed: set[str], prefix: str) -> None:
        for key in table:
            if key not in allowed:
                raise self.fail(prefix + key, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(self, value: Any, key: str, low: float | None = None, high: float | None = None,
               strict_low: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"must be a number, got {value!r}")
        if low is not None and (value < low or (strict_low and value == low)):
            raise self.fail(key, f"must be {'>' if strict_low else '>='} {low}, got {value!r}")
        if high is not None and value > high:
            raise self.fail(key, f"must be <= {high}, got {value!r}")
        return float(value)

    def integer(self, value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be a whole number, got {value!r}")
        return value

    def pair(self, value: Any, key: str, low: float, high: float) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(key, f"must be [low, high], got {value!r}")
        a = self.number(value[0], key, low, high)
        b = self.number(value[1], key, low, high)
        if a > b:
            raise self.fail(key, f"low {a} exceeds high {b}")
        return a, b


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; every problem is one `ScenarioError`."""
    path = Path(path)
    check = _Checker(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(path, f"cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, f"not valid TOML: {exc}") from None
    check.unknown(document, _TOP_KEYS, "")
    if "network" not in document:
        raise check.fail("network", "missing: name the network (a path or a network name)")
    if not isinstance(document["network"], str):
        raise check.fail("network", "must be a string")
    try:
        network = open_network(document["network"], relative_to=path.parent)
    except InputError as exc:
        raise check.fail("network", str(exc)) from None
    seed = check.integer(document.get("seed", 0), "seed")
    if not 0 <= seed <= SEED_LIMIT:
        raise check.fail("seed", f"must be a whole number from 0 to {SEED_LIMIT}, got {seed}")
    cost = _cost(check, document.get("cost", {}), path)
    uncertain = _uncertain(check, document.get("uncertain", {}), network)
    robots_doc = document.get("robots")
    if not isinstance(robots_doc, list) or not robots_doc:
        raise check.fail("robots", "missing or empty: give at least one [[robots]] table")
    scenario = Scenario(name=str(document.get("name", path.stem)), network=network, robots=(),
                        cost=cost, uncertain=uncertain, seed=seed, source=path,
                        network_spec=document["network"])
    robots = tuple(_robot(check, item, i, scenario) for i, item in enumerate(robots_doc))
    ids = [r.id for r in robots]
    if len(set(ids)) != len(ids):
        raise check.fail("robots", f"robot ids must be unique, got {ids}")
    total = sum(r.weight for r in robots)
    if not math.isclose(total, 1.0, abs_tol=1e-6):
        raise check.fail("robots", f"weights must sum to 1, they sum to {total:g}")
    return scenario.with_robots(robots)


def _cost(check: _Checker, table: Any, path: Path) -> CostModel:
    if not isinstance(table, dict):
        raise check.fail("cost", "must be a table")
    check.unknown(table, _COST_KEYS, "cost.")
    mean = table.get("mean", "auto")
    if mean not in _MEANS:
        raise check.fail("cost.mean", f"must be one of {', '.join(_MEANS)}, got {mean!r}")
    cv_value = table.get("cv", [0.0, 0.4])
    cv = (check.pair(cv_value, "cost.cv", 0.0, 10.0) if isinstance(cv_value, list)
          else check.number(cv_value, "cost.cv", 0.0, 10.0))
    floor = check.number(table.get("floor", 0.7), "cost.floor", 0.0, 1.0)
    truncation = table.get("truncation", "reject")
    if truncation not in TRUNCATIONS:
        raise check.fail("cost.truncation", f"must be one of {', '.join(TRUNCATIONS)}, got "
                         f"{truncation!r}")
    calibration = table.get("calibration")
    if calibration is not None:
        if not isinstance(calibration, str):
            raise check.fail("cost.calibration", "must be a file path")
        calibration = str((path.parent / calibration).resolve())
    if mean == "calibrated" and calibration is None:
        raise check.fail("cost.calibration", "mean = 'calibrated' needs a calibration file")
    return CostModel(mean=mean, cv=cv, floor=floor, truncation=truncation,
                     calibration=calibration)


def _uncertain(check: _Checker, table: Any, network) -> UncertainSpec:
    if not isinstance(table, dict):
        raise check.fail("uncertain", "must be a table")
    check.unknown(table, _UNCERTAIN_KEYS, "uncertain.")
    if "edges" in table:
        if "fraction" in table:
            raise check.fail("uncertain", "give either 'edges' or 'fraction', not both")
        if not isinstance(table["edges"], dict):
            raise check.fail("uncertain.edges", "must be a table of \"u-v\" = p")
        edges: dict[int, float] = {}
        for label, prob in table["edges"].items():
            key = f"uncertain.edges.{label}"
            try:
                u, v = (int(x) for x in label.split("-"))
                e = network.edge_by_ids(u, v)
            except (ValueError, KeyError):
                raise check.fail(key, f"not a link of network {network.name!r}") from None
            edges[e] = check.number(prob, key, 0.0, 1.0)
        return UncertainSpec(edges=edges)
    fraction = check.number(table.get("fraction", 0.1), "uncertain.fraction", 0.0, 1.0)
    p = check.pair(table.get("p", [0.5, 1.0]), "uncertain.p", 0.0, 1.0)
    return UncertainSpec(fraction=fraction, p=p)


def _robot(check: _Checker, item: Any, i: int, scenario: Scenario) -> Robot:
    prefix = f"robots[{i}]."
    if not isinstance(item, dict):
        raise check.fail(f"robots[{i}]", "must be a table")
    check.unknown(item, _ROBOT_KEYS, prefix)
    network = scenario.network
    nodes = {}
    for role in ("origin", "destination"):
        if role not in item:
            raise check.fail(prefix + role, "missing")
        try:
            nodes[role] = network.index(check.integer(item[role], prefix + role))
        except KeyError as exc:
            raise check.fail(prefix + role, str(exc.args[0])) from None
    if nodes["origin"] == nodes["destination"]:
        raise check.fail(prefix + "destination", "equals the origin")
    let = scenario.let_time(nodes["origin"], nodes["destination"])
    if not math.isfinite(let):
        raise check.fail(prefix + "destination", "not reachable from the origin")
    if ("budget" in item) == ("budget_factor" in item):
        raise check.fail(prefix + "budget", "give exactly one of 'budget' and 'budget_factor'")
    if "budget" in item:
        budget = check.number(item["budget"], prefix + "budget", 0.0, strict_low=True)
    else:
        budget = let * check.number(item["budget_factor"], prefix + "budget_factor", 0.0,
                                    strict_low=True)
    weight = check.number(item.get("weight", 1.0), prefix + "weight", 0.0, 1.0, strict_low=True)
    robot_id = item.get("id", str(i))
    if not isinstance(robot_id, (str, int)) or isinstance(robot_id, bool):
        raise check.fail(prefix + "id", "must be a string")
    return Robot(id=str(robot_id), origin=nodes["origin"], destination=nodes["destination"],
                 budget=budget, weight=weight)


def scenario_document(scenario: Scenario, network: str | None = None) -> dict[str, Any]:
    """The TOML document of a scenario (uncertain edges and budgets written explicitly)."""
    net = scenario.network
    cost: dict[str, Any] = {"mean": scenario.cost.mean, "floor": scenario.cost.floor,
                            "truncation": scenario.cost.truncation,
                            "cv": list(scenario.cost.cv) if isinstance(scenario.cost.cv, tuple)
                            else scenario.cost.cv}
    if scenario.cost.calibration:
        cost["calibration"] = scenario.cost.calibration
    return {
        "name": scenario.name,
        "network": network or scenario.network_spec or net.name,
        "seed": scenario.seed,
        "cost": cost,
        "uncertain": {"edges": {net.edge_label(int(e)): float(scenario.p[e])
                                for e in scenario.uncertain_edges}},
        "robots": [{"id": r.id, "origin": int(net.node_ids[r.origin]),
                    "destination": int(net.node_ids[r.destination]),
                    "budget": float(r.budget), "weight": float(r.weight)}
                   for r in scenario.robots],
    }


def save_scenario(scenario: Scenario, path: str | Path, network: str | None = None) -> None:
    """Write a scenario file atomically."""
    write_text(path, tomli_w.dumps(scenario_document(scenario, network)))
