"""The Ray backend: each item is a ``ray.remote`` task on a local instance or a cluster.

Ray is an optional extra (``pip install -e ".[ray]"``) and is imported only when this backend
maps something. Without an address, a local instance is started with ``num_cpus`` CPUs (all of
this machine's by default) the first time; with one (``"auto"``, ``"ray://head:10001"``, ...),
the driver joins that cluster, whose nodes must have marvel_sumo and its data installed. The
context is put in Ray's object store once per :meth:`RayCluster.map`; each task is one CPU.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator

from marvel_sumo.backends.base import ordered
from marvel_sumo.errors import MarvelError


def _call(fn: Callable, context, item):
    return fn(context, item)


def ray_module():
    """``import ray``, or one clear error naming the extra to install."""
    try:
        import ray
    except ImportError:
        raise MarvelError("--backend ray needs Ray: pip install 'marvel-sumo[ray]' "
                          "(or pip install ray)") from None
    return ray


@dataclass(frozen=True)
class RayCluster:
    """Ray tasks; at most ``4 · workers`` in flight, results in item order.

    Args:
        address: a running cluster to join (``ray.init(address=...)``); None starts a local
            instance (or reuses the one this process already started).
        num_cpus: CPUs of the local instance (None: all of them); ignored with an address.
    """

    address: str | None = None
    num_cpus: int | None = None
    name: str = "ray"

    def connect(self):
        """The ``ray`` module, initialised (once per process)."""
        ray = ray_module()
        if not ray.is_initialized():
            try:
                # "local": a new instance even where `ray start` left one (join it with "auto")
                ray.init(address=self.address or "local",
                         num_cpus=None if self.address else self.num_cpus,
                         include_dashboard=False, logging_level=logging.WARNING,
                         log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise MarvelError(f"could not start or join Ray at "
                                  f"{self.address or 'a local instance'}: {exc}") from None
        return ray

    @property
    def workers(self) -> int:
        return max(1, int(self.connect().cluster_resources().get("CPU", 1)))

    def map(self, fn: Callable, items: Iterable, context=None) -> Iterator:
        ray = self.connect()
        task = ray.remote(num_cpus=1)(_call)
        shared = ray.put(context)
        try:
            yield from ordered(lambda item: task.remote(fn, shared, item), ray.get, items,
                               4 * self.workers)
        except ray.exceptions.WorkerCrashedError as exc:
            raise MarvelError(f"a Ray worker died ({exc}); run with --backend process "
                              "--workers 1 to see why") from None
