"""The time grid's binned costs: split binning keeps every link's mean, and so DOT's choices."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import norm

from helpers import network_from_edges, random_scenario
from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.time_grid import BinnedCosts, TimeGrid
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec
from marvel_sumo.scenario.travel_time import Clipped, Truncated


@pytest.mark.parametrize("model", [Truncated(0.7), Clipped(0.7)])
def test_partial_mean_is_the_integral_of_c_up_to_x(model):
    mu, sigma, floor = 1.3, 0.5, 0.7 * 1.3
    below = norm.cdf(floor, mu, sigma)
    for x in (0.5, 1.0, 1.7, 4.0):
        tail = quad(lambda c: c * norm.pdf(c, mu, sigma), floor, max(x, floor))[0]
        expected = 0.0 if x < floor else (tail / (1 - below) if isinstance(model, Truncated)
                                          else below * floor + tail)
        got = model.partial_mean(np.array([mu]), np.array([sigma]), np.array([x]))[0]
        assert got == pytest.approx(expected, abs=1e-12)
    # no spread: the whole mean sits at μ
    assert model.partial_mean(np.array([2.0]), np.array([0.0]), np.array([1.9, 2.0])).tolist() \
        == [0.0, 2.0]


@pytest.mark.parametrize("truncation", ["reject", "clip"])
def test_split_binning_keeps_every_links_mass_and_mean(truncation):
    s = random_scenario(3, nodes=9, robots=1)
    s = Scenario(s.name, s.network, s.robots, cost=CostModel(mean="free_flow", cv=(0.0, 0.4),
                                                           truncation=truncation),
                 uncertain=UncertainSpec(edges={}), seed=3)
    grid = TimeGrid(0.13)  # coarse: most links span only a few bins
    true_mean = s.travel_time.raw_moments(s.mu, s.sigma, 1)[1]
    split = BinnedCosts(s, grid, 10_000)
    nearest = BinnedCosts(s, grid, 10_000, "nearest")
    for costs in (split, nearest):
        mass = np.bincount(costs.edge, costs.q, minlength=len(s.mu))
        assert np.allclose(mass, 1.0, atol=1e-9)
    mean = {b.binning: np.bincount(b.edge, b.q * b.k, minlength=len(s.mu)) * grid.delta
            for b in (split, nearest)}
    assert np.allclose(mean["split"], true_mean, atol=1e-9)
    assert np.abs(mean["nearest"] - true_mean).max() > 0.01  # rounding moves means
    assert (split.k[split.q > 0] >= split.min_bin[split.edge[split.q > 0]]).all()


def test_split_binning_stops_dot_from_trusting_short_links_that_round_down():
    """Five links of 0.13 (1.3 bins of 0.1 each: to the nearest bin, 1) against one of 0.6, with
    0.62 of budget. Rounded, the chain looks like 5 bins and sure to be on time; it takes 0.65 and
    is late 85 % of the time, while the single link is on time 63 %."""
    chain = [(i, i + 1, 0.13) for i in range(1, 6)]
    net = network_from_edges([*chain, (1, 6, 0.6)])
    robot = Robot("A", net.index(1), net.index(6), 0.62, 1.0)
    s = Scenario("ladder", net, (robot,), cost=CostModel(mean="free_flow", cv=0.1),
                 uncertain=UncertainSpec(edges={}), seed=0)
    engine = GraphEngine()
    on_time, first = {}, {}
    for binning in ("split", "nearest"):
        policy = PolicySpec("dot", {"delta": 0.1, "binning": binning}).build()
        runs = [engine.run_episode(s, policy, k).robots[0] for k in range(300)]
        on_time[binning] = np.mean([r.on_time for r in runs])
        first[binning] = {int(r.path[1]) for r in runs}
    assert first["split"] == {net.index(6)}       # the single link
    assert first["nearest"] == {net.index(2)}     # the chain
    assert on_time["split"] > on_time["nearest"] + 0.3
