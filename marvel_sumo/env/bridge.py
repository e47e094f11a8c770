"""One engine episode run as a coroutine, its decisions handed out one at a time.

The engines drive a `Policy` (DESIGN §3: the engine calls ``policy.decide(obs)``); a learning
environment must be driven from outside instead. Rather than a second, steppable copy of each
engine's loop, the episode runs unchanged in a greenlet (a coroutine with its own stack, in this
thread) whose policy is a hand-off: ``decide`` switches back to the environment with the
`Observation` and resumes with the edge to take. Nothing runs concurrently, so the episode is the
engine's own, event for event (same seeds, ties and order), libsumo stays in the thread that
started it, and a hand-off costs a microsecond, not a thread wake-up.
"""

from __future__ import annotations

import greenlet

from marvel_sumo.engine.observation import Observation
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.scenario.model import Scenario


class EpisodeBridge:
    """``engine.run_episode(scenario, <hand-off>, episode_seed)`` as a coroutine.

    :meth:`start` and :meth:`act` return the next decision (an `Observation`, valid until the
    next call) or, once the episode is over, its `EpisodeResult`. An engine error is raised here.
    """

    name = "env"

    def __init__(self, engine, scenario: Scenario, episode_seed: int) -> None:
        self._episode = greenlet.greenlet(
            lambda: engine.run_episode(scenario, self, episode_seed))
        self._waiting = False

    # -- the Policy side (inside the episode) ----------------------------------------------
    def reset(self, scenario: Scenario, seed: int) -> None:
        """Nothing to do: the environment's caller holds the policy."""

    def decide(self, obs: Observation) -> int:
        return self._episode.parent.switch(obs)

    # -- the environment side --------------------------------------------------------------
    def start(self) -> Observation | EpisodeResult:
        """Runs the episode up to its first decision."""
        return self._resume()

    def act(self, edge: int) -> Observation | EpisodeResult:
        """Answers the pending decision with ``edge``; runs up to the next decision."""
        if not self._waiting:
            raise RuntimeError("no decision is pending")
        return self._resume(int(edge))

    def close(self) -> None:
        """Ends the episode where it stands: a pending decision unwinds the engine (raising
        ``GreenletExit`` at the decision, so the SUMO engine closes its simulation)."""
        if self._waiting:
            self._waiting = False
            self._episode.throw(greenlet.GreenletExit)

    def _resume(self, *value) -> Observation | EpisodeResult:
        self._waiting = False
        item = self._episode.switch(*value)
        self._waiting = not self._episode.dead
        return item
