"""Team knowledge: what the robots know about each edge's state (DESIGN §1, the reveal rule).

Certain edges are known open from the start. An uncertain edge is UNKNOWN until some robot
arrives at its start node; then its state is revealed to the whole team at once. The engine
owns the truth; this object only ever holds what was revealed, so a policy that reads it cannot
see a hidden state.
"""

from __future__ import annotations

import numpy as np

UNKNOWN, OPEN, CLOSED = 0, 1, 2


class Knowledge:
    """Per-edge state (UNKNOWN / OPEN / CLOSED) plus cache keys that change only on a reveal.

    Attributes:
        state: int8 array over edges, read-only (the engine reveals through `reveal`).
        version: bumps on every reveal that changed something.
        closed_key: sorted tuple of the edges known closed (a cache key for re-planning).
        revealed_key: sorted tuple of ``(edge, state)`` for every revealed uncertain edge.
    """

    __slots__ = ("state", "_state", "version", "closed_key", "revealed_key", "_closed",
                 "_revealed")

    def __init__(self, p: np.ndarray) -> None:
        self._set_state(np.where(p < 1.0, UNKNOWN, OPEN).astype(np.int8))
        self.version = 0
        self.closed_key: tuple[int, ...] = ()
        self.revealed_key: tuple[tuple[int, int], ...] = ()
        self._closed: list[int] = []
        self._revealed: list[tuple[int, int]] = []

    def reveal(self, edges: np.ndarray, is_open: np.ndarray) -> list[int]:
        """Record the true states of ``edges``; returns the edges that were unknown until now."""
        new = [int(e) for e in edges if self.state[e] == UNKNOWN]
        if not new:
            return new
        for e in new:
            state = OPEN if is_open[e] else CLOSED
            self._state[e] = state
            self._revealed.append((e, state))
            if state == CLOSED:
                self._closed.append(e)
        self.version += 1
        self.closed_key = tuple(sorted(self._closed))
        self.revealed_key = tuple(sorted(self._revealed))
        return new

    @property
    def closed(self) -> np.ndarray:
        """Boolean mask of edges known closed."""
        return self.state == CLOSED

    @property
    def unknown(self) -> np.ndarray:
        """Boolean mask of uncertain edges whose state is not yet revealed."""
        return self.state == UNKNOWN

    def _set_state(self, state: np.ndarray) -> None:
        self._state = state
        self.state = state.view()
        self.state.flags.writeable = False

    def view(self) -> "KnowledgeView":
        """A read-only view for policies: it follows every reveal but cannot make one."""
        return KnowledgeView(self)

    def restore(self, saved: "Knowledge") -> None:
        """Take ``saved``'s state (a `copy` made earlier) in place: the arrays a policy may hold
        (``state``) stay the same objects, as they do across reveals."""
        self._state[:] = saved.state
        self.version = saved.version
        self.closed_key, self.revealed_key = saved.closed_key, saved.revealed_key
        self._closed[:] = saved._closed
        self._revealed[:] = saved._revealed

    def copy(self) -> "Knowledge":
        other = Knowledge.__new__(Knowledge)
        other._set_state(self._state.copy())
        other.version = self.version
        other.closed_key = self.closed_key
        other.revealed_key = self.revealed_key
        other._closed = list(self._closed)
        other._revealed = list(self._revealed)
        return other


class KnowledgeView:
    """What an `Observation` carries: the team knowledge, read-only (DESIGN §3).

    It shows the live state (``state`` is a read-only array; ``closed``, ``unknown``, the cache
    keys and ``version`` follow every reveal) but has no ``reveal``: a policy can neither unlock
    an edge nor write a state. ``copy()`` gives the policy a `Knowledge` of its own to play with.
    """

    __slots__ = ("_knowledge",)

    def __init__(self, knowledge: Knowledge) -> None:
        self._knowledge = knowledge

    @property
    def state(self) -> np.ndarray:
        return self._knowledge.state

    @property
    def version(self) -> int:
        return self._knowledge.version

    @property
    def closed_key(self) -> tuple[int, ...]:
        return self._knowledge.closed_key

    @property
    def revealed_key(self) -> tuple[tuple[int, int], ...]:
        return self._knowledge.revealed_key

    @property
    def closed(self) -> np.ndarray:
        return self._knowledge.closed

    @property
    def unknown(self) -> np.ndarray:
        return self._knowledge.unknown

    def copy(self) -> Knowledge:
        return self._knowledge.copy()
