"""DOT, PQL and FMA use the traversal probabilities p_e (issue 9): an exact (node, knowledge,
time) dynamic program, and a graph where ignoring p makes the exact-SOTA method lose to LET."""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
import pytest

from helpers import network_from_edges
from marvel_sumo.evaluate import evaluate
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.sota_table import solve_sota
from marvel_sumo.policies.time_grid import BinnedCosts, TimeGrid
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec
from test_baselines_sota import origin_observation


def random_dag(seed: int, nodes: int = 6) -> Scenario:
    """Edges i → j only for i < j (no node can be revisited), a third of them uncertain."""
    rng = np.random.default_rng(seed)
    rows = [(i, i + 1, float(rng.uniform(0.5, 1.5))) for i in range(1, nodes)]
    for i in range(1, nodes - 1):
        for j in range(i + 2, nodes + 1):
            if rng.random() < 0.5:
                rows.append((i, j, float(rng.uniform(0.5, 1.5) * (j - i))))
    net = network_from_edges(sorted(rows))
    chosen = rng.choice(net.num_edges, size=max(2, net.num_edges // 3), replace=False)
    uncertain = {int(e): float(rng.uniform(0.3, 0.9)) for e in chosen}
    base = Scenario(f"dag{seed}", net, (), cost=CostModel(mean="free_flow", cv=(0.1, 0.4)),
                    uncertain=UncertainSpec(edges=uncertain), seed=seed)
    return base.with_robots((Robot("A", 0, nodes - 1, 1.1 * base.let_time(0, nodes - 1), 1.0),))


def exact_value(s: Scenario, costs: BinnedCosts, horizon: int) -> np.ndarray:
    """V(origin, nothing known, r) for r = 0..horizon by brute force over (node, knowledge, r):
    on arrival at a node every joint state of its unknown out-edges is enumerated, the robot takes
    the open edge of the best expected continuation."""
    net, p = s.network, s.p
    goal = s.robots[0].destination

    @lru_cache(maxsize=None)
    def arrive(node: int, known: frozenset, r: int) -> float:
        if r < 0:
            return 0.0
        if node == goal:
            return 1.0
        out = [int(e) for e in net.out_of(node)]
        unknown = [e for e in out if p[e] < 1.0 and e not in dict(known)]
        total = 0.0
        for pattern in itertools.product((True, False), repeat=len(unknown)):
            prob = float(np.prod([p[e] if o else 1 - p[e] for e, o in zip(unknown, pattern)]))
            now = known | frozenset(zip(unknown, pattern))
            states = dict(now)
            open_edges = [e for e in out if p[e] >= 1.0 or states[e]]
            best = 0.0
            for e in open_edges:
                k, q = costs.of(e)
                best = max(best, sum(float(qi) * arrive(int(net.head[e]), now, r - int(ki))
                                     for ki, qi in zip(k, q)))
            total += prob * best
        return total

    return np.array([arrive(s.robots[0].origin, frozenset(), r) for r in range(horizon + 1)])


@pytest.mark.parametrize("seed", range(4))
def test_p_aware_dot_value_equals_an_exact_knowledge_state_program_without_revisits(seed):
    s = random_dag(seed)
    grid = TimeGrid(s.robots[0].budget / 40)
    horizon = grid.bins(s.robots[0].budget)
    costs = BinnedCosts(s, grid, horizon)
    table = solve_sota(s, costs, s.robots[0].destination, horizon, p=s.p)
    exact = exact_value(s, costs, horizon)
    assert exact.max() > 0.05
    np.testing.assert_allclose(table.value[s.robots[0].origin], exact, atol=1e-3)
    blind = solve_sota(s, costs, s.robots[0].destination, horizon)
    assert (blind.value[s.robots[0].origin] >= exact - 1e-6).all()  # p-blind is optimistic


def trap_scenario(budget: float = 2.4) -> Scenario:
    """Route U: 1 → 2 → 3 → 4 → 5, four short links (narrow spread), the last one uncertain
    (p = 0.4) and revealed only at node 4; route C: the single link 1 → 5, certain, lower mean,
    wide spread; from 4 a closed U falls back to 1. With the budget above both means, U is the
    better route *if open* (0.94 against 0.84) and a trap with p: 0.4 · 0.94."""
    rows = [(1, 2, 0.52), (2, 3, 0.52), (3, 4, 0.52), (4, 5, 0.52), (1, 5, 2.0), (4, 1, 0.3)]
    net = network_from_edges(rows)
    robot = Robot("A", 0, 4, budget, 1.0)
    return Scenario("trap", net, (robot,), cost=CostModel(mean="free_flow", cv=0.2),
                    uncertain=UncertainSpec(edges={3: 0.4}), seed=0)


def test_p_blind_dot_loses_to_let_where_p_matters_and_p_aware_dot_does_not():
    s = trap_scenario()
    scores = {}
    for label, spec in {"let": PolicySpec("let"),
                        "blind": PolicySpec("dot", {"p_aware": False}),
                        "aware": PolicySpec("dot")}.items():
        scores[label] = evaluate(s, spec, episodes=3000, seed=0)["team_sota"]
    assert scores["blind"] < scores["let"] - 0.3
    assert scores["aware"] >= scores["let"] - 1e-9


def test_p_aware_pql_and_fma_avoid_the_trap_their_p_blind_forms_take():
    s = trap_scenario()
    obs = origin_observation(s, is_open=np.ones(s.network.num_edges, bool))
    risky, safe = 0, 4  # the out-edges of node 1: 1→2 (route U) and 1→5 (route C)
    assert obs.choices.tolist() == [risky, safe]
    for name in ("pql", "fma"):
        blind = PolicySpec(name, {"p_aware": False}).build()
        blind.reset(s, 0)
        aware = PolicySpec(name).build()
        aware.reset(s, 0)
        assert blind.decide(obs) == risky, name
        assert aware.decide(obs) == safe, name


def test_prepared_plans_change_no_decision(b_first):
    """`DOT.prepare` (the MARVEL features solve every robot's origin plan at reset, out of the
    first decision's latency) leaves every decision as it was."""
    from helpers import random_scenario
    from marvel_sumo.engine import GraphEngine

    plain, prepared = PolicySpec("dot").build(), PolicySpec("dot").build()

    class Prepared:
        name = "dot-prepared"

        def reset(self, scenario, seed):
            prepared.reset(scenario, seed)
            prepared.prepare(scenario)

        def decide(self, obs):
            return prepared.decide(obs)

    engine = GraphEngine()
    for scenario in (b_first, random_scenario(4), random_scenario(9, nodes=9)):
        for seed in range(25):
            mine, theirs = (engine.run_episode(scenario, p, seed) for p in (Prepared(), plain))
            assert [r.path for r in mine.robots] == [r.path for r in theirs.robots]
            assert mine.team_sota == theirs.team_sota
