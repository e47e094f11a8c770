"""Background demand assigned to the network's user equilibrium by SUMO's own tools.

Where the network ships its equilibrium (``_flow.tntp``), the bundle's background routes
reproduce it at the demand scale s:

1. *Candidate routes.* duarouter routes the od2trips trips with the equilibrium costs as edge
   weights, randomised by ``--weights.random-factor``, for several seeds. At a user equilibrium
   every used path is a least-cost path under the equilibrium costs (Wardrop's first
   principle), so the candidates hold the equilibrium paths and their near-ties.
2. *Route sampling.* SUMO's ``tools/routeSampler.py`` picks, per demand period, the routes whose
   link counts match s x the equilibrium volumes and whose origin-destination counts match
   s x the trip table (``--optimize full``: a linear programme over the candidates).

Each written vehicle carries ``fromTaz``/``toTaz`` (its origin and destination junctions, SUMO's
``--junction-taz`` zones), so SUMO's rerouting device (``--device.rerouting.with-taz``) can take
it around a closure to its destination junction rather than to a fixed last edge.

Without a flow file the trips stay unrouted: SUMO routes each at insertion on current times.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo import plainxml
from marvel_sumo.sumo.tools import run_script, run_tool

log = logging.getLogger(__name__)

CANDIDATE_SEEDS = 4
RANDOM_FACTOR = 1.5
ROUTES_FILE = "background.rou.xml"


def _zones(network: RoadNetwork, ids: list[str]) -> dict[str, tuple[list[str], list[str]]]:
    """Each zone node as the edge sets routeSampler understands (out-edges, in-edges)."""
    zones = {}
    for z in np.flatnonzero(network.is_zone) if network.is_zone.any() else range(network.num_nodes):
        zones[str(network.node_ids[z])] = ([ids[e] for e in network.out_of(int(z))],
                                           [ids[e] for e in np.flatnonzero(network.head == z)])
    return zones


def _tag_zones(routes: Path, ends: dict[str, tuple[str, str]], vehicle_type: str) -> int:
    """Give every vehicle of ``routes`` its origin/destination junction as fromTaz/toTaz."""
    tree = ET.parse(routes)
    count = 0
    for vehicle in tree.getroot().iter("vehicle"):
        edges = vehicle.find("route").get("edges").split()
        vehicle.set("fromTaz", ends[edges[0]][0])
        vehicle.set("toTaz", ends[edges[-1]][1])
        vehicle.set("type", vehicle_type)
        count += 1
    tmp = routes.with_name(f".{routes.name}.tmp")
    ET.indent(tree)
    tree.write(tmp, encoding="UTF-8", xml_declaration=True)
    tmp.replace(routes)
    return count


def assign_to_flows(network: RoadNetwork, ids: list[str], cost_s: np.ndarray, folder: Path,
                    scale: float, period_s: float, periods: int, seed: int) -> dict:
    """Write ``ROUTES_FILE`` in ``folder`` (which holds net, vtypes and the trips); returns
    what was done, for ``bundle.json``.

    Args:
        cost_s: each edge's equilibrium cost in seconds (the router's weights).
    """
    work = folder / "assign"
    work.mkdir(exist_ok=True)
    intervals = [(k * period_s, (k + 1) * period_s) for k in range(periods)]
    # zone connectors with zero cost still need a positive weight for the router
    cost_s = np.maximum(cost_s, 1e-3)
    plainxml.write_edge_values(work / "equilibrium.weights.xml", "traveltime",
                               [(0.0, periods * period_s)],
                               {ids[e]: float(cost_s[e]) for e in range(network.num_edges)})
    plainxml.write_edge_values(work / "counts.xml", "entered", intervals,
                               {ids[e]: scale * float(network.flow_volume[e])
                                for e in range(network.num_edges)})
    plainxml.write_edge_taz(work / "zones.taz.xml", _zones(network, ids))
    trips = network.trips
    relations = [(str(o), str(d), scale * float(f)) for o, d, f in
                 zip(trips.origin, trips.destination, trips.flow) if o != d and f > 0]
    plainxml.write_taz_relations(work / "od.xml", relations, intervals)
    candidates = []
    for k in range(CANDIDATE_SEEDS):
        out = f"candidates.{k}.rou.xml"
        run_tool("duarouter", ["-n", "../net.net.xml", "--route-files",
                               "../background.trips.xml", "--additional-files",
                               "../vtypes.add.xml", "--junction-taz", "--weight-files",
                               "equilibrium.weights.xml", "--weights.random-factor",
                               f"{RANDOM_FACTOR:g}", "--seed", str(seed + k), "--ignore-errors",
                               "--no-step-log", "--no-warnings", "-o", out], work)
        candidates.append(out)
    said = run_script("routeSampler.py", [
        "-r", ",".join(candidates), "-d", "counts.xml", "-O", "od.xml", "--taz-files",
        "zones.taz.xml", "-o", f"../{ROUTES_FILE}", "--optimize", "full", "--seed", str(seed),
        "--prefix", "bg", "-a", 'departLane="best" departSpeed="max"'], work)
    ends = {}
    for e in range(network.num_edges):
        ends[ids[e]] = (str(network.node_ids[network.tail[e]]),
                        str(network.node_ids[network.head[e]]))
    vehicles = _tag_zones(folder / ROUTES_FILE, ends, "background")
    for name in candidates:  # large, and the sampled routes are what the bundle runs
        (work / name).unlink()
        (work / name.replace(".rou.xml", ".rou.alt.xml")).unlink(missing_ok=True)
    summary = [line for line in said.splitlines() if "GEH<5" in line]
    log.info("routeSampler: %s", summary[-1] if summary else said.splitlines()[-1:])
    return {"method": "routeSampler to _flow.tntp volumes x scale, OD counts x scale; "
                      f"candidates from duarouter on equilibrium costs x random factor "
                      f"{RANDOM_FACTOR:g}, {CANDIDATE_SEEDS} seeds",
            "vehicles": vehicles, "route_sampler": summary}
