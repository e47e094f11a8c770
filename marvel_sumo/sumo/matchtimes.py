"""Link speeds that make SUMO's uncongested link times equal a chosen target (``--match-times``).

A SUMO vehicle loses time at every junction (the internal lane, the turn speed, a signal's red
phase), so ``length / speed`` understates its uncongested link time: about 2 % on SiouxFalls,
enough to halve the on-time rate of a budget set at free-flow path times. Here robot-type probe
vehicles drive up to :data:`MAX_PAIRS` turn pairs (in-edge, edge, out-edge; u-turns only where
nothing else leads on) of every edge, :data:`DEPART_GAP_S` apart, through an empty network; an
edge's time runs from leaving the edge before it to leaving it (the TNTP link model: the
junction at its start included, as :mod:`~marvel_sumo.sumo.validate` measures it). Speeds start
at ``length / target`` and are then scaled by measured / target and the net rebuilt, a few times
(a fixed-point iteration; the junction part does not scale with speed).

Targets (:data:`TARGETS`):

- ``free-flow``: the network's free-flow times. Speeds end up a little above the TNTP speeds.
- ``equilibrium``: the TNTP equilibrium costs of ``_flow.tntp`` (BPR times at the equilibrium
  volumes; on SiouxFalls a median 1.99x free flow, up to 7.4x). **The congestion delay then
  lives in the speed limit, not in queues**: a link whose equilibrium cost is twice its
  free-flow time gets half its speed, and SUMO's light traffic at the simulated demand scale
  (where volume/capacity is far below the equilibrium's) adds little on top. Every vehicle,
  robots included, drives the equilibrium times; travel-time *spread* from traffic is what the
  simulated volumes give, not what the full demand would.

Speeds stay within [:data:`MIN_SPEED_FACTOR`, :data:`MAX_SPEED_FACTOR`] times the TNTP speed
(``length / free-flow time``): the floor of 0.1 admits equilibrium costs up to about 10x free
flow (SiouxFalls's largest is 7.4x) while keeping every limit a moving speed (5 km/h on
SiouxFalls's 50 km/h links). What stays off target is reported per link (``uncongested_s``
and ``target_s`` in ``bundle.json``) and summarised (``time_match``).
"""

from __future__ import annotations

import logging
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from marvel_sumo.errors import InputError
from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo.bundle import read_net_connections
from marvel_sumo.sumo.tools import run_tool
from marvel_sumo.sumo.units import Units

log = logging.getLogger(__name__)

ITERATIONS = 5
TOLERANCE = 0.005
MAX_SPEED_FACTOR = 2.0
#: Speeds are never set below this share of the TNTP speed (see the module docstring).
MIN_SPEED_FACTOR = 0.1
#: Turn pairs probed per edge (all of them on small junctions).
MAX_PAIRS = 4
DEPART_GAP_S = 12.0  # about 300 probes an hour: they must not queue behind each other
#: Seconds a probe may stand still before SUMO teleports it (it is then not counted).
STUCK_S = 60.0
#: Simulated seconds after the last probe departs (three links at 10x a slow free-flow time).
DRAIN_S = 3 * 3600.0


def _free_flow(network: RoadNetwork, units: Units, table: dict) -> np.ndarray:
    return table["free_flow_s"]


def _equilibrium(network: RoadNetwork, units: Units, table: dict) -> np.ndarray:
    if network.flow_cost is None:
        raise InputError(network.sources.get("net"), "--match-times equilibrium needs the "
                         "network's _flow.tntp (equilibrium costs)", key="match-times")
    cost = units.seconds(network.flow_cost.astype(float))
    # a link the flow file gives no cost keeps its free-flow time
    return np.where(cost > 0, cost, table["free_flow_s"])


#: Target name -> per-edge target seconds (network, units, link table).
TARGETS = {"free-flow": _free_flow, "equilibrium": _equilibrium}
NOTES = {"free-flow": "SUMO's uncongested link times are the free-flow times (junction delays "
                      "compensated)",
         "equilibrium": "SUMO's uncongested link times are the TNTP equilibrium costs: the "
                        "congestion delay lives in the speed limits, not in queues"}


def _probes(network: RoadNetwork, net_file: Path, ids: list[str], connector: np.ndarray
            ) -> list[tuple[int, list[str], int]]:
    """(edge, route, position of the edge in the route) for every probed turn pair."""
    built = read_net_connections(net_file)
    probes = []
    for e in range(network.num_edges):
        if connector[e]:
            continue
        into = [a for a in np.flatnonzero(network.head == network.tail[e])
                if (ids[a], ids[e]) in built]
        before = [ids[a] for a in ([a for a in into if network.tail[a] != network.head[e]]
                                   or into)] or [None]
        # u-turns are probed only where nothing else leaves: they are slow and rarely driven
        turns = [b for b in network.out_of(int(network.head[e])) if (ids[e], ids[b]) in built]
        ahead = [b for b in turns if network.head[b] != network.tail[e]] or turns
        after = [ids[b] for b in ahead] or [None]
        pairs = [(a, b) for a in before for b in after][:MAX_PAIRS]
        for a, b in pairs:
            route = [x for x in (a, ids[e], b) if x is not None]
            probes.append((e, route, 0 if a is None else 1))
    return probes


def measure_uncongested(network: RoadNetwork, folder: Path, ids: list[str],
                        connector: np.ndarray) -> np.ndarray:
    """Mean uncongested seconds per edge for a robot-type vehicle (NaN for connectors)."""
    probes = _probes(network, folder / "net.net.xml", ids, connector)
    work = folder / "matchtimes"
    work.mkdir(exist_ok=True)
    root = ET.Element("routes")
    for k, (_, route, _) in enumerate(probes):
        vehicle = ET.SubElement(root, "vehicle", id=f"probe{k}", type="robot",
                                depart=f"{k * DEPART_GAP_S:g}", departLane="best",
                                departSpeed="max")
        ET.SubElement(vehicle, "route", edges=" ".join(route))
    ET.ElementTree(root).write(work / "probes.rou.xml", encoding="UTF-8", xml_declaration=True)
    # a probe stuck at a junction is teleported, one that cannot enter is dropped: neither counts
    run_tool("sumo", ["--net-file", "../net.net.xml", "--additional-files", "../vtypes.add.xml",
                      "--route-files", "probes.rou.xml", "--vehroute-output", "probes.out.xml",
                      "--vehroute-output.exit-times", "--time-to-teleport", f"{STUCK_S:g}",
                      "--tripinfo-output", "probes.trips.xml", "--seed", "0",
                      "--max-depart-delay", f"{STUCK_S:g}",
                      "--end", f"{len(probes) * DEPART_GAP_S + DRAIN_S:g}",
                      "--no-step-log", "--no-warnings", "--duration-log.disable"], work)
    teleported = {element.get("id") for _, element in ET.iterparse(work / "probes.trips.xml")
                  if element.tag == "tripinfo" and element.get("vaporized") or
                  element.tag == "tripinfo" and float(element.get("waitingTime", 0)) >= STUCK_S}
    seconds: dict[int, list[float]] = {}
    for _, element in ET.iterparse(work / "probes.out.xml"):
        if element.tag == "vehicle" and element.get("id") not in teleported:
            e, _, at = probes[int(element.get("id")[len("probe"):])]
            exits = [float(element.get("depart"))]
            exits += [float(t) for t in element.find("route").get("exitTimes").split()]
            seconds.setdefault(e, []).append(exits[at + 1] - exits[at])
            element.clear()
    return np.array([np.mean(seconds[e]) if e in seconds else np.nan
                     for e in range(network.num_edges)])


def match_times(network: RoadNetwork, folder: Path, ids: list[str], table: dict, units: Units,
                target: str, signals: bool) -> dict:
    """Adjust ``table["speed_ms"]`` (and the net in ``folder``) until robot-type uncongested
    link times match the ``target`` (a :data:`TARGETS` name); returns the measured and target
    times per edge and a summary."""
    from marvel_sumo.sumo.convert import netconvert, write_edges
    if target not in TARGETS:
        raise InputError(None, f"time target must be one of {tuple(TARGETS)}, got {target!r}",
                         key="match-times")
    goal = TARGETS[target](network, units, table)
    connector = table["connector"]
    base = table["speed_ms"].copy()  # the TNTP speed: length / free-flow time
    floor, ceiling = MIN_SPEED_FACTOR * base, MAX_SPEED_FACTOR * base
    safe_goal = np.where(connector, 1.0, goal)
    table["speed_ms"] = np.where(connector, base,
                                 np.clip(table["length_m"] / safe_goal, floor, ceiling))
    write_edges(network, folder, ids, table)
    netconvert(folder, signals)
    for iteration in range(1, ITERATIONS + 1):
        measured = measure_uncongested(network, folder, ids, connector)
        error = np.where(connector, 0.0, measured / safe_goal - 1)
        if np.nanmax(np.abs(error)) <= TOLERANCE or iteration == ITERATIONS:
            break
        speed = table["speed_ms"] * np.where(np.isnan(error), 1.0, 1 + error)
        table["speed_ms"] = np.clip(speed, floor, ceiling)
        write_edges(network, folder, ids, table)
        netconvert(folder, signals)
    shutil.rmtree(folder / "matchtimes")
    capped = int(np.sum(~connector & (table["speed_ms"] >= ceiling - 1e-9)))
    floored = int(np.sum(~connector & (table["speed_ms"] <= floor + 1e-9)))
    probed = ~connector & ~np.isnan(error)
    factor = table["speed_ms"][~connector] / base[~connector]
    summary = {"target": target, "note": NOTES[target], "iterations": iteration,
               "probe": "robot vehicle type, every turn pair up to "
                        f"{MAX_PAIRS} per link, empty network",
               "median_abs_error": float(np.median(np.abs(error[probed]))) if probed.any()
               else 0.0,
               "max_abs_error": float(np.max(np.abs(error[probed]))) if probed.any() else 0.0,
               "capped_links": capped, "floored_links": floored,
               "min_speed_factor": MIN_SPEED_FACTOR, "max_speed_factor": MAX_SPEED_FACTOR,
               "speed_factor_range": [round(float(factor.min()), 4),
                                      round(float(factor.max()), 4)] if factor.size else None}
    log.info("%s time match after %d iterations: median |error| %.4f, max %.4f, %d capped, "
             "%d floored", target, iteration, summary["median_abs_error"],
             summary["max_abs_error"], capped, floored)
    return {"uncongested_s": np.where(connector, goal, measured), "target_s": goal,
            "summary": summary}
