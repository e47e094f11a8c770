"""Rewards: one small class per variant (the environment takes either by name or instance).

Both pay robot i on the scale of the team score J = Σ_j λ_j·1[arrival_j ≤ T_j] (paper eq. 1), so
the agents' rewards summed over an episode are J (``on_time``) or J minus a constant of the
start state (``surrogate``): maximising either maximises the team SOTA.
"""

from __future__ import annotations

from typing import Protocol

from marvel_sumo.engine.observation import Observation
from marvel_sumo.policies.expert import ToGoCache, robot_value
from marvel_sumo.scenario.model import Scenario


class Reward(Protocol):
    name: str

    def reset(self, scenario: Scenario, decision: Observation | None) -> None: ...

    def __call__(self, robot: int, on_time: bool | None, decision: Observation | None
                 ) -> float: ...


class OnTimeReward:
    """λ_i·1[arrival_i ≤ T_i] at the step robot i's mission ends (arrival or failure), else 0.

    ``on_time`` is None while the robot is under way, True / False once its mission ended.
    """

    name = "on_time"

    def reset(self, scenario: Scenario, decision: Observation | None) -> None:
        self.weights = [r.weight for r in scenario.robots]

    def __call__(self, robot: int, on_time: bool | None, decision: Observation | None) -> float:
        return self.weights[robot] if on_time else 0.0


class SurrogateReward:
    """The paper's per-step surrogate, as potential-based shaping: r_i = λ_i·(V_i(s′) − V_i(s)).

    V_i is robot i's sigmoid on-time surrogate S(z_i)·P_i on its least-μ path over the known graph
    (paper eq. 17–18, `marvel_sumo.policies.expert.robot_value`), and 1[arrival_i ≤ T_i] once its
    mission ended, so the sum over an episode is λ_i·(1[on time] − V_i(s₀)): the on-time reward
    minus a constant of the start state, with credit given as the robot's prospects change.
    """

    name = "surrogate"

    def __init__(self, surrogate: str = "sigmoid") -> None:
        self.surrogate = surrogate
        self._tables: ToGoCache | None = None

    def reset(self, scenario: Scenario, decision: Observation | None) -> None:
        if self._tables is None or not self._tables.serves(scenario):
            self._tables = ToGoCache(scenario)
        self.weights = [r.weight for r in scenario.robots]
        self.value = [self._value(i, None, decision) for i in range(len(scenario.robots))]

    def __call__(self, robot: int, on_time: bool | None, decision: Observation | None) -> float:
        value = self._value(robot, on_time, decision)
        reward = self.weights[robot] * (value - self.value[robot])
        self.value[robot] = value
        return reward

    def _value(self, robot: int, on_time: bool | None, decision: Observation | None) -> float:
        if on_time is not None:
            return float(on_time)
        if decision is None:
            return 0.0
        return robot_value(decision, self._tables, robot, self.surrogate)


REWARDS = {"on_time": OnTimeReward, "surrogate": SurrogateReward}
