"""Shared fixtures: the shipped illustrative scenarios and the shared TNTP networks."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

if os.environ.get("PYTEST_XDIST_WORKER"):
    # one test per core (`pytest -n auto`): each worker's torch and BLAS pools get one thread
    # so that the workers do not oversubscribe the cores (set before torch is imported)
    for _pool in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_pool, "1")

from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def networks_dir() -> Path:
    """The shared TNTP networks (``$MARVEL_NETWORKS``); tests that need them skip without it."""
    value = os.environ.get("MARVEL_NETWORKS")
    if not value:
        pytest.skip("MARVEL_NETWORKS is not set: the real TNTP networks are not available "
                    "(CI sets it to ../shared/networks)")
    path = Path(value)
    if not path.is_dir():
        pytest.skip(f"MARVEL_NETWORKS={value} is not a folder")
    return path


@pytest.fixture(scope="session")
def b_first():
    return load_scenario(SHIPPED / "illustrative_b_first.toml")


@pytest.fixture(scope="session")
def a_first():
    return load_scenario(SHIPPED / "illustrative_a_first.toml")
