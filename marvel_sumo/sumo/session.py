"""One libsumo simulation of a bundle: the command line, closures, and a close that always runs.

libsumo runs one simulation per process (a second ``start`` silently replaces the first), so a
:class:`Simulation` refuses to start while another is open in the same process, and closes in
every outcome, a policy's exception included.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from pathlib import Path
from typing import Iterable

from marvel_sumo.errors import MarvelError
from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.tools import SumoToolError, binary

log = logging.getLogger(__name__)

STEP_LENGTH_S = 1.0
DEFAULT_TELEPORT_S = 300.0
#: The only class still allowed on a closed edge; ordinary traffic and robots are not.
CLOSED_TO = ["authority"]

_open: list["Simulation"] = []


def sumo_command(bundle: Bundle, seed: int, background: bool = True,
                 additional: Iterable[Path] = (), extra: Iterable[str] = ()) -> list[str]:
    """The ``sumo`` arguments of a headless, seeded run of ``bundle``.

    Background vehicles are routed to their destination junction (``--junction-taz``) by their
    rerouting device (``--device.rerouting.with-taz``): at insertion, around closed edges. A
    vehicle stuck for the bundle's time-to-teleport is teleported (and counted by the engine).
    """
    additional_files = [str(bundle.file("vtypes")), *map(str, additional)]
    teleport_s = bundle.document.get("options", {}).get("teleport_s", DEFAULT_TELEPORT_S)
    command = [binary("sumo"), "--net-file", str(bundle.file("net")),
               "--additional-files", ",".join(additional_files),
               "--seed", str(int(seed)), "--step-length", f"{STEP_LENGTH_S:g}",
               "--time-to-teleport", f"{teleport_s:g}", "--junction-taz",
               "--device.rerouting.with-taz", "--ignore-route-errors",
               "--collision.action", "warn", "--no-step-log", "--no-warnings",
               "--duration-log.disable"]
    routes = bundle.file("routes") or bundle.file("trips")
    if background and routes is not None:
        command += ["--route-files", str(routes)]
    return command + list(extra)


def libsumo_module():
    try:
        import libsumo
    except ImportError:
        raise SumoToolError("the 'libsumo' package is not installed (pip install libsumo)"
                            ) from None
    return libsumo


def traci_module():
    try:
        import traci
    except ImportError:
        raise SumoToolError("the 'traci' package is not installed (pip install traci)") from None
    return traci


class Simulation:
    """``with Simulation(command) as traci:`` runs libsumo and always closes it.

    With ``gui=True`` the same calls go through TraCI to ``sumo-gui`` (a socket, about 100 times
    slower per call; needs a display), for watching one episode.
    """

    def __init__(self, command: list[str], gui: bool = False) -> None:
        self.command = command
        if gui:
            if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
                raise SumoToolError("--gui needs a display (DISPLAY is not set)")
            self.command = [binary("sumo-gui"), *command[1:], "--start", "--quit-on-end"]
        self.libsumo = traci_module() if gui else libsumo_module()

    def __enter__(self):
        if _open:
            raise MarvelError("a SUMO simulation is already running in this process "
                              "(libsumo allows one per process)")
        # SUMO installs its own SIGINT/SIGTERM handlers on start: keep the process's (Ctrl-C and
        # SIGTERM unwind the command, `marvel_sumo.children`).
        handlers = _python_handlers()
        try:
            self.libsumo.start(self.command)
        except Exception as exc:  # libsumo raises its own error types
            self._close()
            raise SumoToolError(f"sumo could not start: {exc}") from None
        finally:
            _restore(handlers)
        _open.append(self)
        return self.libsumo

    def __exit__(self, *exc_info) -> None:
        _open.remove(self)
        handlers = _python_handlers()
        try:
            self._close()
        finally:
            _restore(handlers)

    def _close(self) -> None:
        try:
            self.libsumo.close()
        except Exception as exc:  # a crashed simulation must not leave the process unusable
            log.warning("closing SUMO failed: %s", exc)


def _python_handlers() -> dict:
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}


def _restore(handlers: dict) -> None:
    for sig, handler in handlers.items():
        if handler is not None:
            signal.signal(sig, handler)


def running() -> bool:
    """True while a simulation of this process is open."""
    return bool(_open)


def close_edges(traci, edges: Iterable[str]) -> None:
    """Close ``edges`` to all ordinary traffic (robots and background vehicles alike)."""
    for edge in edges:
        traci.edge.setAllowed(edge, CLOSED_TO)


def edge_is_open(traci, edge: str) -> bool:
    """Whether SUMO lets a passenger car (the class of robots and traffic) use ``edge``."""
    return "passenger" in traci.lane.getAllowed(f"{edge}_0")


def successors(traci, edges: list[str]) -> list[frozenset[str]]:
    """Per edge, the edges SUMO's connections lead to from any of its lanes."""
    result = []
    for edge in edges:
        reached = set()
        for lane in range(traci.edge.getLaneNumber(edge)):
            for link in traci.lane.getLinks(f"{edge}_{lane}"):
                reached.add(link[0].rsplit("_", 1)[0])
        result.append(frozenset(reached))
    return result
