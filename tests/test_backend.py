"""Execution backends: in this process, a process pool, and the choice from command-line words.
Whichever backend runs them, the same seeds give the same numbers."""

from __future__ import annotations

import json
import subprocess
import sys
from operator import mul

import pytest

from marvel_sumo.backends import InProcess, ProcessPool, RayCluster, make_backend
from marvel_sumo.cli import main
from marvel_sumo.errors import MarvelError
from marvel_sumo.evaluate import evaluate
from marvel_sumo.network.locate import SHIPPED
from marvel_sumo.policies import PolicySpec


def without_wall(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "wall_s"}


def test_map_keeps_item_order():
    items = list(range(37))
    assert list(InProcess().map(mul, items, 3)) == [3 * i for i in items]
    assert list(ProcessPool(2).map(mul, iter(items), 3)) == [3 * i for i in items]


@pytest.mark.parametrize("policy", ["let", "oracle"])
def test_process_pool_gives_the_in_process_evaluation(b_first, policy):
    spec = PolicySpec(policy)
    alone = evaluate(b_first, spec, 300, seed=5)
    pooled = evaluate(b_first, spec, 300, seed=5, backend=ProcessPool(2))
    assert without_wall(pooled) == without_wall(alone)


def test_a_bad_policy_fails_before_any_worker_starts(b_first):
    with pytest.raises(MarvelError, match="no option"):
        evaluate(b_first, PolicySpec("let", {"nope": "1"}), 10, backend=ProcessPool(2))


def test_backend_words():
    assert isinstance(make_backend("process", 1), InProcess)
    assert make_backend("process", 3) == ProcessPool(3)
    assert make_backend("ray", 2) == RayCluster(address=None, num_cpus=2)
    assert make_backend("ray", 2, "auto") == RayCluster(address="auto", num_cpus=None)
    with pytest.raises(MarvelError, match="at least 1"):
        make_backend("process", 0)
    with pytest.raises(MarvelError, match="needs --backend ray"):
        make_backend("process", 2, "auto")
    with pytest.raises(MarvelError, match="unknown backend"):
        make_backend("dask", 2)


def test_evaluate_command_takes_workers(capsys):
    scenario = str(SHIPPED / "illustrative_a_first.toml")
    outputs = []
    for extra in ([], ["--workers", "2"]):
        assert main(["evaluate", scenario, "--policy", "let", "--episodes", "200", "--json",
                     *extra]) == 0
        outputs.append(without_wall(json.loads(capsys.readouterr().out)))
    assert outputs[0] == outputs[1]


def test_ray_is_imported_only_when_asked():
    code = ("import sys; from marvel_sumo.cli import main; "
            f"main(['evaluate', {str(SHIPPED / 'illustrative_a_first.toml')!r}, '--policy', "
            "'let', '--episodes', '20', '--json']); assert 'ray' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
