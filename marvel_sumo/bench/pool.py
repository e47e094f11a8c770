"""Where cells run: the one scheduler function the runner calls (a Ray backend is another one).

``run_unordered(function, items, workers)`` yields ``(item, function(item))`` as each finishes.
``workers <= 1`` runs in this process, in order; more runs a `ProcessPoolExecutor` of
forkserver workers (a fresh interpreter per worker: no torch or libsumo state is inherited).
Interrupting the caller (Ctrl-C, an error) cancels what has not started and stops the workers
at once: a cell that was running is simply run again next time.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable, Iterable, Iterator, TypeVar

from marvel_sumo.children import worker_init

Item = TypeVar("Item")
Result = TypeVar("Result")


def run_unordered(function: Callable[[Item], Result], items: Iterable[Item], workers: int
                  ) -> Iterator[tuple[Item, Result]]:
    items = list(items)
    if workers <= 1:
        for item in items:
            yield item, function(item)
        return
    context = multiprocessing.get_context("forkserver")
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init,
                               initargs=(os.getpid(),))  # ignore Ctrl-C, die with the parent
    finished_normally = False
    try:
        queue = iter(items)
        running = {}
        for item in queue:  # keep two items per worker in flight, submit the rest as they finish
            running[pool.submit(function, item)] = item
            if len(running) >= 2 * workers:
                break
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                item = running.pop(future)
                following = next(queue, None)
                if following is not None:
                    running[pool.submit(function, following)] = following
                yield item, future.result()
        finished_normally = True
    finally:
        if not finished_normally:
            # The executor has no public "stop now"; its worker processes are terminated here.
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
        pool.shutdown(wait=finished_normally, cancel_futures=True)
