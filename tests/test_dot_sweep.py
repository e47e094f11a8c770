"""The compiled DOT layer sweep (sota_sweep) gives the numpy loop's tables bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import network_from_edges
from marvel_sumo.policies.sota_table import _compiled_sweep, solve_sota
from marvel_sumo.policies.time_grid import BinnedCosts, TimeGrid
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec

pytestmark = pytest.mark.skipif(_compiled_sweep() is None, reason="numba is not installed")


def cyclic_graph(seed: int, nodes: int = 12) -> Scenario:
    """Two-way links (cycles), some much shorter than the grid's bin (zero-bin links, which
    couple a layer to itself), one hub with nine out-links (numpy's pairwise row sum), a third
    of the links uncertain."""
    rng = np.random.default_rng(seed)
    pairs = {(i, i + 1) for i in range(1, nodes)}
    pairs |= {(1, j) for j in range(3, 12)}
    pairs |= {tuple(sorted(rng.choice(np.arange(1, nodes + 1), 2, replace=False)))
              for _ in range(nodes)}
    rows = []
    for i, j in sorted(pairs):
        mu = float(rng.choice([0.01, 0.3, 1.0]) * rng.uniform(0.5, 1.5))
        rows += [(int(i), int(j), mu), (int(j), int(i), mu)]
    net = network_from_edges(rows)
    chosen = rng.choice(net.num_edges, size=net.num_edges // 3, replace=False)
    uncertain = {int(e): float(rng.uniform(0.3, 0.9)) for e in chosen}
    base = Scenario(f"cyclic{seed}", net, (), cost=CostModel(mean="free_flow", cv=(0.1, 0.4)),
                    uncertain=UncertainSpec(edges=uncertain), seed=seed)
    budget = max(1.2 * base.let_time(0, nodes - 1), 3.0)
    return base.with_robots((Robot("A", 0, nodes - 1, budget, 1.0),))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("p_aware", [True, False])
def test_compiled_sweep_gives_the_numpy_table_bit_for_bit(seed, p_aware):
    s = cyclic_graph(seed)
    robot = s.robots[0]
    grid = TimeGrid(0.05)
    horizon = grid.bins(robot.budget)
    costs = BinnedCosts(s, grid, horizon)
    assert (costs.min_bin == 0).any()  # zero-bin links: the fixed-point branch runs
    p = s.p.copy() if p_aware else None
    blocked = None
    if seed % 2:  # a revealed closure
        blocked = np.zeros(s.network.num_edges, dtype=bool)
        blocked[int(np.flatnonzero(s.p < 1)[0])] = True
        if p is not None:
            p[blocked] = 0.0
    for origins in ((), (robot.origin,)):
        args = (s, costs, robot.destination, horizon, blocked, origins, p)
        fast, slow = solve_sota(*args), solve_sota(*args, compiled=False)
        assert fast.value.max() > 0
        np.testing.assert_array_equal(fast.value, slow.value)
        np.testing.assert_array_equal(fast.used, slow.used)


def test_compiled_sweep_gives_the_numpy_table_on_winnipeg(networks_dir):
    """A real p-aware table (hundreds of zero-bin links, many uncertain nodes), bit for bit."""
    from marvel_sumo.network import open_network
    from marvel_sumo.policies.time_grid import horizons
    from marvel_sumo.scenario import team_scenario
    s = team_scenario(open_network("Winnipeg"))
    grid = TimeGrid.for_scenario(s, 0.01, 500)
    (destination, (horizon, origins)), *_ = horizons(s, grid).items()
    costs = BinnedCosts(s, grid, horizon)
    args = (s, costs, destination, horizon, None, origins[:1], s.p)
    fast, slow = solve_sota(*args), solve_sota(*args, compiled=False)
    np.testing.assert_array_equal(fast.value, slow.value)
    np.testing.assert_array_equal(fast.used, slow.used)
