"""The in-process backend: every item in this process, one after another."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable, Iterator


@dataclass(frozen=True)
class InProcess:
    """Runs ``fn(context, item)`` here, in item order (what ``--workers 1`` means)."""

    name: str = "in-process"

    @property
    def workers(self) -> int:
        return 1

    def map(self, fn: Callable, items: Iterable, context=None) -> Iterator:
        return (fn(context, item) for item in items)
