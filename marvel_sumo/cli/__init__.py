"""The `marvel-sumo` command (DESIGN §3). One module per command; each has ``register(sub)``.

Errors of the `MarvelError` family print as one line on stderr with exit status 2; anything else
is a bug and keeps its traceback. SIGTERM is handled like Ctrl-C (exit status 130, children and
temporary folders cleaned up; `marvel_sumo.children`).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from marvel_sumo import __version__
from marvel_sumo.children import handle_sigterm
from marvel_sumo.errors import MarvelError
from marvel_sumo.validate import OneLineParser

#: Command modules, in the order `--help` lists them.
COMMANDS = ["networks", "info", "scenario", "evaluate", "compare", "sumo", "demo", "bench", "train"]


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="marvel-sumo",
        description="Multi-robot reliable navigation in uncertain road networks (MARVEL + SUMO).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"marvel_sumo.cli.{name}").register(sub)
    return parser


def _clear_progress_bars() -> None:
    """Close the bars an error left open, so the error is the one line the user sees."""
    tqdm = sys.modules.get("tqdm")
    if tqdm is not None:
        for bar in list(getattr(tqdm.tqdm, "_instances", ())):
            bar.close()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handle_sigterm()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except MarvelError as exc:
        _clear_progress_bars()
        print(f"marvel-sumo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        _clear_progress_bars()
        print(f"marvel-sumo {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader (e.g. `| head`) went away: stop quietly, as command-line tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
