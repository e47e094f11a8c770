"""Writers for the plain XML files SUMO's programs read (nodes, edges, connections, TAZ, demand).

Each writer takes already-converted values (metres, m/s, seconds) and writes one file; the
conversion decisions live in :mod:`marvel_sumo.sumo.convert`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterable


def _write(root: ET.Element, path: Path) -> Path:
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)
    return path


def _num(value: float) -> str:
    return f"{float(value):.3f}"


def write_nodes(path: Path, nodes: Iterable[tuple[str, float, float]]) -> Path:
    """``<nodes>``: one ``<node id x y>`` per (id, x, y), positions in metres."""
    root = ET.Element("nodes")
    for node_id, x, y in nodes:
        ET.SubElement(root, "node", id=node_id, x=_num(x), y=_num(y))
    return _write(root, path)


def write_edges(path: Path, edges: Iterable[dict]) -> Path:
    """``<edges>``: each dict gives id, from, to, numLanes, speed (m/s) and length (m)."""
    root = ET.Element("edges")
    for edge in edges:
        ET.SubElement(root, "edge", id=edge["id"], attrib={
            "from": edge["from"], "to": edge["to"], "numLanes": str(edge["numLanes"]),
            "speed": _num(edge["speed"]), "length": _num(edge["length"])})
    return _write(root, path)


def write_deleted_connections(path: Path, pairs: Iterable[tuple[str, str]]) -> Path:
    """``<connections>`` that delete each (from edge, to edge) turn: no traffic passes there."""
    root = ET.Element("connections")
    for source, target in pairs:
        ET.SubElement(root, "delete", attrib={"from": source, "to": target})
    return _write(root, path)


def write_taz(path: Path, zones: Iterable[str]) -> Path:
    """``<tazs>`` whose every zone is one junction (source and sink), for ``--junctions``."""
    root = ET.Element("tazs")
    for zone in zones:
        taz = ET.SubElement(root, "taz", id=zone)
        ET.SubElement(taz, "tazSource", id=zone, weight="1")
        ET.SubElement(taz, "tazSink", id=zone, weight="1")
    return _write(root, path)


def write_taz_relations(path: Path, relations: list[tuple[str, str, float]],
                        intervals: Iterable[tuple[float, float]]) -> Path:
    """``<data>``: the same ``tazRelation`` counts (vehicles per interval) in every interval."""
    root = ET.Element("data")
    for k, (begin, end) in enumerate(intervals):
        interval = ET.SubElement(root, "interval", id=f"demand{k}", begin=_num(begin),
                                 end=_num(end))
        for origin, destination, count in relations:
            ET.SubElement(interval, "tazRelation", attrib={"from": origin, "to": destination,
                                                            "count": f"{float(count):.6g}"})
    return _write(root, path)


def write_vtypes(path: Path, types: dict[str, dict[str, str]],
                 params: dict[str, dict[str, str]] | None = None) -> Path:
    """``<additional>`` holding one ``<vType>`` per name with the given attributes and
    ``<param>`` children (``params[name]``: key -> value, e.g. device assignment)."""
    root = ET.Element("additional")
    for name, attributes in types.items():
        vtype = ET.SubElement(root, "vType", id=name, attrib=attributes)
        for key, value in (params or {}).get(name, {}).items():
            ET.SubElement(vtype, "param", key=key, value=value)
    return _write(root, path)


def write_edge_data(path: Path, output: str, period: float) -> Path:
    """``<additional>`` asking SUMO for edge data (travel times, counts) every ``period`` s."""
    root = ET.Element("additional")
    ET.SubElement(root, "edgeData", id="edges", file=output, period=_num(period))
    return _write(root, path)


def write_config(path: Path, inputs: dict[str, str], processing: dict[str, str]) -> Path:
    """A ``.sumocfg`` with the given input files and processing options."""
    root = ET.Element("configuration")
    for section, values in (("input", inputs), ("processing", processing),
                            ("report", {"no-step-log": "true"})):
        element = ET.SubElement(root, section)
        for key, value in values.items():
            ET.SubElement(element, key, value=value)
    return _write(root, path)


def write_edge_values(path: Path, attribute: str, intervals: Iterable[tuple[float, float]],
                      values: dict[str, float]) -> Path:
    """``<data>`` edge data: ``attribute`` = value per edge, the same in every interval.

    SUMO reads this shape as weights (``--weight-files``, attribute ``traveltime``) and
    routeSampler as counts (``--edgedata-files``, attribute ``entered``).
    """
    root = ET.Element("data")
    for k, (begin, end) in enumerate(intervals):
        interval = ET.SubElement(root, "interval", id=f"{attribute}{k}", begin=_num(begin),
                                 end=_num(end))
        for edge, value in values.items():
            ET.SubElement(interval, "edge", attrib={"id": edge, attribute: f"{value:.6g}"})
    return _write(root, path)


def write_edge_taz(path: Path, zones: dict[str, tuple[list[str], list[str]]]) -> Path:
    """``<tazs>`` whose zones are edge sets: zone id -> (source edges, sink edges)."""
    root = ET.Element("tazs")
    for zone, (sources, sinks) in zones.items():
        taz = ET.SubElement(root, "taz", id=zone)
        for edge in sources:
            ET.SubElement(taz, "tazSource", id=edge, weight="1")
        for edge in sinks:
            ET.SubElement(taz, "tazSink", id=edge, weight="1")
    return _write(root, path)
