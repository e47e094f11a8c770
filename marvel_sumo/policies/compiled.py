"""The optional compiled kernels (the ``fast`` extra, numba), found on first use.

numba is slow to import, so a policy asks for its kernel only when it first needs it; without
numba the answer is None and the policy runs its numpy loop (the same numbers, tested).
"""

from __future__ import annotations

import functools
import importlib


@functools.cache
def kernel(module: str, name: str | None = None):
    """``marvel_sumo.policies.<module>`` (or its attribute ``name``), None without numba."""
    try:
        found = importlib.import_module(f"marvel_sumo.policies.{module}")
    except ImportError:
        return None
    return found if name is None else getattr(found, name)
