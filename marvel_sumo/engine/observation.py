"""What a policy is shown at a decision (DESIGN §3, the Policy contract)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from marvel_sumo.engine.knowledge import KnowledgeView
from marvel_sumo.scenario.model import Scenario

MOVING, DECIDING, ARRIVED, FAILED = "moving", "deciding", "arrived", "failed"
_POLICY_STREAM = 0x706F6C  # "pol": the policy's seed stream, apart from the world's


def policy_seed(episode_seed: int) -> int:
    """The seed a policy's ``reset`` gets: derived from the episode seed, never equal to it.

    The world draws closures and costs from the episode seed itself; a policy given that seed
    could redraw the hidden truth. It gets a 63-bit seed from a separate `SeedSequence` stream
    instead, still fixed by the episode (so runs stay reproducible).
    """
    words = np.random.SeedSequence([int(episode_seed), _POLICY_STREAM]).generate_state(2)
    return (int(words[0]) << 31) ^ int(words[1])


class TeamView:
    """Every robot's position, elapsed time and status, updated in place by the engine.

    Attributes (arrays indexed by robot; read only):
        node: the last node each robot reached.
        next_node: the head of the edge it is on, or -1 when it stands at ``node``.
        since: the time it reached ``node`` (and, if moving, left it).
        status: one of "moving", "deciding", "arrived", "failed".
    """

    __slots__ = ("node", "next_node", "since", "status")

    def __init__(self, scenario: Scenario) -> None:
        k = len(scenario.robots)
        self.node = np.array([r.origin for r in scenario.robots], dtype=np.int64)
        self.next_node = np.full(k, -1, dtype=np.int64)
        self.since = np.zeros(k)
        self.status = [DECIDING] * k


@dataclass(frozen=True, slots=True)
class Observation:
    """One decision: robot ``robot`` stands at ``node`` at elapsed time ``time``.

    ``choices`` are the edges it may take: the open out-edges of ``node`` (all out-edges of the node
    a robot stands on are known, by the reveal rule) that the zone rule allows. The policy returns
    one of them. ``knowledge`` is read-only (`KnowledgeView`).
    """

    scenario: Scenario
    robot: int
    node: int
    time: float
    knowledge: KnowledgeView
    team: TeamView
    choices: np.ndarray
    path: tuple[int, ...]

    @property
    def remaining(self) -> float:
        """τ = T_i − t: the budget this robot has left."""
        return self.scenario.robots[self.robot].budget - self.time

    @property
    def destination(self) -> int:
        return self.scenario.robots[self.robot].destination
