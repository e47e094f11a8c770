"""The process-pool backend: local worker processes (``forkserver``, as libsumo needs).

libsumo runs one simulation per process and must not be forked while a simulation runs, so
workers are started by a fork server, never forked from a parent that may hold one. The context
is handed to each worker once, by the pool's initializer.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator

from marvel_sumo.backends.base import ordered
from marvel_sumo.children import worker_init
from marvel_sumo.errors import MarvelError

_CONTEXT = None


def _set_context(context, parent_pid: int) -> None:
    global _CONTEXT
    worker_init(parent_pid)  # ignore Ctrl-C, exit when the parent is gone
    _CONTEXT = context


def _call(fn: Callable, item):
    return fn(_CONTEXT, item)


@dataclass(frozen=True)
class ProcessPool:
    """``workers`` local processes; at most ``4 · workers`` items in flight.

    Args:
        workers: worker processes.
        start_method: ``"forkserver"`` (default; safe with libsumo) or ``"spawn"``.
    """

    workers: int = 2
    start_method: str = "forkserver"
    name: str = "process"

    def map(self, fn: Callable, items: Iterable, context=None) -> Iterator:
        pool = ProcessPoolExecutor(self.workers,
                                   mp_context=multiprocessing.get_context(self.start_method),
                                   initializer=_set_context, initargs=(context, os.getpid()))
        try:
            yield from ordered(lambda item: pool.submit(_call, fn, item),
                               lambda future: future.result(), items, 4 * self.workers)
        except BrokenProcessPool as exc:
            raise MarvelError(f"a worker process died ({exc}); run with --workers 1 to see "
                              "why") from None
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
