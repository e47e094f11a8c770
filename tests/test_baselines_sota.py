"""DOT, PQL and FMA pinned to independent truths: brute force over policies, Monte Carlo, bounds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from helpers import network_from_edges, random_scenario
from marvel_sumo.engine.graph import GraphEngine, allowed_choices
from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.observation import Observation, TeamView
from marvel_sumo.network.paths import follow_path
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.fma import lateness_bound
from marvel_sumo.policies.link_moments import cumulants
from marvel_sumo.policies.sota_table import solve_sota
from marvel_sumo.policies.time_grid import BinnedCosts, TimeGrid
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec


def certain_scenario(rows, origin, destination, budget, cv=0.3, seed=0) -> Scenario:
    """One robot on a network without uncertain edges (TNTP ids = index + 1)."""
    net = network_from_edges(rows)
    robot = Robot("A", net.index(origin), net.index(destination), budget, 1.0)
    return Scenario("toy", net, (robot,), cost=CostModel(mean="free_flow", cv=cv),
                    uncertain=UncertainSpec(edges={}), seed=seed)


def origin_observation(scenario: Scenario, robot: int = 0, is_open=None) -> Observation:
    r = scenario.robots[robot]
    knowledge = Knowledge(scenario.p)
    is_open = np.ones(scenario.network.num_edges, bool) if is_open is None else is_open
    knowledge.reveal(scenario.network.out_of(r.origin), is_open)
    return Observation(scenario, robot, r.origin, 0.0, knowledge, TeamView(scenario),
                       allowed_choices(scenario, knowledge, robot, r.origin), (r.origin,))


def path_on_time_on_grid(costs: BinnedCosts, path: list[int], bins: int) -> float:
    """P(Σ binned costs ≤ bins) along a fixed path: convolution of the link pmfs."""
    pmf = np.array([1.0])
    for e in path:
        k, q = costs.of(e)
        link = np.zeros(k.max() + 1)
        link[k] = q
        pmf = np.convolve(pmf, link)
    return float(pmf[:bins + 1].sum())


DIAMOND = [(1, 2, 1.0), (1, 3, 1.6), (2, 3, 0.5), (2, 4, 2.0), (3, 4, 1.1)]


def test_dot_value_equals_brute_force_over_all_policies():
    s = certain_scenario(DIAMOND, 1, 4, budget=3.0, cv=0.4)
    grid = TimeGrid.for_scenario(s, 0.01, max_bins=6)
    horizon = grid.bins(3.0)
    costs = BinnedCosts(s, grid, horizon)
    table = solve_sota(s, costs, 3, horizon)
    net = s.network
    deciders = [0, 1]  # node indices with two out-edges
    states = [(v, r) for v in deciders for r in range(horizon + 1)]
    best = 0.0
    for picks in itertools.product((0, 1), repeat=len(states)):
        policy = {state: net.out_of(state[0])[pick] for state, pick in zip(states, picks)}
        value = {}

        def evaluate(v: int, r: int) -> float:
            if r < 0:
                return 0.0
            if v == 3:
                return 1.0
            if (v, r) not in value:
                e = policy[(v, r)] if (v, r) in policy else net.out_of(v)[0]
                k, q = costs.of(int(e))
                value[(v, r)] = float(sum(qi * evaluate(int(net.head[e]), r - ki)
                                          for ki, qi in zip(k, q)))
            return value[(v, r)]
        best = max(best, evaluate(0, horizon))
    assert table.value[0, horizon] == pytest.approx(best, abs=1e-6)  # float32 table
    assert 0.2 < best < 1.0


def test_dot_value_agrees_with_monte_carlo_of_its_own_policy():
    s = certain_scenario(DIAMOND, 1, 4, budget=2.9, cv=0.3)
    obs = origin_observation(s)
    policy = PolicySpec("dot").build()
    policy.reset(s, 0)
    value = policy.edge_values(obs, obs.choices, policy._grid.bins(2.9)).max()
    engine = GraphEngine()
    episodes = 4000
    on_time = np.mean([engine.run_episode(s, policy, k).robots[0].on_time
                       for k in range(episodes)])
    se = np.sqrt(value * (1 - value) / episodes)
    assert abs(on_time - value) < 4 * se + 0.01  # MC error + grid precision (δ = 0.01)


@pytest.mark.parametrize("seed", range(6))
def test_dot_value_is_at_least_the_let_paths_on_time_probability(seed):
    s = random_scenario(seed, nodes=7, robots=1)
    s = Scenario(s.name, s.network, s.robots, s.cost, UncertainSpec(edges={}), s.seed)
    r = s.robots[0]
    grid = TimeGrid.for_scenario(s, 0.01, 300)
    horizon = grid.bins(r.budget)
    costs = BinnedCosts(s, grid, horizon)
    table = solve_sota(s, costs, r.destination, horizon)
    net = s.network
    distance, _ = s.reverse_graph.cost_to_go(s.mu, r.destination)
    let_path = follow_path(net, s.mu, distance, r.origin, r.destination)
    let_value = path_on_time_on_grid(costs, let_path, horizon)
    dot_value = max(table.edge_value(costs, int(e), int(net.head[e]), horizon)
                    for e in net.out_of(r.origin))
    assert dot_value >= let_value - 1e-6


def test_p_blind_dot_table_is_resolved_only_for_closures_it_uses():
    s = random_scenario(0, nodes=7, robots=1)
    policy = PolicySpec("dot", {"p_aware": False}).build()
    policy.reset(s, 0)
    obs = origin_observation(s)
    table = policy.table(obs)
    unknown = [int(e) for e in s.uncertain_edges if obs.knowledge.unknown[e]]
    unused = [e for e in unknown if not table.used[e]]
    used = [e for e in unknown if table.used[e]]
    assert unused and used

    def after_closing(edge: int):
        knowledge = obs.knowledge.copy()
        knowledge.reveal(np.array([edge]), np.zeros(s.network.num_edges, bool))
        return policy.table(Observation(s, 0, obs.node, 0.0, knowledge, obs.team, obs.choices,
                                        obs.path))
    assert after_closing(unused[0]) is table
    assert after_closing(used[0]) is not table


def test_fma_bound_covers_the_monte_carlo_late_probability_of_its_path():
    rows = [(1, 2, 1.0), (2, 5, 1.0), (1, 3, 1.1), (3, 5, 0.8), (1, 4, 0.7), (4, 5, 1.5),
            (2, 3, 0.3)]
    s = certain_scenario(rows, 1, 5, budget=2.6, cv=0.35, seed=4)
    obs = origin_observation(s)
    policy = PolicySpec("fma", {"score": "markov"}).build()
    policy.reset(s, 0)
    plan = policy.plan(obs)
    path = np.array(plan.path)
    rng = np.random.default_rng(0)
    draws = s.travel_time.quantile(s.mu[path], s.sigma[path],
                                   rng.random((200_000, len(path)))).sum(axis=1)
    late = float(np.mean(draws >= 2.6))
    assert plan.bound >= late
    kappa = cumulants(s.travel_time.raw_moments(s.mu, s.sigma, 4))
    net = s.network
    distance, _ = s.reverse_graph.cost_to_go(s.mu, 4)
    let_path = follow_path(net, s.mu, distance, 0, 4)
    let_bound = lateness_bound(kappa[:, let_path].sum(axis=1, keepdims=True), 2.6)[0]
    assert plan.bound <= let_bound + 1e-12


def test_pql_q_values_approach_dot_values_on_two_routes():
    rows = [(1, 2, 1.0), (2, 4, 1.0), (1, 3, 0.8), (3, 4, 1.1)]
    s = certain_scenario(rows, 1, 4, budget=2.4, cv=0.3, seed=2)
    s = s.with_robots(s.robots)
    obs = origin_observation(s)
    pql = PolicySpec("pql", {"max_bins": 60}).build()
    pql.reset(s, 0)
    q = pql.table(obs)
    dot = PolicySpec("dot", {"max_bins": 60}).build()
    dot.reset(s, 0)
    horizon = dot._grid.bins(2.4)
    assert pql._grid == dot._grid
    gaps = [abs(q.value(int(e), r) - dot.edge_values(obs, np.array([e]), r)[0])
            for e in obs.choices for r in range(horizon + 1)]
    assert np.mean(gaps) < 0.01 and max(gaps) < 0.06
