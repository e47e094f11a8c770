"""HOP's compiled shortest times (hop_dijkstra): the full Dijkstra and the repair after reveals
give scipy's full re-solve bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import random_scenario
from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.policies import PolicySpec, hop
from test_dot_sweep import cyclic_graph

compiled = hop._compiled_dijkstra()
pytestmark = pytest.mark.skipif(compiled is None, reason="numba is not installed")


def scipy_times(policy, is_open, destination):
    return policy._copies.distances(np.where(is_open, policy._cost, np.inf), destination)


@pytest.mark.parametrize("seed", range(6))
def test_full_and_repaired_times_equal_scipys_re_solve(seed):
    """Random reveal sequences (closings and openings, many on shortest paths) on cyclic graphs
    whose short links make ties and near-ties: every update equals scipy from scratch."""
    s = cyclic_graph(seed)
    policy = PolicySpec("hop", {"samples": 16}).build()
    policy.reset(s, seed)
    c, net = policy._copies, s.network
    destination = s.robots[0].destination
    rng = np.random.default_rng(seed)
    is_open = policy._open_draw.copy()
    rows = np.arange(policy.samples)
    times = np.empty((policy.samples, net.num_nodes))
    policy._solve(times, rows, is_open, destination)
    assert np.array_equal(times, scipy_times(policy, is_open, destination))
    for _ in range(12):
        edges = rng.choice(net.num_edges, size=int(rng.integers(1, 4)), replace=False)
        was_open = is_open.copy()
        is_open[:, edges] = rng.random((policy.samples, len(edges))) < 0.5
        compiled.repair(c.template_indptr, c.template_indices, c.slot_edge, c.out_ptr,
                        c.out_slot, net.tail, net.head, policy._in_template, policy._cost,
                        is_open, was_open, rows, edges.astype(np.int64), destination, times)
        assert np.array_equal(times, scipy_times(policy, is_open, destination))


def test_zero_cost_ties_fall_back_to_a_full_solve():
    """Zero-cost links make tight links that add nothing (two nodes could support each other):
    the repair re-solves those rows from scratch and still equals scipy."""
    s = cyclic_graph(1)
    policy = PolicySpec("hop", {"samples": 8}).build()
    policy.reset(s, 1)
    policy._cost[:, ::3] = 0.0
    c, net = policy._copies, s.network
    destination = s.robots[0].destination
    rng = np.random.default_rng(1)
    is_open = np.ones_like(policy._open_draw)
    rows = np.arange(policy.samples)
    times = np.empty((policy.samples, net.num_nodes))
    policy._solve(times, rows, is_open, destination)
    for _ in range(12):
        edges = rng.choice(net.num_edges, size=2, replace=False)
        was_open = is_open.copy()
        is_open[:, edges] = ~is_open[:, edges]
        compiled.repair(c.template_indptr, c.template_indices, c.slot_edge, c.out_ptr,
                        c.out_slot, net.tail, net.head, policy._in_template, policy._cost,
                        is_open, was_open, rows, edges.astype(np.int64), destination, times)
        assert np.array_equal(times, scipy_times(policy, is_open, destination))


def test_hop_episodes_equal_the_scipy_path(monkeypatch):
    s = random_scenario(4, nodes=14, robots=2)
    engine = GraphEngine()

    def outcomes():
        policy = PolicySpec("hop").build()
        return [[(r.path, r.arrival_time) for r in engine.run_episode(s, policy, k).robots]
                for k in range(30)]

    fast = outcomes()
    monkeypatch.setattr(hop, "_compiled_dijkstra", lambda: None)
    assert outcomes() == fast
