"""The compiled DDP list rounds (ddp_rounds) give the numpy loop's lists and moments bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.policies import ddp
from test_dot_sweep import cyclic_graph

pytestmark = pytest.mark.skipif(ddp._compiled_rounds() is None, reason="numba is not installed")


def solve(scenario, p, zeta, max_it, compiled, monkeypatch):
    destination = scenario.robots[0].destination
    distance, _ = scenario.reverse_graph.cost_to_go(scenario.mu, destination)
    with monkeypatch.context() as m:
        m.setattr(ddp, "_COMPILED_FROM", 0 if compiled else 10 ** 9)
        return ddp.solve_lists(scenario, destination, Knowledge(scenario.p), distance, zeta,
                               0.1, max_it, p=p)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("zeta", [0.0, 1.0, 2.75])
def test_compiled_rounds_give_the_numpy_lists_bit_for_bit(seed, zeta, monkeypatch):
    """Cyclic graphs (lists that swap through cycles), a hub with nine out-links (numpy's
    pairwise sum in a segment), some links known closed or open (p = 0 or 1), and round caps
    that stop before and after the lists settle."""
    s = cyclic_graph(seed)
    p = s.p.copy()
    rng = np.random.default_rng(seed)
    p[rng.choice(len(p), 3, replace=False)] = 0.0
    p[rng.choice(len(p), 3, replace=False)] = 1.0
    for max_it in (1, 3, 200):
        numpy_lists = solve(s, p, zeta, max_it, False, monkeypatch)
        compiled = solve(s, p, zeta, max_it, True, monkeypatch)
        assert compiled.rounds == numpy_lists.rounds
        assert compiled.converged == numpy_lists.converged
        assert np.array_equal(compiled.mean, numpy_lists.mean)
        assert np.array_equal(compiled.second, numpy_lists.second)
        assert compiled.lists.keys() == numpy_lists.lists.keys()
        assert all(np.array_equal(compiled.lists[i], numpy_lists.lists[i])
                   for i in compiled.lists)
