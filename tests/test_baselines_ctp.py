"""RAO*, DDP and HOP pinned to independent truths: Dijkstra, exhaustive beliefs, the oracle."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from scipy.special import logsumexp

from helpers import network_from_edges, random_scenario
from marvel_sumo.engine.graph import allowed_choices
from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN, Knowledge
from marvel_sumo.engine.observation import Observation, TeamView
from marvel_sumo.evaluate import episode_seeds, evaluate, run_episodes
from marvel_sumo.network.paths import shortest_time
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.planner import CostToGoCache
from marvel_sumo.policies.rao import RaoSearch, certainty_equivalent
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec


def observe(scenario: Scenario, robot: int, node: int, knowledge: Knowledge) -> Observation:
    return Observation(scenario, robot, node, 0.0, knowledge, TeamView(scenario),
                       allowed_choices(scenario, knowledge, robot, node), (node,))


def at_origin(scenario: Scenario, robot: int = 0, is_open=None) -> Observation:
    r = scenario.robots[robot]
    knowledge = Knowledge(scenario.p)
    is_open = np.ones(scenario.network.num_edges, bool) if is_open is None else is_open
    knowledge.reveal(scenario.network.out_of(r.origin), is_open)
    return observe(scenario, robot, r.origin, knowledge)


def policy_path(policy, scenario: Scenario) -> list[int]:
    """Follow ``policy`` from robot 0's origin on a world where everything is open."""
    obs = at_origin(scenario)
    edges = []
    while obs.node != scenario.robots[0].destination and len(edges) < 20:
        e = policy.decide(obs)
        edges.append(e)
        node = int(scenario.network.head[e])
        obs.knowledge.reveal(scenario.network.out_of(node),
                             np.ones(scenario.network.num_edges, bool))
        obs = observe(scenario, 0, node, obs.knowledge)
    return edges


@pytest.mark.parametrize("seed", range(5))
def test_rao_with_every_p_one_follows_dijkstra(seed):
    s = random_scenario(seed, nodes=8, robots=1)
    s = Scenario(s.name, s.network, s.robots, s.cost, UncertainSpec(edges={}), s.seed)
    policy = PolicySpec("rao").build()
    policy.reset(s, 0)
    r = s.robots[0]
    path = policy_path(policy, s)
    assert s.mu[path].sum() == pytest.approx(shortest_time(s.network, s.mu, r.origin,
                                                           r.destination))


def exhaustive_value(s: Scenario, destination: int, node: int, state: np.ndarray,
                     omega: float, branch: tuple, root: bool) -> tuple[float, float]:
    """(failure probability, (1/ω)·log E[exp(ω·C)·1{arrive}]) by expectimin over every belief,
    with the search's rules: no return to a belief without new knowledge; a belief from which D
    is unreachable on its known graph, or with no move left, fails; failure ranks first."""
    net = s.network
    if node == destination:
        return 0.0, 0.0
    if not np.isfinite(shortest_time(net, s.mu, node, destination, blocked=state == CLOSED)):
        return 1.0, -np.inf
    edges = net.out_of(node)
    if not root:
        edges = edges[state[edges] == OPEN]
    values = []
    for e in edges:
        j = int(net.head[e])
        unknown = net.out_of(j)
        unknown = unknown[state[unknown] == UNKNOWN]
        if not len(unknown) and (j, state.tobytes()) in branch:
            continue
        fail, logs, probs = 0.0, [], []
        for pattern in itertools.product((True, False), repeat=len(unknown)):
            is_open = np.array(pattern, dtype=bool)
            child = state.copy()
            child[unknown] = np.where(is_open, OPEN, CLOSED)
            prob = float(np.prod(np.where(is_open, s.p[unknown], 1 - s.p[unknown])))
            child_fail, child_f = exhaustive_value(s, destination, j, child, omega,
                                                   branch + ((j, child.tobytes()),), False)
            fail += prob * child_fail
            if child_f > -np.inf:
                logs.append(omega * child_f)
                probs.append(prob)
        f = s.mu[e] + logsumexp(logs, b=probs) / omega if logs else -np.inf
        values.append((round(fail, 12), f))
    return min(values) if values else (1.0, -np.inf)


def test_rao_value_equals_exhaustive_enumeration_on_a_tiny_ctp():
    rows = [(1, 2, 1.0), (2, 4, 1.0), (1, 3, 1.2), (3, 4, 0.6), (2, 3, 0.4), (3, 2, 0.4)]
    net = network_from_edges(rows)
    uncertain = {net.edge_by_ids(2, 4): 0.6, net.edge_by_ids(3, 4): 0.5}
    s = Scenario("ctp", net, (Robot("A", 0, 3, 5.0, 1.0),), cost=CostModel("free_flow", cv=0.0),
                 uncertain=UncertainSpec(edges=uncertain))
    obs = at_origin(s)
    search = RaoSearch(s, 3, CostToGoCache(s, s.mu), omega=2.0, max_nodes=10_000)
    root = search.solve(0, obs.knowledge, obs.choices)
    assert root.solved
    state = obs.knowledge.state.copy()
    fail, f = exhaustive_value(s, 3, 0, state, 2.0, ((0, state.tobytes()),), True)
    assert root.fail == pytest.approx(fail, abs=1e-12)
    assert root.f == pytest.approx(f, rel=1e-12)
    # the risk: both goal edges can be closed, a failure with probability 0.4 · 0.5
    assert fail == pytest.approx(0.2)


def test_rao_never_strands_itself_where_the_old_dead_end_penalty_did():
    """random_scenario(9): the search used to value a belief whose only moves return to the
    branch as a finite dead-end penalty, cheaper than going on; it stranded in 65 % of the
    episodes (J = 0 against LET 0.59); now it strands only where every policy must (the
    closures cut the destination off), as often as LET."""
    s = random_scenario(9, nodes=8, robots=1)
    rao = evaluate(s, PolicySpec("rao"), episodes=300, seed=0)
    let = evaluate(s, PolicySpec("let"), episodes=300, seed=0)
    stranded = rao["robots"][0]["failures"].get("stranded", 0)
    assert stranded <= let["robots"][0]["failures"].get("stranded", 0) < 0.2 * 300
    assert rao["team_sota"] >= let["team_sota"] - 0.02


def test_rao_certainty_equivalent_of_a_link_is_the_normal_mgf_without_truncation():
    s = random_scenario(0, nodes=6, robots=1)
    s = Scenario(s.name, s.network, s.robots, CostModel("free_flow", cv=0.2, floor=-50.0),
                 s.uncertain, s.seed)
    omega = 0.7
    ce = certainty_equivalent(s, omega)
    np.testing.assert_allclose(ce, s.mu + omega * s.sigma ** 2 / 2, rtol=1e-6)
    truncated = certainty_equivalent(random_scenario(0, nodes=6, robots=1), omega)
    assert (truncated >= s.mu).all()


def test_ddp_takes_the_first_open_edge_of_its_list_and_its_lists_converge():
    s = random_scenario(4, nodes=8, robots=1)
    s = s.with_robots((dataclasses.replace(s.robots[0], budget=4 * s.robots[0].budget),))
    fixed = {"zeta_from_budget": False}  # the list mechanics at the fixed ζ = 1
    policy = PolicySpec("ddp", fixed).build()
    policy.reset(s, 0)
    net = s.network
    rng = np.random.default_rng(1)
    checked = 0
    for node in range(net.num_nodes):
        if node == s.robots[0].destination or len(net.out_of(node)) < 2:
            continue
        knowledge = Knowledge(s.p)
        knowledge.reveal(net.out_of(node), rng.random(net.num_edges) < 0.7)
        obs = observe(s, 0, node, knowledge)
        if len(obs.choices) < 2:
            continue
        solved = policy.lists(obs)
        assert solved.converged and solved.rounds < policy.max_it
        if node not in solved.lists:
            continue  # outside the budget window: no list is solved there
        listed = solved.lists[node]
        first_open = next(int(e) for e in listed if knowledge.state[e] == OPEN)
        assert policy.decide(obs) == first_open
        longer = PolicySpec("ddp", {"max_it": solved.rounds + 5, **fixed}).build()
        longer.reset(s, 0)
        again = longer.lists(obs)
        assert all(np.array_equal(again.lists[v], solved.lists[v]) for v in solved.lists)
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize("seed", range(3))
def test_hop_never_beats_the_oracle_on_the_same_seeds(seed, b_first):
    scenarios = [random_scenario(seed, nodes=8, robots=2), b_first]
    for s in scenarios:
        seeds = list(episode_seeds(seed, 60))
        hop = list(run_episodes(s, PolicySpec("hop", {"samples": 32}), seeds))
        oracle = list(run_episodes(s, PolicySpec("oracle"), seeds))
        for mine, bound in zip(hop, oracle):
            for robot, best in zip(mine.robots, bound.robots):
                assert not robot.on_time or best.on_time
                if robot.arrival_time is not None and best.arrival_time is not None:
                    assert robot.arrival_time >= best.arrival_time - 1e-9


def test_hop_samples_come_from_its_own_seed(b_first):
    a, b = PolicySpec("hop").build(), PolicySpec("hop").build()
    a.reset(b_first, 5)
    b.reset(b_first, 5)
    assert np.array_equal(a._cost, b._cost)
    b.reset(b_first, 6)
    assert not np.array_equal(a._cost, b._cost)
