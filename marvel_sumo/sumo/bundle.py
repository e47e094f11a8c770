"""A SUMO bundle on disk: the files `convert` writes and the map between TNTP links and SUMO edges.

``bundle.json`` (written last, so its presence means the bundle is complete) holds the units
used, the layout method, the demand options, the file names and, per TNTP link ``"u-v"``, the SUMO
edge id, its length (m), speed (m/s), lane count and whether it is a zero-length zone connector
given a nominal length, and (``time_match``) how link speeds were matched to a time target.
"""

from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from marvel_sumo.errors import InputError
from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.sumo.units import Units

MAP_FILE = "bundle.json"
FORMAT = 3


@dataclass(frozen=True, eq=False)
class Bundle:
    """A converted network, read from ``directory``."""

    directory: Path
    document: dict

    @classmethod
    def load(cls, directory: str | Path) -> "Bundle":
        directory = Path(directory).resolve()  # SUMO runs elsewhere (temporary folders)
        path = directory / MAP_FILE
        try:
            document = json.loads(path.read_text())
        except FileNotFoundError:
            raise InputError(directory, f"not a SUMO bundle (no {MAP_FILE}); make one with "
                             "'marvel-sumo convert NETWORK -o DIR'") from None
        except json.JSONDecodeError as exc:
            raise InputError(path, f"not valid JSON: {exc}") from None
        if document.get("format") != FORMAT:
            raise InputError(path, f"bundle format {document.get('format')!r}, expected "
                             f"{FORMAT}; convert the network again", key="format")
        return cls(directory, document)

    @property
    def name(self) -> str:
        return self.document["network"]

    @cached_property
    def identity(self) -> str:
        """A digest of what makes this bundle's traffic: its network, options, demand and every
        link as built (calibrations and warm states name the bundle they were made in)."""
        keys = ("format", "network", "options", "demand", "edges", "free_flow_match")
        named = {k: self.document.get(k) for k in keys}
        if "time_match" in self.document:  # absent from older bundles: their identity stays
            named["time_match"] = self.document["time_match"]
        digest = hashlib.sha256(json.dumps(named, sort_keys=True).encode())
        for kind in ("net", "vtypes", "routes", "trips"):  # what SUMO actually loads
            path = self.file(kind)
            if path is not None and path.exists():
                digest.update(path.read_bytes())
        return digest.hexdigest()[:16]

    @property
    def time_match(self) -> dict | None:
        """How link speeds were matched (``convert --match-times``): the summary with its
        ``target`` ("free-flow" or "equilibrium"), or None. Bundles written before the option
        had a ``free_flow_match`` summary, read here as target "free-flow"."""
        if self.document.get("time_match"):
            return self.document["time_match"]
        old = self.document.get("free_flow_match")
        return {"target": "free-flow", **old} if old else None

    @cached_property
    def units(self) -> Units:
        return Units(**self.document["units"])

    def file(self, kind: str) -> Path | None:
        """The bundle's file of ``kind`` (net, vtypes, trips, config, ...) or None if absent."""
        name = self.document["files"].get(kind)
        return self.directory / name if name else None

    @property
    def links(self) -> dict[str, dict]:
        return self.document["edges"]

    def edge_ids(self, network: RoadNetwork) -> list[str]:
        """The SUMO edge id of each of ``network``'s edges, in edge order (checks they match)."""
        links = self.links
        labels = [network.edge_label(e) for e in range(network.num_edges)]
        missing = [label for label in labels if label not in links]
        if missing or len(links) != len(labels):
            raise InputError(self.directory / MAP_FILE, f"bundle of {self.name!r} does not match "
                             f"network {network.name!r} (e.g. link {missing[:1] or '?'})")
        return [links[label]["sumo"] for label in labels]


def read_net_edges(net_file: Path) -> dict[str, dict]:
    """Normal (non-internal) edges of a ``.net.xml``: id -> from, to, lane lengths, lane count."""
    edges: dict[str, dict] = {}
    for _, element in ET.iterparse(net_file):
        if element.tag == "edge" and element.get("function") != "internal":
            lanes = element.findall("lane")
            edges[element.get("id")] = {
                "from": element.get("from"), "to": element.get("to"), "lanes": len(lanes),
                "length": float(lanes[0].get("length")) if lanes else 0.0}
            element.clear()
    return edges


def read_net_connections(net_file: Path) -> set[tuple[str, str]]:
    """The (from edge, to edge) turns of a ``.net.xml`` between normal edges."""
    turns = set()
    for _, element in ET.iterparse(net_file):
        if element.tag == "connection":
            if not element.get("from", ":").startswith(":"):
                turns.add((element.get("from"), element.get("to")))
            element.clear()
    return turns


#: A network folder may carry its own bundle in this subfolder (the illustrative one does).
SHIPPED_FOLDER = "sumo"


def shipped_bundle(network: RoadNetwork) -> Bundle | None:
    """The bundle shipped next to ``network``'s files, if there is one."""
    net_file = network.sources.get("net")
    if not net_file:
        return None
    folder = Path(net_file).parent / SHIPPED_FOLDER
    return Bundle.load(folder) if (folder / MAP_FILE).exists() else None
