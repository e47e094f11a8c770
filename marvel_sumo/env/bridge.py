"""One engine episode run in a helper thread, its decisions handed out one at a time.

The engines drive a `Policy` (DESIGN §3: the engine calls ``policy.decide(obs)``); a learning
environment must be driven from outside instead. Rather than a second, steppable copy of each
engine's loop, the episode runs unchanged in a thread whose policy is a hand-off: ``decide``
passes the `Observation` out and waits for the edge to take. Exactly one of the two threads runs
at any time (each waits on the other), so the episode is the engine's own, event for event (same
seeds, ties and order), and libsumo is only ever called by one thread at a time.
"""

from __future__ import annotations

import queue
import threading

from marvel_sumo.engine.observation import Observation
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.scenario.model import Scenario

_ABANDON = object()


class _Abandoned(BaseException):
    """Unwinds an episode the environment gave up on (a BaseException, so no engine's
    ``except Exception`` keeps it; the SUMO engine still closes its simulation)."""


class EpisodeBridge:
    """``engine.run_episode(scenario, <hand-off>, episode_seed)`` in a thread.

    :meth:`start` and :meth:`act` return the next decision (an `Observation`, valid until the
    next call) or, once the episode is over, its `EpisodeResult`. An engine error is raised here.
    """

    name = "env"

    def __init__(self, engine, scenario: Scenario, episode_seed: int) -> None:
        self._to_env: queue.Queue = queue.Queue(maxsize=1)
        self._to_engine: queue.Queue = queue.Queue(maxsize=1)
        self._waiting = False
        self._thread = threading.Thread(target=self._run, args=(engine, scenario, episode_seed),
                                        name="marvel-episode", daemon=True)

    # -- the Policy side (engine thread) ---------------------------------------------------
    def reset(self, scenario: Scenario, seed: int) -> None:
        """Nothing to do: the environment's caller holds the policy."""

    def decide(self, obs: Observation) -> int:
        self._to_env.put(("decision", obs))
        edge = self._to_engine.get()
        if edge is _ABANDON:
            raise _Abandoned
        return edge

    def _run(self, engine, scenario: Scenario, episode_seed: int) -> None:
        try:
            self._to_env.put(("result", engine.run_episode(scenario, self, episode_seed)))
        except _Abandoned:
            pass
        except BaseException as exc:  # handed to the environment's thread, raised there
            self._to_env.put(("error", exc))

    # -- the environment side --------------------------------------------------------------
    def start(self) -> Observation | EpisodeResult:
        """Runs the episode up to its first decision."""
        self._thread.start()
        return self._next()

    def act(self, edge: int) -> Observation | EpisodeResult:
        """Answers the pending decision with ``edge``; runs up to the next decision."""
        if not self._waiting:
            raise RuntimeError("no decision is pending")
        self._waiting = False
        self._to_engine.put(int(edge))
        return self._next()

    def close(self) -> None:
        """Ends the episode where it stands (a pending decision unwinds the engine)."""
        if self._waiting:
            self._waiting = False
            self._to_engine.put(_ABANDON)
        if self._thread.is_alive():
            self._thread.join()

    def _next(self) -> Observation | EpisodeResult:
        kind, value = self._to_env.get()
        if kind == "error":
            self._thread.join()
            raise value
        self._waiting = kind == "decision"
        if not self._waiting:
            self._thread.join()
        return value
