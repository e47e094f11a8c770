"""The DOT-rollout teacher: DOT where no teammate is at stake, a scout's detour where it pays."""

from __future__ import annotations

import numpy as np
from helpers import at_node_10

from marvel_sumo.engine import GraphEngine
from marvel_sumo.evaluate import episode_seeds
from marvel_sumo.marvel.teacher import DotRollout
from marvel_sumo.policies.base import PolicySpec


def test_detours_for_b_and_not_for_a(b_first, a_first):
    """Illustrative: robot A at node 10 scouts 13 -> 4 for B when B matters (λ_B 0.7), not when
    A does — and flags the first as a departure from DOT, which goes straight."""
    dot = PolicySpec("dot").build()
    for scenario, detour in ((b_first, True), (a_first, False)):
        teacher = DotRollout(samples=64)
        teacher.reset(scenario, 0)
        dot.reset(scenario, 0)
        obs = at_node_10(scenario)
        head = int(scenario.network.node_ids[scenario.network.head[teacher.decide(obs)]])
        assert (head == 13) is detour
        assert teacher.departed is detour
        assert int(scenario.network.node_ids[scenario.network.head[dot.decide(obs)]]) != 13


def test_is_dot_where_no_teammate_is_at_stake(b_first):
    """With one robot nothing it reveals helps a teammate: every decision is DOT's."""
    solo = b_first.with_robots(b_first.robots[1:], name="solo")
    teacher, dot = DotRollout(samples=8), PolicySpec("dot").build()
    engine = GraphEngine()
    for seed in episode_seeds(3, 20):
        mine, theirs = engine.run_episode(solo, teacher, seed), engine.run_episode(solo, dot, seed)
        assert mine.robots[0].path == theirs.robots[0].path
        assert not teacher.departed


def test_same_seed_same_decisions_and_better_than_dot_with_b_first(b_first):
    """Seeded (the same episodes twice give the same paths); on B first the detours pay: the
    teacher's team SOTA beats DOT's on the same 300 episodes."""
    engine = GraphEngine()
    seeds = list(episode_seeds(0, 300))
    runs = [[engine.run_episode(b_first, DotRollout(samples=16), s) for s in seeds[:20]]
            for _ in range(2)]
    assert [r.robots[0].path for r in runs[0]] == [r.robots[0].path for r in runs[1]]
    teacher = DotRollout(samples=16)
    dot = PolicySpec("dot").build()
    diff = np.array([engine.run_episode(b_first, teacher, s).team_sota
                     - engine.run_episode(b_first, dot, s).team_sota for s in seeds])
    assert diff.mean() - 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) > 0, diff.mean()
