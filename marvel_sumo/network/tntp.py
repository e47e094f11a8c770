"""Readers and writers for the TNTP formats of the TransportationNetworks repository.

Formats (https://github.com/bstabler/TransportationNetworks):

- ``*_net.tntp``: metadata tags ``<NAME> value`` up to ``<END OF METADATA>``, a column line starting
  with ``~``, then one link a row: ``init term capacity length free_flow_time b power speed toll
  type ;``. Real files lead rows with a tab, end them with ``;``, and may follow tags with tabs.
- ``*_node.tntp``: a header ``Node X Y ;`` then ``id x y ;`` rows; or a GeoJSON FeatureCollection of
  points whose properties carry ``id``.
- ``*_trips.tntp``: metadata, then ``Origin k`` blocks of ``dest : flow;`` entries.
- ``*_flow.tntp``: a header ``From To Volume Cost`` then one row a link.

Every problem raises :class:`~marvel_sumo.errors.TNTPError` naming the file, the line and the
reason; nothing here returns a partly read network.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marvel_sumo.atomic import write_text
from marvel_sumo.errors import TNTPError

LINK_COLUMNS = ("init_node", "term_node", "capacity", "length", "free_flow_time", "b", "power",
                "speed", "toll", "link_type")
_TAG = re.compile(r"^\s*<([^>]+)>\s*(.*?)\s*$")
_TRIP_ENTRY = re.compile(r"(\d+)\s*:\s*([^;\s]+)\s*;?")
#: Link capacity, length and free-flow time above this are refused: sums of them overflow.
VALUE_LIMIT = 1e9
_ORIGIN = re.compile(r"^\s*Origin\s+(\d+)\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class LinkTable:
    """The rows of a ``_net.tntp`` file, one array a column (``init``/``term`` are TNTP node ids)."""

    zones: int
    nodes: int
    first_thru_node: int
    init: np.ndarray
    term: np.ndarray
    capacity: np.ndarray
    length: np.ndarray
    free_flow_time: np.ndarray
    b: np.ndarray
    power: np.ndarray
    speed: np.ndarray
    toll: np.ndarray
    link_type: np.ndarray


@dataclass(frozen=True)
class TripTable:
    """An origin–destination demand table between zones (TNTP zone ids)."""

    zones: int
    origin: np.ndarray
    destination: np.ndarray
    flow: np.ndarray

    @property
    def total(self) -> float:
        return float(self.flow.sum())


@dataclass(frozen=True)
class FlowTable:
    """The user-equilibrium solution: volume and cost per link (keyed by TNTP ids)."""

    init: np.ndarray
    term: np.ndarray
    volume: np.ndarray
    cost: np.ndarray


def _read_lines(path: Path) -> list[str]:
    try:
        text = path.read_text(encoding="utf-8-sig", errors="replace")
    except OSError as exc:
        raise TNTPError(path, f"cannot read: {exc.strerror or exc}") from None
    if not text.strip():
        raise TNTPError(path, "the file is empty")
    return text.splitlines()


def _split_metadata(path: Path, lines: list[str]) -> tuple[dict[str, tuple[str, int]], int]:
    """Return ``{TAG: (value, line_number)}`` and the index of the first line after the metadata."""
    meta: dict[str, tuple[str, int]] = {}
    for index, raw in enumerate(lines):
        match = _TAG.match(raw)
        if not match:
            if raw.strip():
                raise TNTPError(path, "expected a metadata tag like '<NUMBER OF NODES> 24' before "
                                "'<END OF METADATA>'", line=index + 1)
            continue
        tag = match.group(1).strip().upper()
        if tag == "END OF METADATA":
            return meta, index + 1
        if tag in meta:
            raise TNTPError(path, f"metadata tag <{tag}> appears twice (first on line "
                            f"{meta[tag][1]})", line=index + 1)
        meta[tag] = (match.group(2).strip(), index + 1)
    raise TNTPError(path, "no '<END OF METADATA>' tag")


def _meta_int(path: Path, meta: dict[str, tuple[str, int]], tag: str, default: int | None = None
              ) -> int:
    if tag not in meta:
        if default is not None:
            return default
        raise TNTPError(path, f"missing metadata tag <{tag}>")
    value, line = meta[tag]
    try:
        number = float(value)
    except ValueError:
        raise TNTPError(path, f"<{tag}> must be a number, got {value!r}", line=line) from None
    if number != int(number) or number < 0:
        raise TNTPError(path, f"<{tag}> must be a non-negative whole number, got {value!r}",
                        line=line)
    return int(number)


def _number(path: Path, line: int, column: str, token: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise TNTPError(path, f"column '{column}' is not a number: {token!r}", line=line) from None
    if not math.isfinite(value):
        raise TNTPError(path, f"column '{column}' is not finite: {token!r}", line=line)
    return value


def _row_fields(raw: str) -> list[str]:
    return raw.strip().rstrip(";").split()


def read_net(path: str | Path) -> LinkTable:
    """Read a ``_net.tntp`` file and validate it against its own metadata."""
    path = Path(path)
    lines = _read_lines(path)
    meta, start = _split_metadata(path, lines)
    nodes = _meta_int(path, meta, "NUMBER OF NODES")
    links = _meta_int(path, meta, "NUMBER OF LINKS")
    zones = _meta_int(path, meta, "NUMBER OF ZONES", default=0)
    first_thru = _meta_int(path, meta, "FIRST THRU NODE", default=1)
    if zones > nodes:
        raise TNTPError(path, f"<NUMBER OF ZONES> {zones} exceeds <NUMBER OF NODES> {nodes}",
                        line=meta["NUMBER OF ZONES"][1])
    if first_thru > nodes + 1:
        raise TNTPError(path, f"<FIRST THRU NODE> {first_thru} exceeds <NUMBER OF NODES> {nodes}",
                        line=meta.get("FIRST THRU NODE", ("", None))[1])
    rows: list[list[float]] = []
    seen: dict[tuple[int, int], int] = {}
    for index in range(start, len(lines)):
        raw = lines[index]
        number = index + 1
        stripped = raw.strip()
        if not stripped or stripped.startswith("~") or stripped == ";":
            continue
        fields = _row_fields(raw)
        if len(fields) != len(LINK_COLUMNS):
            raise TNTPError(path, f"expected {len(LINK_COLUMNS)} fields "
                            f"({' '.join(LINK_COLUMNS)}), found {len(fields)}", line=number)
        values = [_number(path, number, name, token) for name, token in zip(LINK_COLUMNS, fields)]
        init, term = values[0], values[1]
        for name, node in (("init_node", init), ("term_node", term)):
            if node != int(node) or not 1 <= node <= nodes:
                raise TNTPError(path, f"{name} {fields[LINK_COLUMNS.index(name)]} is not a "
                                f"declared node (1..{nodes})", line=number)
        for name in ("capacity", "length", "free_flow_time"):
            if values[LINK_COLUMNS.index(name)] < 0:
                raise TNTPError(path, f"negative {name}: {fields[LINK_COLUMNS.index(name)]}",
                                line=number)
            if values[LINK_COLUMNS.index(name)] > VALUE_LIMIT:
                raise TNTPError(path, f"{name} {fields[LINK_COLUMNS.index(name)]} is above "
                                f"{VALUE_LIMIT:g} (sums of such values overflow)", line=number)
        if init == term:
            raise TNTPError(path, f"link {int(init)}->{int(term)} is a self-loop", line=number)
        key = (int(init), int(term))
        if key in seen:
            raise TNTPError(path, f"duplicate link {key[0]}->{key[1]} (first on line "
                            f"{seen[key]})", line=number)
        seen[key] = number
        rows.append(values)
    if not rows:
        raise TNTPError(path, "no link rows after the metadata")
    if len(rows) != links:
        raise TNTPError(path, f"<NUMBER OF LINKS> says {links} but the file has {len(rows)} "
                        "link rows", line=meta["NUMBER OF LINKS"][1])
    table = np.asarray(rows, dtype=float)
    columns = {name: table[:, i] for i, name in enumerate(LINK_COLUMNS)}
    return LinkTable(zones=zones, nodes=nodes, first_thru_node=first_thru,
                     init=columns["init_node"].astype(np.int64),
                     term=columns["term_node"].astype(np.int64),
                     capacity=columns["capacity"], length=columns["length"],
                     free_flow_time=columns["free_flow_time"], b=columns["b"],
                     power=columns["power"], speed=columns["speed"], toll=columns["toll"],
                     link_type=columns["link_type"].astype(np.int64))


def read_nodes(path: str | Path) -> dict[int, tuple[float, float]]:
    """Read node coordinates from a ``_node.tntp`` table or a GeoJSON point collection."""
    path = Path(path)
    if path.suffix.lower() in (".geojson", ".json"):
        return _read_geojson_nodes(path)
    lines = _read_lines(path)
    coordinates: dict[int, tuple[float, float]] = {}
    for index, raw in enumerate(lines):
        fields = _row_fields(raw)
        if not fields:
            continue
        if index == 0 and not fields[0].lstrip("-").replace(".", "", 1).isdigit():
            continue  # the header line ("Node X Y ;")
        if len(fields) < 3:
            raise TNTPError(path, f"expected 'node x y', found {len(fields)} fields",
                            line=index + 1)
        node = _number(path, index + 1, "node", fields[0])
        if node != int(node) or node < 1:
            raise TNTPError(path, f"node id must be a positive whole number: {fields[0]!r}",
                            line=index + 1)
        if int(node) in coordinates:
            raise TNTPError(path, f"node {int(node)} listed twice", line=index + 1)
        coordinates[int(node)] = (_number(path, index + 1, "x", fields[1]),
                                  _number(path, index + 1, "y", fields[2]))
    if not coordinates:
        raise TNTPError(path, "no node rows")
    return coordinates


def _read_geojson_nodes(path: Path) -> dict[int, tuple[float, float]]:
    try:
        document = json.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, json.JSONDecodeError) as exc:
        line = getattr(exc, "lineno", None)
        raise TNTPError(path, f"not readable GeoJSON: {exc}", line=line) from None
    features = document.get("features") if isinstance(document, dict) else None
    if not isinstance(features, list) or not features:
        raise TNTPError(path, "GeoJSON has no 'features' list", key="features")
    coordinates: dict[int, tuple[float, float]] = {}
    for number, feature in enumerate(features):
        try:
            node = int(feature["properties"]["id"])
            x, y = feature["geometry"]["coordinates"][:2]
            coordinates[node] = (float(x), float(y))
        except (KeyError, TypeError, ValueError, IndexError):
            raise TNTPError(path, "feature is not a point with an integer 'id' property",
                            key=f"features[{number}]") from None
    return coordinates


def read_trips(path: str | Path) -> TripTable:
    """Read a ``_trips.tntp`` demand table; zero entries are dropped."""
    path = Path(path)
    lines = _read_lines(path)
    meta, start = _split_metadata(path, lines)
    zones = _meta_int(path, meta, "NUMBER OF ZONES")
    origins: list[int] = []
    destinations: list[int] = []
    flows: list[float] = []
    origin: int | None = None
    origin_lines: dict[int, int] = {}
    pair_lines: dict[tuple[int, int], int] = {}
    for index in range(start, len(lines)):
        raw = lines[index]
        number = index + 1
        if not raw.strip():
            continue
        match = _ORIGIN.match(raw)
        if match:
            origin = int(match.group(1))
            if not 1 <= origin <= zones:
                raise TNTPError(path, f"origin {origin} is not a zone (1..{zones})", line=number)
            if origin in origin_lines:
                raise TNTPError(path, f"'Origin {origin}' repeated (first on line "
                                f"{origin_lines[origin]})", line=number)
            origin_lines[origin] = number
            continue
        if origin is None:
            raise TNTPError(path, "demand entries before any 'Origin k' line", line=number)
        entries = _TRIP_ENTRY.findall(raw)
        leftover = _TRIP_ENTRY.sub("", raw).strip(" \t;")
        if not entries or leftover:
            raise TNTPError(path, f"expected 'destination : flow;' entries, found {raw.strip()!r}",
                            line=number)
        for dest_token, flow_token in entries:
            destination = int(dest_token)
            if not 1 <= destination <= zones:
                raise TNTPError(path, f"destination {destination} is not a zone (1..{zones})",
                                line=number)
            if (origin, destination) in pair_lines:
                raise TNTPError(path, f"demand {origin}->{destination} given twice (first on "
                                f"line {pair_lines[origin, destination]})", line=number)
            pair_lines[origin, destination] = number
            flow = _number(path, number, "flow", flow_token)
            if flow < 0:
                raise TNTPError(path, f"negative demand {flow_token}", line=number)
            if flow > 0:
                origins.append(origin)
                destinations.append(destination)
                flows.append(flow)
    table = TripTable(zones=zones, origin=np.asarray(origins, dtype=np.int64),
                      destination=np.asarray(destinations, dtype=np.int64),
                      flow=np.asarray(flows, dtype=float))
    if "TOTAL OD FLOW" in meta:
        declared_text, line = meta["TOTAL OD FLOW"]
        declared = _number(path, line, "TOTAL OD FLOW", declared_text)
        if not math.isclose(declared, table.total, rel_tol=1e-3, abs_tol=1.0):
            raise TNTPError(path, f"<TOTAL OD FLOW> says {declared} but the entries sum to "
                            f"{table.total:.3f}", line=line)
    return table


def read_flow(path: str | Path) -> FlowTable:
    """Read a ``_flow.tntp`` equilibrium solution (volume and cost per link)."""
    path = Path(path)
    lines = _read_lines(path)
    rows: list[list[float]] = []
    seen: dict[tuple[float, float], int] = {}
    for index, raw in enumerate(lines):
        fields = _row_fields(raw)
        if not fields:
            continue
        if index == 0 and fields[0].lower() == "from":
            continue
        if len(fields) != 4:
            raise TNTPError(path, f"expected 4 fields (from to volume cost), found {len(fields)}",
                            line=index + 1)
        values = [_number(path, index + 1, name, token)
                  for name, token in zip(("from", "to", "volume", "cost"), fields)]
        if values[3] < 0:
            raise TNTPError(path, f"negative cost {fields[3]}", line=index + 1)
        key = (values[0], values[1])
        if key in seen:
            raise TNTPError(path, f"link {fields[0]}->{fields[1]} listed twice (first on line "
                            f"{seen[key]})", line=index + 1)
        seen[key] = index + 1
        rows.append(values)
    if not rows:
        raise TNTPError(path, "no flow rows")
    table = np.asarray(rows, dtype=float)
    return FlowTable(init=table[:, 0].astype(np.int64), term=table[:, 1].astype(np.int64),
                     volume=table[:, 2], cost=table[:, 3])


def _atomic_write(path: Path, text: str) -> None:
    write_text(path, text)


def _format(value: float) -> str:
    value = float(value)
    return repr(value) if value != int(value) else str(int(value))


def write_net(path: str | Path, table: LinkTable) -> None:
    """Write a link table in the ``_net.tntp`` format (readable by :func:`read_net`)."""
    out = [f"<NUMBER OF ZONES> {table.zones}", f"<NUMBER OF NODES> {table.nodes}",
           f"<FIRST THRU NODE> {table.first_thru_node}", f"<NUMBER OF LINKS> {len(table.init)}",
           "<END OF METADATA>", "", "", "~\t" + "\t".join(LINK_COLUMNS) + "\t;"]
    columns = [table.init, table.term, table.capacity, table.length, table.free_flow_time,
               table.b, table.power, table.speed, table.toll, table.link_type]
    for row in zip(*columns):
        out.append("\t" + "\t".join(_format(v) for v in row) + "\t;")
    _atomic_write(Path(path), "\n".join(out) + "\n")


def write_nodes(path: str | Path, coordinates: dict[int, tuple[float, float]]) -> None:
    """Write coordinates as a ``_node.tntp`` table."""
    out = ["Node\tX\tY\t;"]
    out += [f"{node}\t{float(x)!r}\t{float(y)!r}\t;" for node, (x, y) in sorted(coordinates.items())]
    _atomic_write(Path(path), "\n".join(out) + "\n")


def write_trips(path: str | Path, trips: TripTable) -> None:
    """Write a demand table in the ``_trips.tntp`` format."""
    out = [f"<NUMBER OF ZONES> {trips.zones}", f"<TOTAL OD FLOW> {float(trips.total)!r}",
           "<END OF METADATA>", ""]
    for origin in np.unique(trips.origin):
        mask = trips.origin == origin
        out.append(f"Origin\t{int(origin)}")
        entries = [f"{int(d)} : {float(f)!r};" for d, f in zip(trips.destination[mask], trips.flow[mask])]
        for start in range(0, len(entries), 5):
            out.append("    " + "    ".join(entries[start:start + 5]))
        out.append("")
    _atomic_write(Path(path), "\n".join(out) + "\n")


def write_flow(path: str | Path, flows: FlowTable) -> None:
    """Write an equilibrium solution in the ``_flow.tntp`` format."""
    out = ["From \tTo \tVolume \tCost "]
    out += [f"{int(i)} \t{int(j)} \t{float(v)!r} \t{float(c)!r} "
            for i, j, v, c in zip(flows.init, flows.term, flows.volume, flows.cost)]
    _atomic_write(Path(path), "\n".join(out) + "\n")
