"""`marvel-sumo networks list | fetch NAME`."""

from __future__ import annotations

from pathlib import Path

from marvel_sumo.cli.common import print_json
from marvel_sumo.network.catalog import CATALOG, UPSTREAM
from marvel_sumo.network.fetch import fetch_network
from marvel_sumo.network.locate import search_dirs


def register(sub) -> None:
    parser = sub.add_parser("networks", help="list the known TNTP networks or fetch one")
    actions = parser.add_subparsers(dest="action", required=True)
    listing = actions.add_parser("list", help="known networks and where they are found")
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(func=_list)
    fetch = actions.add_parser("fetch", help="download a network from TransportationNetworks")
    fetch.add_argument("name")
    fetch.add_argument("--to", type=Path, default=None, help="target folder (default: user data)")
    fetch.add_argument("--base-url", default=UPSTREAM, help="repository base URL")
    fetch.set_defaults(func=_fetch)


def _where(name: str) -> str:
    for directory in search_dirs():
        if (directory / name).is_dir():
            return str(directory / name)
    return "not downloaded"


def _list(args) -> int:
    if args.json:
        print_json({"networks": [{"name": e.name, "note": e.note, "folder": e.folder,
                                  "found": _where(e.folder)} for e in CATALOG.values()]})
        return 0
    for entry in CATALOG.values():
        print(f"{entry.name:<24}{entry.note:<46}{_where(entry.folder)}")
    return 0


def _fetch(args) -> int:
    print(fetch_network(args.name, args.to, args.base_url))
    return 0
