"""Link speeds that make SUMO's uncongested link times equal the network's free-flow times.

A SUMO vehicle loses time at every junction (the internal lane, the turn speed, a signal's red
phase), so ``length / speed`` understates its uncongested link time: about 2 % on SiouxFalls,
enough to halve the on-time rate of a budget set at free-flow path times. Here robot-type probe
vehicles drive up to :data:`MAX_PAIRS` turn pairs (in-edge, edge, out-edge; u-turns only where
nothing else leads on) of every edge, :data:`DEPART_GAP_S` apart, through an empty network; an
edge's time runs from leaving the edge before it to leaving it (the TNTP link model: the
junction at its start included). Speeds are then raised by measured / target and the net is
rebuilt, a few times (a fixed-point iteration; the junction part does not scale with speed).
Speeds are capped at :data:`MAX_SPEED_FACTOR` times the TNTP speed; what stays off target is
reported per link (``uncongested_s`` in ``bundle.json``) and summarised.
"""

from __future__ import annotations

import logging
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo.bundle import read_net_connections
from marvel_sumo.sumo.tools import run_tool

log = logging.getLogger(__name__)

ITERATIONS = 4
TOLERANCE = 0.005
MAX_SPEED_FACTOR = 2.0
#: Turn pairs probed per edge (all of them on small junctions).
MAX_PAIRS = 4
DEPART_GAP_S = 12.0  # about 300 probes an hour: they must not queue behind each other
#: Seconds a probe may stand still before SUMO teleports it (it is then not counted).
STUCK_S = 60.0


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
    work = folder / "freeflow"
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
                      "--end", f"{len(probes) * DEPART_GAP_S + 3600:g}",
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


def match_free_flow(network: RoadNetwork, folder: Path, ids: list[str], table: dict,
                    signals: bool) -> dict:
    """Adjust ``table["speed_ms"]`` (and the net in ``folder``) until uncongested times match
    ``table["free_flow_s"]``; returns the measured times and a summary."""
    from marvel_sumo.sumo.convert import netconvert, write_edges
    target = table["free_flow_s"]
    connector = table["connector"]
    ceiling = MAX_SPEED_FACTOR * table["speed_ms"]
    for iteration in range(1, ITERATIONS + 1):
        measured = measure_uncongested(network, folder, ids, connector)
        error = np.where(connector, 0.0, measured / np.where(connector, 1.0, target) - 1)
        if np.nanmax(np.abs(error)) <= TOLERANCE or iteration == ITERATIONS:
            break
        speed = table["speed_ms"] * np.where(np.isnan(error), 1.0, 1 + error)
        table["speed_ms"] = np.minimum(speed, ceiling)
        write_edges(network, folder, ids, table)
        netconvert(folder, signals)
    shutil.rmtree(folder / "freeflow")
    capped = int(np.sum(table["speed_ms"] >= ceiling - 1e-9))
    probed = ~connector & ~np.isnan(error)
    summary = {"iterations": iteration, "probe": "robot vehicle type, every turn pair up to "
                                                 f"{MAX_PAIRS} per link, empty network",
               "median_abs_error": float(np.median(np.abs(error[probed]))) if probed.any()
               else 0.0,
               "max_abs_error": float(np.max(np.abs(error[probed]))) if probed.any() else 0.0,
               "capped_links": capped, "max_speed_factor": MAX_SPEED_FACTOR}
    log.info("free-flow match after %d iterations: median |error| %.4f, max %.4f, %d capped",
             iteration, summary["median_abs_error"], summary["max_abs_error"], capped)
    return {"uncongested_s": np.where(connector, target, measured), "summary": summary}
