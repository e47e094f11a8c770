"""TNTP network -> self-contained SUMO bundle (``marvel-sumo convert``), written atomically.

Demand and supply are at one scale s (:class:`ConvertOptions`): s x the trip table is simulated
and every link gets ``max(1, round(capacity x s / lane_capacity))`` lanes, so volume/capacity in
SUMO is the network's wherever a link carries a lane or more at that scale. What is written:

- ``plain/net.nod.xml``, ``plain/net.edg.xml``, ``plain/zones.con.xml``: plain XML for netconvert.
  Every link keeps its TNTP length in metres (an explicit ``length`` overrides the geometry);
  ``speed = length / free-flow time``, or matched so SUMO's uncongested times are a target:
  the free-flow times or the equilibrium costs (``--match-times``,
  :mod:`~marvel_sumo.sumo.matchtimes`; with ``equilibrium`` the congestion delay is in the
  speed limits, not in queues). Zone connectors with zero length and time (Berlin)
  get a nominal :data:`CONNECTOR_LENGTH_M` at :data:`~marvel_sumo.sumo.units.ASSUMED_SPEED_MS`.
  Every turn *through* a zone node (TNTP id below the first thru node) is deleted, so a zone is a
  pure source and sink.
- ``net.net.xml``: netconvert's output, with turnarounds everywhere (the graph model allows
  u-turns) and traffic lights where netconvert's ``--tls.guess`` finds a junction needs them.
  Turns of the graph that netconvert did not build are listed in ``bundle.json``
  (``missing_turns``); a robot is only offered the turns SUMO has.
- ``taz.xml``, ``demand.od.xml``, ``background.trips.xml``: the trip table as junction TAZs and
  ``tazRelation`` counts, turned by od2trips into trips between junctions (``fromJunction`` /
  ``toJunction``); ``background.rou.xml``: those trips assigned to the network's equilibrium by
  routeSampler where it has a ``_flow.tntp`` (:mod:`~marvel_sumo.sumo.assign`).
- ``vtypes.add.xml``: the ``background`` and ``robot`` vehicle types.
- ``bundle.sumocfg``: ``sumo -c bundle.sumocfg`` runs the background traffic (finite
  time-to-teleport; the engine counts teleports).
- ``validation.csv`` with ``--validate`` (:mod:`~marvel_sumo.sumo.validate`).
- ``bundle.json``: the options, the map between TNTP links and SUMO edges, the units used and
  the validation summary (last written).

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
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass, replace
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

#: The per-lane capacity lanes are derived at (veh/h), unless ``--lane-capacity`` says otherwise.
VEH_PER_LANE_HOUR = 1800.0
CONNECTOR_LENGTH_M = 10.0
#: Demand is written for this many trip-table periods, so long episodes keep their traffic.
DEMAND_PERIODS = 2
#: Seconds a vehicle may wait at one place before SUMO teleports it (gridlock relief; counted).
TELEPORT_S = 300.0
ASSIGNMENTS = ("auto", "flow", "none")
#: ``--match-times`` values: "none" keeps ``length / free-flow time`` speeds.
TIME_TARGETS = ("none", "free-flow", "equilibrium")

VEHICLE_TYPES = {
    # Background vehicles drive as the TNTP free-flow time assumes: at the limit, without
    # Krauss' dawdling (sigma 0.5 costs ~7 % at low volume) and with little spread in desired
    # speed (on a single lane with no overtaking every slower leader heads a platoon: a
    # speedDev of 0.1 costs another ~7 %; 0.05 costs ~2.5 %).
    "background": {"vClass": "passenger", "speedDev": "0.05", "sigma": "0", "color": "yellow"},
    # Robots drive without driver imperfection; the engine sets each robot's speed factor.
    "robot": {"vClass": "passenger", "speedDev": "0", "sigma": "0", "color": "red"},
}
#: Device parameters per vehicle type. Background vehicles get SUMO's rerouting device from the
#: engine only where their assigned route meets a closure (a device on every vehicle would
#: reroute all of them at insertion and undo the equilibrium assignment).
VEHICLE_PARAMS: dict[str, dict[str, str]] = {}


@dataclass(frozen=True)
class ConvertOptions:
    """How a TNTP network becomes SUMO traffic (all recorded in ``bundle.json``).

    Attributes:
        demand_scale: share s of the trip table simulated; capacities are scaled by s too
            (None: the units table's value).
        seed: seeds the layout, od2trips and the assignment.
        lane_capacity: veh/h per lane; lanes = max(1, round(capacity · s / lane_capacity)).
        signals: let netconvert guess traffic lights where a junction needs them (--tls.guess).
        assignment: "flow" routes the background to the ``_flow.tntp`` equilibrium
            (:mod:`~marvel_sumo.sumo.assign`), "none" leaves unrouted trips, "auto" = "flow"
            where the network has a flow file.
        match_times: set link speeds so SUMO's uncongested robot-type link times (junctions
            included) equal a target (:mod:`~marvel_sumo.sumo.matchtimes`): "free-flow" (the
            free-flow times), "equilibrium" (the ``_flow.tntp`` equilibrium costs; the
            congestion delay then lives in the speed limits, not in queues) or "none"
            (``length / free-flow time``; ``--match-free-flow`` is "free-flow").
        teleport_s: SUMO's --time-to-teleport (seconds; teleports are counted and reported).
        validate: compare the bundle's traffic with the equilibrium (:mod:`~.validate`).
    """

    demand_scale: float | None = None
    seed: int = 0
    lane_capacity: float = VEH_PER_LANE_HOUR
    signals: bool = True
    assignment: str = "auto"
    match_times: str = "none"
    teleport_s: float = TELEPORT_S
    validate: bool = False

    def check(self) -> None:
        if self.demand_scale is not None and self.demand_scale < 0:
            raise InputError(None, f"demand scale must be >= 0, got {self.demand_scale}",
                             key="demand-scale")
        if self.lane_capacity <= 0:
            raise InputError(None, f"lane capacity must be > 0 veh/h, got {self.lane_capacity}",
                             key="lane-capacity")
        if self.assignment not in ASSIGNMENTS:
            raise InputError(None, f"assignment must be one of {ASSIGNMENTS}, got "
                             f"{self.assignment!r}", key="assignment")
        if self.match_times not in TIME_TARGETS:
            raise InputError(None, f"match-times must be one of {TIME_TARGETS}, got "
                             f"{self.match_times!r}", key="match-times")
        if self.teleport_s <= 0:
            raise InputError(None, "time-to-teleport must be > 0 s (teleports are counted)",
                             key="teleport")


def link_table(network: RoadNetwork, units: Units, scale: float = 1.0,
               lane_capacity: float = VEH_PER_LANE_HOUR) -> dict[str, np.ndarray]:
    """Per edge: SUMO length (m), speed (m/s), lanes, free-flow seconds and the connector flag.

    Lanes carry the link's capacity at the demand scale: ``capacity · scale / lane_capacity``,
    rounded, at least one, so volume / capacity in SUMO is the network's.
    """
    seconds = units.seconds(network.free_flow_time.astype(float))
    length = units.metres(network.length.astype(float), network.free_flow_time.astype(float))
    connector = seconds <= 0
    length = np.where(connector, CONNECTOR_LENGTH_M, length)
    length = np.where(length > 0, length, seconds * units.assumed_speed_ms)
    speed = np.where(connector, ASSUMED_SPEED_MS, length / np.where(connector, 1.0, seconds))
    lanes = np.maximum(1, np.rint(network.capacity * scale / lane_capacity)).astype(int)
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


def netconvert(folder: Path, signals: bool) -> Path:
    """Build ``net.net.xml`` in ``folder`` from its ``plain/`` files (turnarounds everywhere:
    the graph model allows u-turns; netconvert leaves them out at geometry-like nodes)."""
    run_tool("netconvert", ["--node-files", "plain/net.nod.xml", "--edge-files",
                            "plain/net.edg.xml", "--connection-files", "plain/zones.con.xml",
                            "--no-turnarounds.geometry", "false", "--tls.guess",
                            "true" if signals else "false", "--no-warnings",
                            "--output-file", "net.net.xml"], folder)
    return folder / "net.net.xml"


def write_edges(network: RoadNetwork, folder: Path, ids: list[str], table: dict) -> None:
    """``plain/net.edg.xml`` from the link table (rewritten when speeds are matched)."""
    plainxml.write_edges(folder / "plain" / "net.edg.xml", (
        {"id": ids[e], "from": str(network.node_ids[network.tail[e]]),
         "to": str(network.node_ids[network.head[e]]), "numLanes": table["lanes"][e],
         "speed": table["speed_ms"][e], "length": table["length_m"][e]}
        for e in range(network.num_edges)))


def _signals(net_file: Path) -> int:
    return sum(1 for _, element in ET.iterparse(net_file) if element.tag == "tlLogic")


def _write_bundle(network: RoadNetwork, folder: Path, units: Units, options: ConvertOptions
                  ) -> dict:
    from marvel_sumo.sumo.assign import ROUTES_FILE, assign_to_flows
    from marvel_sumo.sumo.matchtimes import match_times
    scale, seed = options.demand_scale, options.seed
    plain = folder / "plain"
    plain.mkdir()
    ids = [network.edge_label(e) for e in range(network.num_edges)]
    table = link_table(network, units, scale, options.lane_capacity)
    xy, layout = node_positions(network, table["length_m"], seed)
    plainxml.write_nodes(plain / "net.nod.xml", ((str(n), x, y) for n, (x, y) in
                                                 zip(network.node_ids, xy)))
    write_edges(network, folder, ids, table)
    plainxml.write_deleted_connections(plain / "zones.con.xml",
                                       _through_zone_turns(network, ids))
    plainxml.write_vtypes(folder / "vtypes.add.xml", VEHICLE_TYPES, VEHICLE_PARAMS)
    netconvert(folder, options.signals)
    _check_net(network, folder / "net.net.xml", ids, table)
    speeds = None
    if options.match_times != "none":
        speeds = match_times(network, folder, ids, table, units, options.match_times,
                             options.signals)
    missing = _missing_turns(network, folder / "net.net.xml", ids)
    if missing:
        log.info("%s: netconvert built no turn for %d of the graph's turns, e.g. %s",
                 network.name, len(missing), missing[0])
    demand = _demand(network, folder, units, scale, seed)
    files = {"net": "net.net.xml", "vtypes": "vtypes.add.xml", "config": "bundle.sumocfg",
             "nodes": "plain/net.nod.xml", "edges": "plain/net.edg.xml",
             "connections": "plain/zones.con.xml"}
    assignment = options.assignment
    if assignment == "auto":
        assignment = "flow" if network.flow_volume is not None else "none"
    if assignment == "flow" and network.flow_volume is None:
        raise InputError(network.sources.get("net"), "assignment 'flow' needs the network's "
                         "_flow.tntp (equilibrium volumes)", key="assignment")
    if demand["trips"]:
        files.update(trips="background.trips.xml", taz="taz.xml", od="demand.od.xml")
        if assignment == "flow":
            demand["assignment"] = assign_to_flows(
                network, ids, units.seconds(network.flow_cost.astype(float)), folder, scale,
                units.demand_period_s, DEMAND_PERIODS, seed)
            files["routes"] = ROUTES_FILE
        else:
            demand["assignment"] = {"method": "none: unrouted trips, routed by SUMO at "
                                              "insertion on current travel times"}
    inputs = {"net-file": files["net"], "additional-files": files["vtypes"]}
    if demand["trips"]:
        inputs["route-files"] = files.get("routes", files.get("trips"))
    plainxml.write_config(folder / files["config"], inputs, {
        "junction-taz": "true", "time-to-teleport": f"{options.teleport_s:g}",
        "ignore-route-errors": "true", "device.rerouting.with-taz": "true"})
    links = {ids[e]: {"sumo": ids[e], "length_m": round(float(table["length_m"][e]), 3),
                      "speed_ms": round(float(table["speed_ms"][e]), 4),
                      "lanes": int(table["lanes"][e]),
                      "free_flow_s": round(float(table["free_flow_s"][e]), 4),
                      "connector": bool(table["connector"][e])}
             for e in range(network.num_edges)}
    if speeds is not None:
        for e in range(network.num_edges):
            links[ids[e]]["uncongested_s"] = round(float(speeds["uncongested_s"][e]), 3)
            links[ids[e]]["target_s"] = round(float(speeds["target_s"][e]), 3)
    document = {"format": FORMAT, "network": network.name, "sources": network.sources,
                "units": units.as_dict(), "layout": layout, "demand": demand, "files": files,
                "options": asdict(options), "signals": _signals(folder / "net.net.xml"),
                "zones": [int(n) for n in network.node_ids[network.is_zone]],
                "lanes_rule": f"max(1, round(capacity x {scale:g} / "
                              f"{options.lane_capacity:g}))",
                "connector_length_m": CONNECTOR_LENGTH_M, "missing_turns": missing,
                "edges": links}
    if speeds is not None:  # bundles before --match-times had "free_flow_match" (Bundle reads it)
        document["time_match"] = speeds["summary"]
    return document


def convert_network(network: RoadNetwork, output: str | Path, demand_scale: float | None = None,
                    seed: int = 0, units: Units | None = None,
                    options: ConvertOptions | None = None) -> Bundle:
    """Convert ``network`` into a SUMO bundle in ``output`` (replacing a bundle already there).

    Args:
        demand_scale: share of the trip table simulated; default: the units table's value.
        seed: seeds the generated layout (networks without coordinates) and od2trips.
        units: override the units table.
        options: the remaining conversion options (``demand_scale`` and ``seed`` win).
    """
    output = Path(output)
    units = units or units_for(network)
    options = replace(options or ConvertOptions(), seed=seed, demand_scale=float(
        units.demand_scale if demand_scale is None else demand_scale))
    options.check()
    if output.exists() and any(output.iterdir()) and not (output / MAP_FILE).exists():
        raise InputError(output, "exists and is not a SUMO bundle; choose an empty folder")
    work = staging_dir(output.parent, output.name)  # stale ones of killed runs are removed
    try:
        document = _write_bundle(network, work, units, options)
        if options.validate:
            from marvel_sumo.sumo.validate import validate_bundle
            document["validation"] = validate_bundle(Bundle(work.resolve(), document), network)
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
    return Bundle(output.resolve(), document)


def _write_json(path: Path, document: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(document, indent=1))
    tmp.replace(path)


def fingerprint(network: RoadNetwork, demand_scale: float | None, seed: int,
                options: ConvertOptions | None = None) -> str:
    """A digest of the network's data and the conversion options (the bundle cache key)."""
    digest = hashlib.sha256(f"{FORMAT}|{network.name}|{demand_scale}|{seed}|{options}".encode())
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


def cached_bundle(network: RoadNetwork, demand_scale: float | None = None, seed: int = 0,
                  options: ConvertOptions | None = None) -> Bundle:
    """The bundle of ``network`` with these options, converted on first use and cached."""
    folder = cache_dir() / f"{network.name}-{fingerprint(network, demand_scale, seed, options)}"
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
        return convert_network(network, folder, demand_scale, seed, options=options)
