"""Episodes as units of work: a job (engine, scenario, policy spec) and chunks of episode seeds.

Each chunk runs ``engine.run_episode`` (or the clairvoyant bound for ``oracle``) for its seeds in
order and returns plain `EpisodeResult` objects; chunks come back in seed order, so every backend
yields exactly the episodes an in-process run gives (common random numbers: an episode depends
only on the scenario and its seed). The policy is built once per worker process and job, as an
in-process run builds it once.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from itertools import islice
from typing import Iterable, Iterator

from marvel_sumo.backends.base import Backend
from marvel_sumo.engine.clairvoyant import clairvoyant_episode
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.policies.base import CLAIRVOYANT, PolicySpec
from marvel_sumo.scenario.model import Scenario


@dataclass(frozen=True)
class EpisodeJob:
    """What every chunk of one evaluation shares: shipped to each worker once.

    ``engine`` must be picklable and ready to run in a fresh process (the SUMO engine with its
    bundle resolved: see ``SumoEngine.prepared``).
    """

    engine: object
    scenario: Scenario
    spec: PolicySpec
    token: str = field(default_factory=lambda: uuid.uuid4().hex)


_BUILT: dict[str, object] = {}  # one policy per worker process: the current job's


def _policy(job: EpisodeJob):
    policy = _BUILT.get(job.token)
    if policy is None:
        _BUILT.clear()
        policy = _BUILT[job.token] = job.spec.build()
    return policy


def run_chunk(job: EpisodeJob, seeds: tuple[int, ...]) -> list[EpisodeResult]:
    """The episodes of ``seeds``, in order (the unit of work every backend maps)."""
    if job.spec.name == CLAIRVOYANT:
        return [clairvoyant_episode(job.scenario, seed) for seed in seeds]
    policy = _policy(job)
    return [job.engine.run_episode(job.scenario, policy, seed) for seed in seeds]


def chunks(seeds: Iterable[int], size: int) -> Iterator[tuple[int, ...]]:
    """Consecutive runs of ``size`` seeds (the last may be shorter)."""
    it = iter(seeds)
    while chunk := tuple(islice(it, size)):
        yield chunk


def episodes_on(backend: Backend, engine, scenario: Scenario, spec: PolicySpec,
                seeds: Iterable[int], chunk: int = 1) -> Iterator[EpisodeResult]:
    """Results of ``spec`` on ``scenario`` for ``seeds``, in seed order, run by ``backend``.

    Args:
        chunk: episodes per unit of work (1 for SUMO, where an episode takes seconds; hundreds
            for the graph engine, where one takes milliseconds).
    """
    if spec.name != CLAIRVOYANT:
        spec.validate()  # a bad name or option fails here, before any worker starts
    job = EpisodeJob(engine, scenario, spec)
    try:
        for results in backend.map(run_chunk, chunks(seeds, chunk), job):
            yield from results
    finally:
        _BUILT.pop(job.token, None)  # an in-process run leaves no policy behind
