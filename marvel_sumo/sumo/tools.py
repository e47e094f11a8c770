"""SUMO's own programs (netconvert, od2trips, sumo), found through the eclipse-sumo package.

A failing tool raises :class:`SumoToolError` carrying the tool's own last words, so the command
line reports one clear line instead of a traceback.
"""

from __future__ import annotations

import logging
import subprocess
from pathlib import Path

from marvel_sumo.children import run_child
from marvel_sumo.errors import MarvelError

log = logging.getLogger(__name__)

_TAIL_LINES = 6


class SumoToolError(MarvelError):
    """A SUMO program failed or is missing; the message quotes what it said."""


def binary(name: str) -> str:
    """The path of SUMO program ``name`` (from ``sumo.SUMO_HOME``, not from ``$PATH``)."""
    try:
        import sumo
    except ImportError:
        raise SumoToolError(f"{name}: the 'eclipse-sumo' package is not installed "
                            "(pip install eclipse-sumo)") from None
    path = Path(sumo.SUMO_HOME) / "bin" / name
    if not path.is_file():
        raise SumoToolError(f"{name}: not found in {path.parent} (reinstall eclipse-sumo)")
    return str(path)


def run_tool(name: str, args: list[str], cwd: Path) -> str:
    """Run SUMO program ``name`` with ``args`` in ``cwd``; returns its combined output."""
    command = [binary(name), *args]
    log.info("running %s", " ".join(command))
    done = run_child(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    output = (done.stdout + done.stderr).strip()
    if done.returncode != 0:
        said = [line for line in output.splitlines() if line.strip()][-_TAIL_LINES:]
        raise SumoToolError(f"{name} failed (exit {done.returncode}): " + " | ".join(said))
    for line in output.splitlines():
        if line.startswith("Warning"):
            log.debug("%s: %s", name, line)
    return output


def run_script(name: str, args: list[str], cwd: Path) -> str:
    """Run SUMO's Python tool ``tools/NAME`` (e.g. ``routeSampler.py``) with this interpreter."""
    import sys
    script = Path(binary("sumo")).parents[1] / "tools" / name
    if not script.is_file():
        raise SumoToolError(f"{name}: not found in {script.parent} (reinstall eclipse-sumo)")
    command = [sys.executable, str(script), *args]
    log.info("running %s", " ".join(command))
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    output = (done.stdout + done.stderr).strip()
    if done.returncode != 0:
        said = [line for line in output.splitlines() if line.strip()][-_TAIL_LINES:]
        raise SumoToolError(f"{name} failed (exit {done.returncode}): " + " | ".join(said))
    return output
