"""The compiled PQL iterations (pql_learn) give the numpy loop's Q-tables bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.policies import PolicySpec, pql
from marvel_sumo.policies.pql import _compiled_learn

pytestmark = pytest.mark.skipif(_compiled_learn() is None, reason="numba is not installed")


@pytest.mark.parametrize("p_aware", [True, False])
def test_compiled_learning_gives_the_numpy_q_table_bit_for_bit(b_first, monkeypatch, p_aware):
    """Every table PQL trains on a few illustrative episodes (unknown edges ahead, reveals,
    p-blind and p-aware), trained again with the numpy loop from the same generator state."""
    train, checked = pql.train_q, []

    def both(*args, **kwargs):
        rng = args[12]
        state = rng.bit_generator.state
        fast = train(*args, **kwargs)
        rng.bit_generator.state = state
        slow = train(*args, **kwargs, compiled=False)
        np.testing.assert_array_equal(fast.q, slow.q)
        checked.append(fast.q.size)
        return fast

    monkeypatch.setattr(pql, "train_q", both)
    options = {"iterations": 2000} if p_aware else {"iterations": 2000, "p_aware": False}
    policy = PolicySpec("pql", options).build()
    engine = GraphEngine()
    for seed in range(4):
        engine.run_episode(b_first, policy, seed)
    assert len(checked) >= 2 and min(checked) > 0
