"""Does a bundle's traffic reproduce the network's equilibrium? (``convert --validate``)

The bundle's background traffic runs alone (no robots, no closures) for its demand horizon.
Every vehicle's route is written with its edge exit times; in the measured window (the last
demand period, when the network is loaded) each link's SUMO volume (vehicles leaving it, per
hour) is compared with s x the ``_flow.tntp`` volume by the GEH statistic,
``GEH = sqrt(2 (m - c)^2 / (m + c))`` (m modelled, c counted, both per hour; the usual
calibration criterion is GEH < 5 on at least 85 % of links), and each link's mean SUMO
traversal time (from leaving the link before it, the junction included, as in the TNTP link
model) with the equilibrium cost (target: median |SUMO time / cost - 1| <= 0.2).

Both are measured the same way whatever the bundle's link speeds are. A bundle converted with
``--match-times equilibrium`` has its speed limits set so that SUMO's *uncongested* link times
are the equilibrium costs: its time agreement then says that the congestion delay lives in the
speed limits, not in queues (the summary's ``link_speeds`` says which).

The per-link table is written to ``validation.csv`` in the bundle; the summary goes into
``bundle.json`` (``validation``) and is what ``convert --validate`` prints.
"""

from __future__ import annotations

import csv
import logging
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from marvel_sumo.errors import InputError
from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.session import sumo_command
from marvel_sumo.sumo.tools import run_tool

log = logging.getLogger(__name__)

GEH_LIMIT = 5.0
GEH_SHARE_TARGET = 0.85
TIME_ERROR_TARGET = 0.2
TABLE_FILE = "validation.csv"


def geh(modelled: np.ndarray, counted: np.ndarray) -> np.ndarray:
    """The GEH statistic of hourly flows (0 where both are 0)."""
    total = modelled + counted
    return np.sqrt(np.divide(2 * (modelled - counted) ** 2, total,
                             out=np.zeros_like(total, dtype=float), where=total > 0))


def read_traversals(vehroutes: Path, window: tuple[float, float]
                    ) -> dict[str, list[float]]:
    """SUMO edge id -> seconds of each traversal that ended inside ``window``."""
    begin, end = window
    times: dict[str, list[float]] = {}
    for _, element in ET.iterparse(vehroutes):
        if element.tag != "vehicle":
            continue
        route = element.find("route")
        if route is not None and route.get("exitTimes"):
            edges = route.get("edges").split()
            exits = [float(element.get("depart"))]
            exits += [float(t) for t in route.get("exitTimes").split()]
            for edge, entered, left in zip(edges, exits, exits[1:]):
                if begin <= left < end:
                    times.setdefault(edge, []).append(left - entered)
        element.clear()
    return times


def read_statistics(path: Path) -> dict:
    """Teleports, inserted and waiting vehicles, mean time loss from ``--statistic-output``."""
    root = ET.parse(path).getroot()
    vehicles = root.find("vehicles")
    teleports = root.find("teleports")
    trips = root.find("vehicleTripStatistics")
    return {"loaded": int(vehicles.get("loaded")), "inserted": int(vehicles.get("inserted")),
            "waiting_to_insert": int(vehicles.get("waiting")),
            "teleports": int(teleports.get("total")),
            "mean_time_loss_s": None if trips is None else float(trips.get("timeLoss")),
            "mean_depart_delay_s": None if trips is None else float(trips.get("departDelay"))}


def validate_bundle(bundle: Bundle, network: RoadNetwork, seed: int = 1) -> dict:
    """Run the bundle's traffic, write ``validation.csv``; returns the summary."""
    if network.flow_volume is None:
        raise InputError(network.sources.get("net"), "validation compares with the network's "
                         "_flow.tntp, which it does not have", key="validate")
    demand = bundle.document["demand"]
    period = float(demand.get("period_s", bundle.units.demand_period_s))
    horizon = float(demand.get("horizon_s", period))
    window = (horizon - period, horizon)
    work = bundle.directory / "validation"
    work.mkdir(exist_ok=True)
    routes, statistics = work / "vehroutes.xml", work / "statistics.xml"
    command = sumo_command(bundle, seed, extra=[
        "--end", f"{horizon:g}", "--vehroute-output", str(routes),
        "--vehroute-output.exit-times", "--vehroute-output.write-unfinished",
        "--statistic-output", str(statistics), "--duration-log.statistics", "true"])
    run_tool("sumo", command[1:], work)
    traversals = read_traversals(routes, window)
    scale = float(demand["scale"])
    ids = bundle.edge_ids(network)
    per_hour = 3600.0 / (window[1] - window[0])
    counted = scale * network.flow_volume.astype(float) * 3600.0 / period
    modelled = np.array([len(traversals.get(sid, ())) * per_hour for sid in ids])
    cost_s = bundle.units.seconds(network.flow_cost.astype(float))
    sumo_s = np.array([np.mean(traversals[sid]) if traversals.get(sid) else np.nan
                       for sid in ids])
    scores = geh(modelled, counted)
    comparable = (cost_s > 0) & ~np.isnan(sumo_s)
    ratio = np.full(len(ids), np.nan)
    ratio[comparable] = sumo_s[comparable] / cost_s[comparable]
    _write_table(bundle.directory / TABLE_FILE, network, counted, modelled, scores, cost_s,
                 sumo_s, ratio)
    share = float(np.mean(scores < GEH_LIMIT))
    time_error = float(np.median(np.abs(ratio[comparable] - 1))) if comparable.any() else None
    summary = {
        "window_s": list(window), "seed": seed, "links": len(ids),
        "geh_below_5": round(share, 4),
        "median_abs_time_error": None if time_error is None else round(time_error, 4),
        "median_time_ratio": None if not comparable.any() else
        round(float(np.median(ratio[comparable])), 4),
        "links_timed": int(comparable.sum()),
        "targets": {"geh_below_5": GEH_SHARE_TARGET, "median_abs_time_error": TIME_ERROR_TARGET},
        "volumes_pass": share >= GEH_SHARE_TARGET,
        "times_pass": time_error is not None and time_error <= TIME_ERROR_TARGET,
        "table": TABLE_FILE, "link_speeds": _link_speeds(bundle),
        **read_statistics(statistics)}
    log.info("validation of %s: GEH<5 on %.1f %% of links, median |time/cost - 1| %s",
             bundle.name, 100 * share, time_error)
    return summary


def _link_speeds(bundle: Bundle) -> str:
    match = bundle.time_match
    if not match:
        return "length / free-flow time (not matched)"
    return f"matched ({match['target']}): {match.get('note', '')}".rstrip(": ")


def _write_table(path: Path, network: RoadNetwork, counted, modelled, scores, cost_s, sumo_s,
                 ratio) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["link", "equilibrium_veh_h", "sumo_veh_h", "geh", "equilibrium_cost_s",
                         "sumo_time_s", "time_ratio"])
        for e in range(network.num_edges):
            writer.writerow([network.edge_label(e), f"{counted[e]:.1f}", f"{modelled[e]:.1f}",
                             f"{scores[e]:.2f}", f"{cost_s[e]:.1f}",
                             "" if np.isnan(sumo_s[e]) else f"{sumo_s[e]:.1f}",
                             "" if np.isnan(ratio[e]) else f"{ratio[e]:.3f}"])
    tmp.replace(path)
