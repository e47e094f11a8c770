"""The `Backend` protocol and the choice of a backend from command-line words."""

from __future__ import annotations

from collections import deque
from typing import Any, Callable, Iterable, Iterator, Protocol, TypeVar, runtime_checkable

from marvel_sumo.errors import MarvelError

C = TypeVar("C")
T = TypeVar("T")
R = TypeVar("R")

#: The command-line names of the backends (``--backend``).
BACKENDS = ("process", "ray")


@runtime_checkable
class Backend(Protocol):
    """Runs ``fn(context, item)`` for each item; results come back in item order.

    ``fn`` must be a module-level function (picklable by reference) and ``context`` and the items
    picklable; ``context`` is shipped once per worker, not once per item. Results are yielded
    lazily, with a bounded number of items in flight, so a long run keeps memory flat.

    Attributes:
        name: ``"in-process"``, ``"process"`` or ``"ray"``.
        workers: how many items run at once (for Ray: the cluster's CPUs).
    """

    name: str

    @property
    def workers(self) -> int: ...

    def map(self, fn: Callable[[C, T], R], items: Iterable[T], context: C = None
            ) -> Iterator[R]: ...


def ordered(submit: Callable[[T], Any], wait: Callable[[Any], R], items: Iterable[T],
            ahead: int) -> Iterator[R]:
    """Submit items keeping at most ``ahead`` in flight; yield their results in item order."""
    pending: deque = deque()
    for item in items:
        pending.append(submit(item))
        if len(pending) >= ahead:
            yield wait(pending.popleft())
    while pending:
        yield wait(pending.popleft())


def make_backend(name: str = "process", workers: int = 1, ray_address: str | None = None
                 ) -> Backend:
    """The backend that ``--backend NAME --workers W [--ray-address ADDR]`` asks for.

    ``process`` with one worker runs in this process; with more, in a local process pool.
    ``ray`` starts a local Ray instance with ``workers`` CPUs, or joins the cluster at
    ``ray_address`` (``"auto"``: the one ``ray start`` runs on this machine).
    """
    from marvel_sumo.backends.in_process import InProcess
    from marvel_sumo.backends.process_pool import ProcessPool
    from marvel_sumo.backends.ray_cluster import RayCluster
    if workers < 1:
        raise MarvelError(f"--workers must be at least 1, got {workers}")
    if name == "process":
        if ray_address is not None:
            raise MarvelError("--ray-address needs --backend ray")
        return InProcess() if workers == 1 else ProcessPool(workers)
    if name == "ray":
        return RayCluster(address=ray_address, num_cpus=None if ray_address else workers)
    raise MarvelError(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}")
