"""Recorded episodes: a policy gets a recorded episode only when it would have made exactly its
decisions, and then its result is the one the engine gives it."""

from __future__ import annotations

from dataclasses import dataclass, field

from marvel_sumo.engine import GraphEngine
from marvel_sumo.engine.replay import Replays
from marvel_sumo.policies import PolicySpec

from helpers import random_scenario


@dataclass
class Remembering:
    """``let`` that keeps its first observation's team view and defers to it later: a policy
    that holds on to the engine's objects must see them change as in a real episode."""

    inner: object = field(default_factory=lambda: PolicySpec("let").build())
    name: str = "remembering"

    def reset(self, scenario, seed):
        self.inner.reset(scenario, seed)
        self.first = None

    def decide(self, obs):
        self.first = self.first or obs
        moving = sum(1 for s in self.first.team.status if s == "moving")
        choices = obs.choices
        return int(choices[-1]) if moving and len(choices) > 1 and obs.time > 2 else \
            self.inner.decide(obs)


def test_replayed_results_are_the_engines_own(tmp_path, b_first):
    engine = GraphEngine()
    scenarios = [b_first, random_scenario(3, nodes=9), random_scenario(5, nodes=9)]
    names = ["let", "reliable", "hop", "dot"]
    for scenario in scenarios:
        replays = Replays(tmp_path, "graph")
        for seed in range(12):
            for name in names:
                policy = PolicySpec(name).build()
                replayed = replays.run(scenario, policy, seed, engine.run_episode)
                assert replayed == engine.run_episode(scenario, PolicySpec(name).build(), seed)
            policy = Remembering()
            assert replays.run(scenario, policy, seed, engine.run_episode) == \
                engine.run_episode(scenario, Remembering(), seed)
        runs = 12 * (len(names) + 1)
        assert replays.replayed + replays.simulated == runs
        assert replays.replayed > 0, "let, reliable and hop agree on some episodes"


def test_records_are_shared_through_the_folder(tmp_path, b_first):
    engine = GraphEngine()
    first = Replays(tmp_path, "graph")
    results = [first.run(b_first, PolicySpec("let").build(), seed, engine.run_episode)
               for seed in range(6)]
    assert first.simulated == 6 and first.replayed == 0
    later = Replays(tmp_path, "graph")  # another process, or a later run
    calls = []

    def simulate(*args):
        calls.append(args)
        return engine.run_episode(*args)

    again = [later.run(b_first, PolicySpec("let").build(), seed, simulate) for seed in range(6)]
    assert again == results and later.replayed == 6 and not calls
    other = Replays(tmp_path, "another-setting")  # a different engine setting shares nothing
    other.run(b_first, PolicySpec("let").build(), 0, engine.run_episode)
    assert other.simulated == 1


def test_a_damaged_record_is_only_a_lost_shortcut(tmp_path, b_first):
    engine = GraphEngine()
    replays = Replays(tmp_path, "graph")
    expected = replays.run(b_first, PolicySpec("let").build(), 1, engine.run_episode)
    for record in tmp_path.rglob("*.pkl"):
        record.write_bytes(b"not a pickle")
    fresh = Replays(tmp_path, "graph")
    assert fresh.run(b_first, PolicySpec("let").build(), 1, engine.run_episode) == expected
    assert fresh.simulated == 1
