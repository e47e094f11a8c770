"""The Ray backend on a local instance (2 CPUs): the same numbers as the process pool."""

from __future__ import annotations

import json
from operator import mul

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (the optional extra: "
                                        "pip install -e '.[ray]')")

from marvel_sumo.backends import ProcessPool, RayCluster  # noqa: E402
from marvel_sumo.cli import main  # noqa: E402
from marvel_sumo.engine.sumo import SumoEngine  # noqa: E402
from marvel_sumo.evaluate import evaluate  # noqa: E402
from marvel_sumo.network.locate import SHIPPED  # noqa: E402
from marvel_sumo.policies import PolicySpec  # noqa: E402

from sumo_support import bundle_for  # noqa: E402
from test_backend import without_wall  # noqa: E402

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster():
    backend = RayCluster(num_cpus=2)
    backend.connect()
    yield backend
    ray.shutdown()


def test_ray_map_keeps_item_order(cluster):
    assert cluster.workers == 2
    assert list(cluster.map(mul, range(25), 2)) == [2 * i for i in range(25)]


def test_ray_gives_the_process_pools_evaluation(b_first, cluster):
    spec = PolicySpec("expert")
    pooled = evaluate(b_first, spec, 200, seed=7, backend=ProcessPool(2))
    assert without_wall(evaluate(b_first, spec, 200, seed=7, backend=cluster)) == \
        without_wall(pooled)


@pytest.mark.sumo
def test_ray_gives_the_process_pools_sumo_evaluation(b_first, cluster, tmp_path_factory):
    bundle = bundle_for("illustrative", tmp_path_factory.getbasetemp())
    engine = SumoEngine(bundle=str(bundle.directory), warmup_s=60)
    spec = PolicySpec("let")
    pooled = evaluate(b_first, spec, 4, seed=1, engine=engine, backend=ProcessPool(2))
    assert without_wall(evaluate(b_first, spec, 4, seed=1, engine=engine, backend=cluster)) == \
        without_wall(pooled)


def test_evaluate_command_on_ray(capsys, cluster):
    scenario = str(SHIPPED / "illustrative_b_first.toml")
    outputs = []
    for extra in (["--workers", "2"], ["--backend", "ray"]):
        assert main(["evaluate", scenario, "--policy", "let", "--episodes", "300", "--json",
                     *extra]) == 0
        outputs.append(without_wall(json.loads(capsys.readouterr().out)))
    assert outputs[0] == outputs[1]
