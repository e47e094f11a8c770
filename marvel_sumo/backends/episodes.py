"""Episodes as units of work: a job (engine, scenario, policy spec) and chunks of episode seeds.

Each chunk runs ``engine.run_episode`` (or the clairvoyant bound for ``oracle``) for its seeds in
order and returns plain `EpisodeResult` objects; chunks come back in seed order, so every backend
yields exactly the episodes an in-process run gives (common random numbers: an episode depends
only on the scenario and its seed). The policy is built once per process and job, as an
in-process run builds it once (a few jobs' policies are kept, so interleaved jobs do not
rebuild each other's).
"""

from __future__ import annotations

import uuid
from collections import OrderedDict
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


_BUILT: OrderedDict[str, object] = OrderedDict()  # this process's policies by job, newest last
_KEEP = 4


def _policy(job: EpisodeJob):
    policy = _BUILT.get(job.token)
    if policy is None:
        policy = _BUILT[job.token] = job.spec.build()
        while len(_BUILT) > _KEEP:
            _BUILT.popitem(last=False)
    else:
        _BUILT.move_to_end(job.token)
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

    A bad policy name or option fails here, at the call, before any episode runs.

    Args:
        chunk: episodes per unit of work (1 for SUMO, where an episode takes seconds; hundreds
            for the graph engine, where one takes milliseconds).
    """
    if spec.name != CLAIRVOYANT:
        spec.validate()
    return _stream(backend, EpisodeJob(engine, scenario, spec), chunks(seeds, chunk))


def _stream(backend: Backend, job: EpisodeJob, work: Iterator[tuple[int, ...]]
            ) -> Iterator[EpisodeResult]:
    try:
        for results in backend.map(run_chunk, work, job):
            yield from results
    finally:
        _BUILT.pop(job.token, None)  # an in-process run leaves no policy behind
