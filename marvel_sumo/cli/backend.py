"""``--backend process|ray``, ``--workers W`` and ``--ray-address ADDR``: where episodes run.

Shared by every command that runs many episodes or cells (``evaluate``, ``simulate``, ...): the
same seeds give the same numbers whichever backend runs them (`marvel_sumo.backends`).
"""

from __future__ import annotations

import argparse

from marvel_sumo.backends import Backend, make_backend
from marvel_sumo.backends.base import BACKENDS


def add_backend_options(parser: argparse.ArgumentParser, workers: bool = True) -> None:
    """Adds ``--backend`` and ``--ray-address`` (and ``--workers`` unless the command has it)."""
    parser.add_argument("--backend", choices=BACKENDS, default="process",
                        help="where episodes run: local processes (default) or Ray")
    if workers:
        parser.add_argument("--workers", type=int, default=1,
                            help="worker processes, or the CPUs of a local Ray instance "
                                 "(default 1: in this process)")
    parser.add_argument("--ray-address", default=None, metavar="ADDR",
                        help="join this Ray cluster ('auto': the one `ray start` runs here); "
                             "default: start a local instance")


def backend_from(args: argparse.Namespace) -> Backend:
    """The backend the options ask for (one clear error if they do not fit together)."""
    return make_backend(args.backend, args.workers, args.ray_address)
