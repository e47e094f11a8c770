"""HOP re-solves only the scenarios a reveal can change: its times equal a full re-solve."""

from __future__ import annotations

import numpy as np

from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.knowledge import CLOSED, OPEN
from marvel_sumo.policies import PolicySpec, hop


def run_checked(scenario, episodes: int, monkeypatch) -> dict:
    """HOP on ``episodes`` episodes, its times compared with a full re-solve at every call."""
    solve, moved = hop.HOP.distances, hop.HOP._moved
    seen = {"calls": 0, "skipped": 0}

    def checked(self, obs):
        found = solve(self, obs)
        k = obs.knowledge
        is_open = np.where(k.state == OPEN, True,
                           np.where(k.state == CLOSED, False, self._open_draw))
        full = self._copies.distances(np.where(is_open, self._cost, np.inf), obs.destination)
        np.testing.assert_array_equal(found, full)
        seen["calls"] += 1
        return found

    def counted(self, *args):
        out = moved(self, *args)
        seen["skipped"] += int((~out).sum())
        return out

    monkeypatch.setattr(hop.HOP, "distances", checked)
    monkeypatch.setattr(hop.HOP, "_moved", counted)
    policy, engine = PolicySpec("hop").build(), GraphEngine()
    for seed in range(episodes):
        engine.run_episode(scenario, policy, seed)
    return seen


def test_hop_times_equal_a_full_resolve_after_every_reveal(b_first, monkeypatch):
    assert run_checked(b_first, 30, monkeypatch)["calls"] > 30


def test_hop_skips_scenarios_a_reveal_cannot_change_on_siouxfalls(networks_dir, monkeypatch):
    from marvel_sumo.network import open_network
    from marvel_sumo.scenario import team_scenario
    seen = run_checked(team_scenario(open_network("SiouxFalls")), 20, monkeypatch)
    assert seen["calls"] > 20 and seen["skipped"] > 0
