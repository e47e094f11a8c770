"""TNTP network -> self-contained SUMO bundle (``marvel-sumo convert``), written atomically.

What is written (all in one folder):

- ``plain/net.nod.xml``, ``plain/net.edg.xml``, ``plain/zones.con.xml``: plain XML for netconvert.
  Every link keeps its TNTP length in metres (an explicit ``length`` overrides the geometry);
  ``speed = length / free-flow time``; lanes = capacity / 1800 veh/h, rounded, between 1 and
  :data:`MAX_LANES`. Zone connectors with zero length and time (Berlin) get a nominal
  :data:`CONNECTOR_LENGTH_M` at :data:`~marvel_sumo.sumo.units.ASSUMED_SPEED_MS`. Every turn
  *through* a zone node (TNTP id below the first thru node) is deleted, so a zone is a pure
  source and sink.
- ``net.net.xml``: netconvert's output, with turnarounds everywhere (the graph model allows
  u-turns; by default netconvert leaves them out at geometry-like nodes). Turns of the graph that
  netconvert still did not build are listed in ``bundle.json`` (``missing_turns``); a robot is
  only offered the turns SUMO has.
- ``taz.xml``, ``demand.od.xml``, ``background.trips.xml``: the trip table as junction TAZs and
  ``tazRelation`` counts, turned by od2trips into *unrouted* trips (``fromJunction`` /
  ``toJunction``), so SUMO routes each vehicle at insertion, around closed edges.
- ``vtypes.add.xml``: the ``background`` and ``robot`` vehicle types.
- ``bundle.sumocfg``: ``sumo -c bundle.sumocfg`` runs the background traffic.
- ``bundle.json``: the map between TNTP links and SUMO edges and the units used (last written).

The bundle is built in a temporary sibling folder and renamed into place, so a failed
conversion leaves nothing half-written.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from marvel_sumo.children import staging_dir
from marvel_sumo.errors import InputError
from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo import plainxml
from marvel_sumo.sumo.bundle import (FORMAT, MAP_FILE, Bundle, read_net_connections,
                                    read_net_edges)
from marvel_sumo.sumo.layout import node_positions
from marvel_sumo.sumo.tools import SumoToolError, run_tool
from marvel_sumo.sumo.units import ASSUMED_SPEED_MS, Units, units_for

log = logging.getLogger(__name__)

VEH_PER_LANE_HOUR = 1800.0
MAX_LANES = 3
CONNECTOR_LENGTH_M = 10.0
#: Demand is written for this many trip-table periods, so long episodes keep their traffic.
DEMAND_PERIODS = 2

VEHICLE_TYPES = {
    "background": {"vClass": "passenger", "speedDev": "0.1", "color": "yellow"},
    # Robots drive without driver imperfection; the engine sets each robot's speed factor.
    "robot": {"vClass": "passenger", "speedDev": "0", "sigma": "0", "color": "red"},
}


def link_table(network: RoadNetwork, units: Units) -> dict[str, np.ndarray]:
    """Per edge: SUMO length (m), speed (m/s), lanes, free-flow seconds and the connector flag."""
    seconds = units.seconds(network.free_flow_time.astype(float))
    length = units.metres(network.length.astype(float), network.free_flow_time.astype(float))
    connector = seconds <= 0
    length = np.where(connector, CONNECTOR_LENGTH_M, length)
    length = np.where(length > 0, length, seconds * units.assumed_speed_ms)
    speed = np.where(connector, ASSUMED_SPEED_MS, length / np.where(connector, 1.0, seconds))
    lanes = np.clip(np.rint(network.capacity / VEH_PER_LANE_HOUR), 1, MAX_LANES).astype(int)
    return {"length_m": length, "speed_ms": speed, "lanes": lanes, "free_flow_s": seconds,
            "connector": connector}


def _through_zone_turns(network: RoadNetwork, ids: list[str]) -> list[tuple[str, str]]:
    turns = []
    for z in np.flatnonzero(network.is_zone):
        incoming = np.flatnonzero(network.head == z)
        for a in incoming:
            turns += [(ids[a], ids[b]) for b in network.out_of(int(z))]
    return turns


def _demand(network: RoadNetwork, folder: Path, units: Units, scale: float, seed: int
            ) -> dict:
    trips = network.trips
    nodes = {int(n) for n in network.node_ids}
    if trips is None or scale <= 0:
        return {"scale": scale, "seed": seed, "trips": 0}
    relations = [(str(o), str(d), float(f) * 1.0) for o, d, f in
                 zip(trips.origin, trips.destination, trips.flow)
                 if o != d and f > 0 and int(o) in nodes and int(d) in nodes]
    zones = sorted({r[0] for r in relations} | {r[1] for r in relations}, key=int)
    plainxml.write_taz(folder / "taz.xml", zones)
    period = units.demand_period_s
    plainxml.write_taz_relations(folder / "demand.od.xml", relations,
                                 [(k * period, (k + 1) * period) for k in range(DEMAND_PERIODS)])
    run_tool("od2trips", ["-n", "taz.xml", "--tazrelation-files", "demand.od.xml", "--junctions",
                          "--scale", f"{scale:g}", "--seed", str(seed), "--vtype", "background",
                          "--prefix", "bg", "--departlane", "best", "--departspeed", "max",
                          "--no-step-log", "-o", "background.trips.xml"], folder)
    count = (folder / "background.trips.xml").read_text().count("<trip ")
    return {"scale": scale, "seed": seed, "trips": count, "period_s": period,
            "horizon_s": DEMAND_PERIODS * period, "od_pairs": len(relations)}


def _missing_turns(network: RoadNetwork, net_file: Path, ids: list[str]) -> list[list[str]]:
    """Turns the graph model allows (not through a zone) that netconvert did not build."""
    built = read_net_connections(net_file)
    missing = []
    for a in range(network.num_edges):
        node = int(network.head[a])
        if not network.is_zone[node]:
            missing += [[ids[a], ids[b]] for b in network.out_of(node)
                        if (ids[a], ids[b]) not in built]
    return missing


def _check_net(network: RoadNetwork, net_file: Path, ids: list[str], table: dict) -> None:
    edges = read_net_edges(net_file)
    for e, edge_id in enumerate(ids):
        built = edges.get(edge_id)
        if built is None:
            raise SumoToolError(f"netconvert dropped link {network.edge_label(e)} of "
                                f"{network.name!r}")
        if abs(built["length"] - table["length_m"][e]) > 0.01 + 1e-6 * table["length_m"][e]:
            raise SumoToolError(f"netconvert changed the length of link "
                                f"{network.edge_label(e)}: {built['length']} m, not "
                                f"{table['length_m'][e]:.2f} m")


def _write_bundle(network: RoadNetwork, folder: Path, units: Units, scale: float, seed: int
                  ) -> dict:
    plain = folder / "plain"
    plain.mkdir()
    ids = [network.edge_label(e) for e in range(network.num_edges)]
    table = link_table(network, units)
    xy, layout = node_positions(network, table["length_m"], seed)
    plainxml.write_nodes(plain / "net.nod.xml", ((str(n), x, y) for n, (x, y) in
                                                 zip(network.node_ids, xy)))
    plainxml.write_edges(plain / "net.edg.xml", (
        {"id": ids[e], "from": str(network.node_ids[network.tail[e]]),
         "to": str(network.node_ids[network.head[e]]), "numLanes": table["lanes"][e],
         "speed": table["speed_ms"][e], "length": table["length_m"][e]}
        for e in range(network.num_edges)))
    plainxml.write_deleted_connections(plain / "zones.con.xml",
                                       _through_zone_turns(network, ids))
    run_tool("netconvert", ["--node-files", "plain/net.nod.xml", "--edge-files",
                            "plain/net.edg.xml", "--connection-files", "plain/zones.con.xml",
                            "--no-turnarounds.geometry", "false", "--no-warnings",
                            "--output-file", "net.net.xml"], folder)
    _check_net(network, folder / "net.net.xml", ids, table)
    missing = _missing_turns(network, folder / "net.net.xml", ids)
    if missing:
        log.info("%s: netconvert built no turn for %d of the graph's turns, e.g. %s",
                 network.name, len(missing), missing[0])
    demand = _demand(network, folder, units, scale, seed)
    plainxml.write_vtypes(folder / "vtypes.add.xml", VEHICLE_TYPES)
    files = {"net": "net.net.xml", "vtypes": "vtypes.add.xml", "config": "bundle.sumocfg",
             "nodes": "plain/net.nod.xml", "edges": "plain/net.edg.xml",
             "connections": "plain/zones.con.xml"}
    if demand["trips"]:
        files.update(trips="background.trips.xml", taz="taz.xml", od="demand.od.xml")
    inputs = {"net-file": files["net"], "additional-files": files["vtypes"]}
    if "trips" in files:
        inputs["route-files"] = files["trips"]
    plainxml.write_config(folder / files["config"], inputs, {
        "junction-taz": "true", "time-to-teleport": "-1", "ignore-route-errors": "true"})
    links = {ids[e]: {"sumo": ids[e], "length_m": round(float(table["length_m"][e]), 3),
                      "speed_ms": round(float(table["speed_ms"][e]), 4),
                      "lanes": int(table["lanes"][e]),
                      "free_flow_s": round(float(table["free_flow_s"][e]), 4),
                      "connector": bool(table["connector"][e])}
             for e in range(network.num_edges)}
    return {"format": FORMAT, "network": network.name, "sources": network.sources,
            "units": units.as_dict(), "layout": layout, "demand": demand, "files": files,
            "zones": [int(n) for n in network.node_ids[network.is_zone]],
            "lanes_rule": f"round(capacity / {VEH_PER_LANE_HOUR:g}) in [1, {MAX_LANES}]",
            "connector_length_m": CONNECTOR_LENGTH_M, "missing_turns": missing, "edges": links}


def convert_network(network: RoadNetwork, output: str | Path, demand_scale: float | None = None,
                    seed: int = 0, units: Units | None = None) -> Bundle:
    """Convert ``network`` into a SUMO bundle in ``output`` (replacing a bundle already there).

    Args:
        demand_scale: share of the trip table simulated; default: the units table's value.
        seed: seeds the generated layout (networks without coordinates) and od2trips.
        units: override the units table.
    """
    output = Path(output)
    units = units or units_for(network)
    scale = units.demand_scale if demand_scale is None else float(demand_scale)
    if scale < 0:
        raise InputError(None, f"demand scale must be >= 0, got {scale}", key="demand-scale")
    if output.exists() and any(output.iterdir()) and not (output / MAP_FILE).exists():
        raise InputError(output, "exists and is not a SUMO bundle; choose an empty folder")
    work = staging_dir(output.parent, output.name)  # stale ones of killed runs are removed
    try:
        document = _write_bundle(network, work, units, scale, seed)
        _write_json(work / MAP_FILE, document)
        if output.exists():
            old = output.with_name(f".{output.name}.old.{os.getpid()}")
            output.rename(old)
            work.rename(output)
            shutil.rmtree(old)
        else:
            work.rename(output)
    finally:
        if work.exists():
            shutil.rmtree(work)
    log.info("wrote SUMO bundle of %s to %s (%d background trips)", network.name, output,
             document["demand"]["trips"])
    return Bundle(output, document)


def _write_json(path: Path, document: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(document, indent=1))
    tmp.replace(path)


def fingerprint(network: RoadNetwork, demand_scale: float | None, seed: int) -> str:
    """A digest of the network's data and the conversion options (the bundle cache key)."""
    digest = hashlib.sha256(f"{FORMAT}|{network.name}|{demand_scale}|{seed}".encode())
    links = network.links
    for column in (links.init, links.term, links.capacity, links.length, links.free_flow_time):
        digest.update(np.ascontiguousarray(column).tobytes())
    digest.update(repr(sorted((network.coordinates or {}).items())).encode())
    if network.trips is not None:
        for column in (network.trips.origin, network.trips.destination, network.trips.flow):
            digest.update(np.ascontiguousarray(column).tobytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "marvel_sumo" / "bundles"


def cached_bundle(network: RoadNetwork, demand_scale: float | None = None, seed: int = 0
                  ) -> Bundle:
    """The bundle of ``network`` with these options, converted on first use and cached."""
    folder = cache_dir() / f"{network.name}-{fingerprint(network, demand_scale, seed)}"
    if folder.exists():
        try:
            bundle = Bundle.load(folder)
            missing = [name for name in bundle.document["files"].values()
                       if name and not (folder / name).is_file()]
            if not missing:
                return bundle
            reason = f"missing {', '.join(missing)}"
        except (InputError, KeyError, AttributeError, TypeError) as exc:
            reason = str(exc)
        log.warning("cached bundle %s is damaged (%s); converting again", folder, reason)
        shutil.rmtree(folder)
    # Converting a large network takes a while: say so before the first episode's bar moves.
    with tqdm(total=1, desc=f"converting {network.name} for SUMO (once; cached in {folder})",
              bar_format="{desc}", file=sys.stderr, leave=False):
        return convert_network(network, folder, demand_scale, seed)
