"""Monte Carlo evaluation: team SOTA with a 95 % interval, per-robot SOTA, top paths (DESIGN §3).

Results are aggregated as episodes finish (a `Scoreboard` keeps counts and running moments, and a
bounded path counter), so memory does not grow with the number of episodes. Episode ``k`` of an
evaluation with seed ``s`` has episode seed ``(s << 32) | k``: every policy evaluated with the same
``--seed`` meets the same closures and travel-time draws (common random numbers).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator

from scipy.special import ndtri

from marvel_sumo.backends import Backend, InProcess, episodes_on
from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.scenario.model import Scenario

TOP_PATHS = 5
_PATH_SLOTS = 2000  # distinct paths kept per robot; beyond, the rarest are dropped (approximate)
_CHUNKS_PER_WORKER, _MAX_CHUNK = 8, 1000  # episodes per unit of work on a backend


def episode_seeds(seed: int, episodes: int, start: int = 0) -> range | Iterator[int]:
    """The episode seeds of an evaluation: ``(seed << 32) | k`` for k = start..start+episodes-1."""
    return ((int(seed) << 32) | k for k in range(start, start + episodes))


def mean_interval(mean: float, variance: float, n: int, level: float = 0.95
                  ) -> tuple[float, float]:
    """A normal-approximation interval for the mean of a [0, 1] variable.

    When the sample variance is zero (every episode scored the same) the Wilson score interval for
    a Bernoulli of that mean is used instead: it is never wider than needed for a [0, 1] variable
    and never collapses to a point.
    """
    if n == 0:
        return (0.0, 1.0)
    z = float(ndtri(0.5 + level / 2))
    if variance > 0:
        half = z * math.sqrt(variance / n)
        return (max(0.0, mean - half), min(1.0, mean + half))
    centre = (mean + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(mean * (1 - mean) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass
class _RobotTally:
    on_time: int = 0
    arrivals: int = 0
    travel_time: float = 0.0
    failures: Counter = field(default_factory=Counter)
    paths: Counter = field(default_factory=Counter)

    def add_path(self, path: tuple[int, ...]) -> None:
        self.paths[path] += 1
        if len(self.paths) > _PATH_SLOTS:
            for rare, _ in self.paths.most_common()[_PATH_SLOTS // 2:]:
                del self.paths[rare]


class Scoreboard:
    """Aggregates episode results as they arrive (Welford's running mean and variance for J)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.episodes = 0
        self._mean = 0.0
        self._m2 = 0.0
        self.all_on_time = 0
        self.robots = [_RobotTally() for _ in scenario.robots]

    def add(self, result: EpisodeResult) -> None:
        self.episodes += 1
        score = result.team_sota
        delta = score - self._mean
        self._mean += delta / self.episodes
        self._m2 += delta * (score - self._mean)
        self.all_on_time += result.all_on_time
        for tally, outcome in zip(self.robots, result.robots):
            tally.on_time += outcome.on_time
            if outcome.arrival_time is not None:
                tally.arrivals += 1
                tally.travel_time += outcome.arrival_time
            if outcome.failure:
                tally.failures[outcome.failure] += 1
            tally.add_path(tuple(outcome.path))

    @property
    def team_sota(self) -> float:
        return self._mean

    @property
    def variance(self) -> float:
        return self._m2 / (self.episodes - 1) if self.episodes > 1 else 0.0

    def summary(self, policy: str, engine: str, seed: int, wall_s: float) -> dict:
        """The JSON object of DESIGN §3."""
        s = self.scenario
        ids = s.network.node_ids
        n = max(self.episodes, 1)
        low, high = mean_interval(self._mean, self.variance, self.episodes)
        robots = []
        for robot, tally in zip(s.robots, self.robots):
            robots.append({
                "id": robot.id, "origin": int(ids[robot.origin]),
                "destination": int(ids[robot.destination]), "budget": robot.budget,
                "weight": robot.weight, "sota": tally.on_time / n,
                "mean_travel_time": (tally.travel_time / tally.arrivals if tally.arrivals
                                     else None),
                "failures": dict(tally.failures),
                "top_paths": [{"path": [int(ids[v]) for v in path], "share": count / n}
                              for path, count in tally.paths.most_common(TOP_PATHS)],
            })
        return {"scenario": s.name, "policy": policy, "engine": engine,
                "episodes": self.episodes, "seed": seed, "team_sota": self._mean,
                "team_sota_ci95": [low, high], "all_on_time": self.all_on_time / n,
                "robots": robots, "wall_s": round(wall_s, 3)}


def run_episodes(scenario: Scenario, spec: PolicySpec, seeds: Iterable[int], engine=None,
                 backend: Backend | None = None, chunk: int = 1) -> Iterator[EpisodeResult]:
    """Episode results of ``spec`` on ``scenario``, one per seed, in seed order.

    ``oracle`` is the clairvoyant bound computed from the same world draws; anything else is
    validated here (so a bad policy name or option fails before any episode runs), built once
    per process and run by ``engine`` (the graph engine by default) on ``backend`` (this
    process by default) in units of ``chunk`` seeds. An engine readied for worker processes
    provides ``prepared(scenario)``; one that schedules its own workers (``SumoEngine(workers=W)``)
    provides ``episodes(scenario, spec, seeds)``, used when no backend is given.
    """
    engine = engine or GraphEngine()
    if backend is None and hasattr(engine, "episodes"):
        return engine.episodes(scenario, spec, seeds)
    if hasattr(engine, "prepared"):
        engine = engine.prepared(scenario)
    return episodes_on(backend or InProcess(), engine, scenario, spec, seeds, chunk)


def evaluate(scenario: Scenario, spec: PolicySpec, episodes: int = 10_000, seed: int = 0,
             engine=None, progress: bool = False, backend: Backend | None = None,
             observe: Callable[[EpisodeResult], None] | None = None) -> dict:
    """Evaluate a policy over ``episodes`` common-random-number episodes; returns the JSON summary.

    ``backend`` (see `marvel_sumo.backends`) spreads the episodes over worker processes or a Ray
    cluster in chunks of at most ``episodes / (8 · workers)``; the summary is the same whichever
    backend ran them (only ``wall_s`` differs). ``observe`` sees every episode's result, in
    seed order (e.g. to keep SUMO's traffic figures).
    """
    engine = engine or GraphEngine()
    board = Scoreboard(scenario)
    started = time.perf_counter()
    chunk = 1  # in one process, episode by episode (a smooth progress bar)
    if backend is not None and backend.workers > 1:
        chunk = max(1, min(_MAX_CHUNK, episodes // (_CHUNKS_PER_WORKER * backend.workers)))
    results = run_episodes(scenario, spec, episode_seeds(seed, episodes), engine, backend, chunk)
    if progress:
        from tqdm import tqdm
        results = tqdm(results, total=episodes, desc=f"{spec.name} on {scenario.name}",
                       unit="ep", leave=False)
    for result in results:
        board.add(result)
        if observe is not None:
            observe(result)
        if progress and board.episodes % 500 == 0:
            results.set_postfix(team_sota=f"{board.team_sota:.3f}")
    summary = board.summary(spec.name, engine.name, seed, time.perf_counter() - started)
    return {**summary, "options": spec.validate()}  # the policy's options, as coerced
