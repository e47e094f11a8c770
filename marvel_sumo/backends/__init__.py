"""Execution backends: one protocol, "map a pure function over work items", and its schedulers.

A unit of work is a pure function of a picklable description (an engine, a scenario, a policy
spec and a range of episode seeds; or a benchmark cell) returning plain data. A backend runs
``fn(context, item)`` for every item and yields the results **in item order**, so whichever
backend ran them, the same seeds give the same numbers (Ray's ``ray.remote`` tasks, or a process
pool, are two schedulers behind this one interface, not two code paths).

- :class:`InProcess` — this process, one item after another (``--workers 1``);
- :class:`ProcessPool` — local worker processes (``--backend process --workers W``);
- :class:`RayCluster` — Ray tasks on a local instance or a cluster (``--backend ray
  [--ray-address ADDR]``); Ray is an optional extra, imported only here, only when asked for.

:func:`make_backend` picks one from the command-line words; :func:`episodes_on` is the
episode-level helper every evaluation uses.
"""

from marvel_sumo.backends.base import Backend, make_backend
from marvel_sumo.backends.episodes import EpisodeJob, episodes_on
from marvel_sumo.backends.in_process import InProcess
from marvel_sumo.backends.process_pool import ProcessPool
from marvel_sumo.backends.ray_cluster import RayCluster

__all__ = ["Backend", "EpisodeJob", "InProcess", "ProcessPool", "RayCluster", "episodes_on",
           "make_backend"]
