"""Recorded episodes, reused by any policy that would make the same decisions in them.

An episode of a deterministic engine is a function of its seed and of the decisions made in it:
the closures, SUMO's seed and the robots' speed factors all come from the seed, and everything a
policy can change goes through ``decide``. So once one policy's episode on a seed is recorded
(every observation it was shown, in order, and the edge it chose), another policy can be reset
with the same seed and asked the same questions in the same order. If it answers every one the
same, the engine would have run exactly the recorded episode for it, and the record's result
*is* its result: nothing is approximated. At the first different answer the episode is run for
real (and recorded in turn).

It holds for a policy whose decisions depend only on its reset seed and what it is shown (every
shipped one: none reads a clock, and what some keep across episodes are caches that do not
change a decision).
This pays where the engine costs far more than the policy: a SUMO episode with background
traffic is seconds of simulation, a decision of the policies compared in it milliseconds, and
on the suite's SUMO missions 337 of the 600 (policy, episode) pairs repeat another policy's
episode (five methods, 6 missions × 20 seeds). The observations are replayed into one `Knowledge` and one `TeamView` updated in place,
as the engine's are, so a policy that keeps a reference to them sees what it would have seen.

Records live in a folder, one file per (engine setting, scenario, seed, decision sequence),
written atomically, so worker processes and later runs share them.
"""

from __future__ import annotations

import copy
import hashlib
import logging
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from marvel_sumo.atomic import write_with
from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.observation import Observation, TeamView, policy_seed
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.scenario.model import Scenario

log = logging.getLogger(__name__)

FORMAT = 1


@dataclass(frozen=True)
class Decision:
    """One ``decide`` call as the policy saw it, and its answer."""

    robot: int
    node: int
    time: float
    choices: np.ndarray
    path: tuple[int, ...]
    knowledge: Knowledge
    team: tuple[np.ndarray, np.ndarray, np.ndarray, list]
    edge: int


class Recorder:
    """Wraps a policy for one episode and keeps every decision it makes."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.name = getattr(policy, "name", type(policy).__name__)
        self.decisions: list[Decision] = []

    def reset(self, scenario: Scenario, seed: int) -> None:
        self.decisions = []
        self.policy.reset(scenario, seed)

    def decide(self, obs: Observation) -> int:
        edge = int(self.policy.decide(obs))
        team = obs.team
        self.decisions.append(Decision(
            obs.robot, obs.node, obs.time, np.array(obs.choices), tuple(obs.path),
            obs.knowledge.copy(),
            (team.node.copy(), team.next_node.copy(), team.since.copy(), list(team.status)),
            edge))
        return edge


def agrees(policy, scenario: Scenario, seed: int, decisions: list[Decision]) -> bool:
    """Whether ``policy``, reset for episode ``seed``, answers every recorded decision the same."""
    policy.reset(scenario, policy_seed(seed))
    knowledge = Knowledge(scenario.p)
    team = TeamView(scenario)
    for d in decisions:
        knowledge.restore(d.knowledge)
        team.node[:], team.next_node[:], team.since[:] = d.team[0], d.team[1], d.team[2]
        team.status[:] = d.team[3]
        obs = Observation(scenario=scenario, robot=d.robot, node=d.node, time=d.time,
                          knowledge=knowledge.view(), team=team, choices=d.choices.copy(),
                          path=d.path)
        if int(policy.decide(obs)) != d.edge:
            return False
    return True


def scenario_digest(scenario: Scenario) -> str:
    """A digest of everything about ``scenario`` an episode depends on."""
    h = hashlib.sha256(repr((scenario.network.name, scenario.robots, scenario.cost,
                             scenario.uncertain, scenario.seed)).encode())
    net = scenario.network
    for array in (net.tail, net.head, scenario.mu, scenario.sigma, scenario.p):
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()[:16]


def _sequence_digest(decisions: list[Decision]) -> str:
    text = repr([(d.robot, d.node, round(d.time, 9), d.edge) for d in decisions])
    return hashlib.sha256(text.encode()).hexdigest()[:12]


class Replays:
    """A folder of recorded episodes of one engine setting (``setting``: its digest)."""

    def __init__(self, folder: str | Path, setting: str) -> None:
        self.folder = Path(folder) / setting
        self.loaded: dict[str, dict[str, tuple[list[Decision], EpisodeResult] | None]] = {}
        self.replayed = self.simulated = 0

    def _records(self, scenario_key: str, seed: int) -> dict:
        key = f"{scenario_key}-{seed:x}"
        records = self.loaded.setdefault(key, {})
        folder = self.folder / scenario_key
        for path in sorted(folder.glob(f"{seed:x}.*.pkl")) if folder.is_dir() else ():
            if path.name not in records:
                records[path.name] = None  # unusable (another format, damaged) unless read
                try:
                    document = pickle.loads(path.read_bytes())
                    if document["format"] == FORMAT:
                        records[path.name] = (document["decisions"], document["result"])
                except Exception as exc:  # a damaged record is only a lost shortcut
                    log.warning("ignoring the replay record %s: %s", path, exc)
        return records

    def run(self, scenario: Scenario, policy, seed: int,
            simulate: Callable[[Scenario, object, int], EpisodeResult]) -> EpisodeResult:
        """``policy``'s episode ``seed``: a recorded one it agrees with, else ``simulate``'d."""
        scenario_key = scenario_digest(scenario)
        for record in self._records(scenario_key, seed).values():
            if record is not None and agrees(policy, scenario, seed, record[0]):
                self.replayed += 1
                return copy.deepcopy(record[1])
        recorder = Recorder(policy)
        result = simulate(scenario, recorder, seed)
        self.simulated += 1
        name = f"{seed:x}.{_sequence_digest(recorder.decisions)}.pkl"
        document = {"format": FORMAT, "decisions": recorder.decisions, "result": result}
        write_with(self.folder / scenario_key / name,
                   lambda p: p.write_bytes(pickle.dumps(document, pickle.HIGHEST_PROTOCOL)))
        self.loaded[f"{scenario_key}-{seed:x}"][name] = (recorder.decisions, result)
        return result
