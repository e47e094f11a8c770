"""A bundle's background traffic warmed to a steady state once, saved, and loaded per episode.

SUMO writes its whole state (every vehicle, its route, position and speed; the signal phases)
with ``simulation.saveState`` and starts from it with ``--load-state``. The state at
``warmup_s`` seconds (no closures, no robots, SUMO seed :data:`WARM_SEED`) is kept in the
user cache, keyed by the bundle's identity, so an episode starts in about 0.2 s instead of
simulating the warm-up.
Episodes still differ: each runs with its own SUMO seed (driver imperfection of every vehicle,
the state's and the later ones) and shifts every later departure by a random offset of up to
:data:`DEPART_JITTER_S` seconds (``--random-depart-offset``, drawn from that seed).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.session import Simulation, sumo_command

log = logging.getLogger(__name__)

WARM_SEED = 1
DEPART_JITTER_S = 60.0


def state_file(bundle: Bundle, warmup_s: float) -> Path:
    """Where the warm state lives: the user cache, keyed by the bundle's identity (a shipped
    bundle's folder stays untouched)."""
    from marvel_sumo.sumo.convert import cache_dir
    return cache_dir().parent / "warm" / f"{bundle.name}-{bundle.identity}-{warmup_s:g}s.xml.gz"


def warm_state(bundle: Bundle, warmup_s: float) -> Path:
    """The saved state of ``bundle`` after ``warmup_s`` s of background (made on first use)."""
    path = state_file(bundle, warmup_s)
    if path.exists():
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{os.getpid()}.{path.name}")
    log.info("warming %s's background traffic for %g s", bundle.name, warmup_s)
    with Simulation(sumo_command(bundle, WARM_SEED)) as traci:
        traci.simulationStep(warmup_s)
        traci.simulation.saveState(str(tmp))
    tmp.replace(path)
    return path


def episode_options(bundle: Bundle, warmup_s: float) -> list[str]:
    """The ``sumo`` options that start an episode from the warm state."""
    return ["--load-state", str(warm_state(bundle, warmup_s)),
            "--random-depart-offset", f"{DEPART_JITTER_S:g}"]
