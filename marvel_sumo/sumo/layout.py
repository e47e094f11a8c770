"""Node positions in metres for SUMO: projected from lon/lat, scaled if planar, generated if absent.

SUMO takes every link's length from the explicit ``length`` attribute, so positions only shape the
drawing and the junction geometry. They are made plausible anyway: a planar or generated layout is
scaled so that the median straight-line link length equals the median TNTP length in metres, and
no two nodes are closer than ``min_gap`` metres (coincident nodes make netconvert fail).
"""

from __future__ import annotations

import numpy as np
import networkx as nx
from scipy.spatial import cKDTree

from marvel_sumo.errors import InputError
from marvel_sumo.network.road import RoadNetwork

EARTH_RADIUS_M = 6_371_008.8
MIN_GAP_M = 2.0


def project_lonlat(lonlat: np.ndarray) -> np.ndarray:
    """Equirectangular projection around the centroid (metres; error < 0.1 % across a city)."""
    lon, lat = np.radians(lonlat[:, 0]), np.radians(lonlat[:, 1])
    lon0, lat0 = lon.mean(), lat.mean()
    return np.column_stack([(lon - lon0) * np.cos(lat0), lat - lat0]) * EARTH_RADIUS_M


def generated_layout(network: RoadNetwork, seed: int) -> np.ndarray:
    """A seeded force-directed (Fruchterman–Reingold) layout of the undirected link graph."""
    graph = nx.Graph()
    graph.add_nodes_from(range(network.num_nodes))
    graph.add_edges_from(zip(network.tail.tolist(), network.head.tolist()))
    position = nx.spring_layout(graph, seed=seed)
    return np.array([position[i] for i in range(network.num_nodes)], dtype=float)


def scale_to_lengths(xy: np.ndarray, network: RoadNetwork, length_m: np.ndarray) -> np.ndarray:
    """``xy`` scaled so the median straight-line link length is the median length in metres."""
    straight = np.hypot(*(xy[network.head] - xy[network.tail]).T)
    usable = (straight > 0) & (length_m > 0)
    if not usable.any():
        return xy
    return xy * float(np.median(length_m[usable] / straight[usable]))


def spaced(xy: np.ndarray, gap: float = 10 * MIN_GAP_M) -> np.ndarray:
    """``xy`` enlarged, if need be, so the median distance to the nearest node is ``gap``.

    A generated layout only shapes the drawing (lengths are explicit), and links a few metres long
    would crowd the nodes closer than SUMO's junctions allow.
    """
    nearest = cKDTree(xy).query(xy, k=2)[0][:, 1]
    median = float(np.median(nearest)) if len(xy) > 1 else 0.0
    return xy * (gap / median) if 0 < median < gap else xy


def spread_coincident(xy: np.ndarray, min_gap: float = MIN_GAP_M) -> np.ndarray:
    """Move nodes apart until no two are closer than ``min_gap`` (deterministic small offsets)."""
    xy = xy.copy()
    for round_ in range(100):
        pairs = cKDTree(xy).query_pairs(min_gap, output_type="ndarray")
        if len(pairs) == 0:
            return xy
        for k, j in enumerate(np.unique(pairs[:, 1])):
            angle = 2.3999632 * (k + round_)  # golden angle: offsets never line up
            xy[j] += 1.5 * min_gap * np.array([np.cos(angle), np.sin(angle)])
    raise InputError(None, f"could not place the nodes at least {min_gap:g} m apart for SUMO "
                     "(are the link lengths in the units table's unit?)", key="layout")


def node_positions(network: RoadNetwork, length_m: np.ndarray, seed: int = 0
                   ) -> tuple[np.ndarray, str]:
    """Per node index, (x, y) in metres, and how they were obtained."""
    if network.coordinates is not None:
        raw = np.array([network.coordinates[int(n)] for n in network.node_ids], dtype=float)
        if network.coordinate_system == "lonlat":
            xy, how = project_lonlat(raw), "projected from lon/lat (equirectangular)"
        else:
            xy, how = spaced(scale_to_lengths(raw, network, length_m)), \
                "planar, scaled to link lengths"
    else:
        xy = spaced(scale_to_lengths(generated_layout(network, seed), network, length_m))
        how = "generated (force-directed layout scaled to link lengths)"
    return spread_coincident(xy), how
