"""The PettingZoo environment over the SUMO engine (the small illustrative scenario)."""

from __future__ import annotations

import pytest

for _module in ("pettingzoo", "greenlet"):
    pytest.importorskip(_module, reason="the env extra is not installed: pip install -e '.[env]'")

from pettingzoo.test import parallel_api_test  # noqa: E402

from marvel_sumo.engine.sumo import SumoEngine  # noqa: E402
from marvel_sumo.env import MarvelParallelEnv  # noqa: E402
from marvel_sumo.policies import PolicySpec  # noqa: E402

from sumo_support import bundle_for  # noqa: E402
from test_env import play  # noqa: E402

pytestmark = pytest.mark.sumo


@pytest.fixture(scope="module")
def illustrative(tmp_path_factory):
    return bundle_for("illustrative", tmp_path_factory.getbasetemp())


@pytest.mark.parametrize("reward", ["on_time", "surrogate"])
def test_parallel_api_sumo(b_first, illustrative, reward):
    env = MarvelParallelEnv(b_first, engine="sumo", reward=reward,
                            engine_options={"bundle": str(illustrative.directory)})
    parallel_api_test(env, num_cycles=300)
    env.close()


def test_sumo_episode_k_is_the_engines_episode(b_first, illustrative):
    options = {"bundle": str(illustrative.directory), "warmup_s": 60}
    env = MarvelParallelEnv(b_first, engine="sumo", engine_options=options, evaluation_seed=2)
    spec = PolicySpec("let")
    result, totals = play(env, spec.build(), seed=1)
    assert result == SumoEngine(**options).run_episode(b_first, spec.build(), (2 << 32) | 1)
    assert sum(totals.values()) == pytest.approx(result.team_sota)


def test_an_abandoned_sumo_episode_leaves_no_simulation_open(b_first, illustrative):
    env = MarvelParallelEnv(b_first, engine="sumo",
                            engine_options={"bundle": str(illustrative.directory)})
    for k in range(3):  # a second simulation in this process would be refused if one were open
        observations, infos = env.reset(seed=k)
        assert env.decision is not None
    env.close()
    result, _ = play(env, PolicySpec("let").build(), seed=0)
    assert len(result.robots) == len(b_first.robots)
