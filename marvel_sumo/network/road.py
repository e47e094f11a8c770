"""`RoadNetwork`: the directed road graph every other layer shares.

Nodes are indexed ``0..N-1`` in increasing TNTP id; ``node_ids[i]`` is the TNTP id of node ``i``.
Edges are indexed ``0..E-1`` in the order of the ``_net.tntp`` rows. Only nodes that some link
uses are nodes of the network (Winnipeg declares 1052 and uses 1040); ``declared_nodes`` keeps the
file's own count.

Zones (TNTP ids below ``first_thru_node``) are sources and sinks only: no path passes *through* a
zone. :attr:`RoadNetwork.through_edge` marks the edges a path may take after its first step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import networkx as nx
import numpy as np

from marvel_sumo.errors import TNTPError
from marvel_sumo.network import tntp


@dataclass(frozen=True, eq=False)
class RoadNetwork:
    """A TNTP network as arrays (one entry per edge) plus optional coordinates and demand.

    Args:
        name: the network's name (its folder or file stem).
        links: the link table as read from ``_net.tntp``.
        coordinates: TNTP node id -> (x, y); lon/lat or planar, see ``coordinate_system``.
        coordinate_system: ``"lonlat"``, ``"planar"`` or ``None`` when there are no coordinates.
        trips: the OD demand table, if the network has one.
        flow_cost: the equilibrium cost per edge (``_flow.tntp``), if there is one.
        flow_volume: the equilibrium volume per edge, if there is one.
        sources: which files the network was read from (kind -> path).
    """

    name: str
    links: tntp.LinkTable
    coordinates: dict[int, tuple[float, float]] | None = None
    coordinate_system: str | None = None
    trips: tntp.TripTable | None = None
    flow_cost: np.ndarray | None = None
    flow_volume: np.ndarray | None = None
    sources: dict[str, str] = field(default_factory=dict)

    # -- nodes -------------------------------------------------------------------------------
    @cached_property
    def node_ids(self) -> np.ndarray:
        return np.unique(np.concatenate([self.links.init, self.links.term]))

    @cached_property
    def _index(self) -> dict[int, int]:
        return {int(node): i for i, node in enumerate(self.node_ids)}

    @property
    def num_nodes(self) -> int:
        return len(self.node_ids)

    @property
    def num_edges(self) -> int:
        return len(self.links.init)

    @property
    def declared_nodes(self) -> int:
        return self.links.nodes

    @property
    def zones(self) -> int:
        return self.links.zones

    @property
    def first_thru_node(self) -> int:
        return self.links.first_thru_node

    def index(self, node_id: int) -> int:
        """The index of TNTP node ``node_id``; ``KeyError`` names the id if it is not used."""
        try:
            return self._index[int(node_id)]
        except KeyError:
            raise KeyError(f"node {node_id} is not a node of network {self.name!r}") from None

    @cached_property
    def is_zone(self) -> np.ndarray:
        """Per node: True for TNTP zones (ids below the first thru node)."""
        return self.node_ids < self.first_thru_node

    @cached_property
    def zone_nodes(self) -> np.ndarray:
        """Indices of the zone nodes (all nodes when every node is a zone, as in SiouxFalls)."""
        zones = np.flatnonzero(self.node_ids <= self.zones)
        return zones if len(zones) else np.arange(self.num_nodes)

    # -- edges -------------------------------------------------------------------------------
    @cached_property
    def tail(self) -> np.ndarray:
        return np.fromiter((self._index[int(u)] for u in self.links.init), np.int64,
                           self.num_edges)

    @cached_property
    def head(self) -> np.ndarray:
        return np.fromiter((self._index[int(v)] for v in self.links.term), np.int64,
                           self.num_edges)

    @cached_property
    def through_edge(self) -> np.ndarray:
        """Per edge: True when a path may use it past its first step (its tail is no zone)."""
        return ~self.is_zone[self.tail]

    @cached_property
    def _edge_lookup(self) -> dict[tuple[int, int], int]:
        return {(int(u), int(v)): e for e, (u, v) in enumerate(zip(self.tail, self.head))}

    def edge(self, u: int, v: int) -> int:
        """The index of the edge from node index ``u`` to node index ``v``."""
        try:
            return self._edge_lookup[(u, v)]
        except KeyError:
            raise KeyError(f"no edge {self.node_ids[u]}->{self.node_ids[v]} in {self.name!r}"
                           ) from None

    def edge_by_ids(self, u_id: int, v_id: int) -> int:
        """The index of the edge between two TNTP node ids."""
        return self.edge(self.index(u_id), self.index(v_id))

    def edge_label(self, e: int) -> str:
        """``"u-v"`` in TNTP ids, the key scenario files use for an edge."""
        return f"{self.node_ids[self.tail[e]]}-{self.node_ids[self.head[e]]}"

    @cached_property
    def out_ptr(self) -> np.ndarray:
        """CSR row pointer: the out-edges of node ``u`` are ``out_edges[out_ptr[u]:out_ptr[u+1]]``."""
        counts = np.bincount(self.tail, minlength=self.num_nodes)
        return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    @cached_property
    def out_edges(self) -> np.ndarray:
        """Edge indices sorted by tail (stable, so each node's edges keep file order)."""
        return np.argsort(self.tail, kind="stable").astype(np.int64)

    def out_of(self, u: int) -> np.ndarray:
        """The out-edge indices of node index ``u``."""
        return self.out_edges[self.out_ptr[u]:self.out_ptr[u + 1]]

    @cached_property
    def free_flow_time(self) -> np.ndarray:
        return self.links.free_flow_time

    @cached_property
    def length(self) -> np.ndarray:
        return self.links.length

    @cached_property
    def capacity(self) -> np.ndarray:
        return self.links.capacity

    def to_networkx(self, weight: np.ndarray | None = None) -> nx.DiGraph:
        """A networkx view (node indices, ``edge`` and ``weight`` attributes) for clarity code."""
        weight = self.free_flow_time if weight is None else weight
        graph = nx.DiGraph()
        graph.add_nodes_from(range(self.num_nodes))
        graph.add_edges_from((int(u), int(v), {"edge": e, "weight": float(weight[e])})
                             for e, (u, v) in enumerate(zip(self.tail, self.head)))
        return graph


def _guess_coordinate_system(coordinates: dict[int, tuple[float, float]]) -> str:
    """lon/lat when every point is a plausible degree pair away from (0, 0) within a few degrees.

    Berlin's node files hold small planar numbers (around 1.0) that would pass as degrees near the
    null island; those, and anything in metres, are planar.
    """
    xy = np.asarray(list(coordinates.values()), dtype=float)
    in_range = np.all(np.abs(xy[:, 0]) <= 180) and np.all(np.abs(xy[:, 1]) <= 90)
    compact = np.ptp(xy[:, 0]) < 5 and np.ptp(xy[:, 1]) < 5
    away_from_origin = np.abs(xy).mean() > 5
    return "lonlat" if in_range and compact and away_from_origin else "planar"


def _one(directory: Path, patterns: tuple[str, ...]) -> Path | None:
    for pattern in patterns:
        found = sorted(directory.glob(pattern))
        if found:
            return found[0]
    return None


def load_network(path: str | Path) -> RoadNetwork:
    """Read a network from a folder holding ``*_net.tntp`` (and siblings) or from that file.

    Siblings found next to the net file: ``*_node.tntp`` or a nodes GeoJSON (coordinates),
    ``*_trips.tntp`` (demand) and ``*_flow.tntp`` (equilibrium costs).
    """
    path = Path(path)
    if path.is_dir():
        net_file = _one(path, ("*_net.tntp",))
        if net_file is None:
            raise TNTPError(path, "no '*_net.tntp' file in this folder")
        others = sorted(f.name for f in path.glob("*_net.tntp"))
        if len(others) > 1:
            raise TNTPError(path, f"holds {len(others)} '*_net.tntp' files ({', '.join(others)}); "
                            "name the one to use")
        directory = path
    elif path.is_file():
        net_file, directory = path, path.parent
    else:
        raise TNTPError(path, "no such file or folder")
    stem = net_file.name[: -len("_net.tntp")] if net_file.name.endswith("_net.tntp") else \
        net_file.stem
    links = tntp.read_net(net_file)
    sources = {"net": str(net_file)}

    node_file = _one(directory, (f"{stem}_node.tntp", "*_node.tntp", "*nodes.geojson",
                                 "*Coordinates.geojson"))
    coordinates = coordinate_system = None
    if node_file is not None:
        coordinates = tntp.read_nodes(node_file)
        coordinate_system = _guess_coordinate_system(coordinates)
        sources["node"] = str(node_file)

    trips = None
    trips_file = _one(directory, (f"{stem}_trips.tntp", "*_trips.tntp"))
    if trips_file is not None:
        trips = tntp.read_trips(trips_file)
        sources["trips"] = str(trips_file)

    network = RoadNetwork(name=directory.name if path.is_dir() else stem, links=links,
                          coordinates=coordinates, coordinate_system=coordinate_system,
                          trips=trips, sources=sources)
    if coordinates is not None:
        missing = [int(n) for n in network.node_ids if int(n) not in coordinates]
        if missing:
            raise TNTPError(node_file, f"no coordinates for {len(missing)} nodes used by links, "
                            f"e.g. node {missing[0]}")

    flow_file = _one(directory, (f"{stem}_flow.tntp", "*_flow.tntp"))
    if flow_file is not None:
        flows = tntp.read_flow(flow_file)
        cost = np.full(network.num_edges, np.nan)
        volume = np.full(network.num_edges, np.nan)
        lookup = {(int(u), int(v)): e for e, (u, v) in enumerate(zip(links.init, links.term))}
        for row, (u, v) in enumerate(zip(flows.init, flows.term)):
            e = lookup.get((int(u), int(v)))
            if e is None:
                raise TNTPError(flow_file, f"flow for link {u}->{v}, which the net file does not "
                                "have", line=row + 2)
            cost[e], volume[e] = flows.cost[row], flows.volume[row]
        if np.isnan(cost).any():
            first = int(np.flatnonzero(np.isnan(cost))[0])
            raise TNTPError(flow_file, f"no flow row for link {network.edge_label(first)}")
        network = RoadNetwork(name=network.name, links=links, coordinates=coordinates,
                              coordinate_system=coordinate_system, trips=trips, flow_cost=cost,
                              flow_volume=volume, sources={**sources, "flow": str(flow_file)})
    return network
