"""The Bayes-optimal team policy of a small scenario: exact dynamic programming on a time grid.

DESIGN §1: "on small scenarios (the illustrative one) the exact team optimum is computable by
dynamic programming over (positions, knowledge, time); it is the true target there". This is
that program, with time on the grid of `marvel_sumo.policies.time_grid` (δ = T_max / ``bins``,
each link's cost split between neighbouring bins so that it keeps its mean).

State at the end of bin t: each robot is *done* (arrived, stranded or past its time bound) or
*moving* on edge e since its departure bin s and not arrived yet; plus the knowledge of every
uncertain edge (unknown / open / closed). Travel times are the team's private uncertainty: a
moving robot's arrival is not known before it happens, only its hazard
h = q_e[a] / Σ_{k ≥ a} q_e[k], a = t + 1 − s, the chance that it arrives at bin t + 1. So

    W(t, S, K) = Σ_{A ⊆ moving} Π_{j ∈ A} h_j Π_{j ∉ A} (1 − h_j) · D(t + 1, S, K, A),

where D is what happens when the robots of A arrive at t + 1 at the heads of their edges: one at
its destination scores λ_j·w_j(t + 1); the others reveal the unknown out-edges of their nodes
(every outcome, weighted by p_e), then choose their next edges jointly to maximise the
expectation of W(t + 1, ·). w_j(k) = clip(T_j/δ − k + ½, 0, 1) reads the on-time indicator
1[kδ ≤ T_j] with a half-bin interpolation (the same linearisation as the split costs). Nothing
scores after the largest budget, so W = 0 beyond it. The team value is D at bin 0 with every
robot at its origin — the exact team SOTA of eq. (1) up to the grid.

The engine runs in continuous time; a decision at time τ is read at bin round(τ/δ), a moving
teammate at bin round(since/δ) of its departure. Memoised over the states the team can reach,
the program suits scenarios like the illustrative one (2 robots, one uncertain edge: about 10⁶
states at the default grid, tens of seconds once per scenario and process); ``max_states``
stops it with a clear error on anything larger.
"""

from __future__ import annotations

import itertools
import sys
from dataclasses import dataclass, field

import numpy as np

from marvel_sumo.engine.knowledge import CLOSED, OPEN, UNKNOWN
from marvel_sumo.engine.observation import ARRIVED, DECIDING, FAILED, Observation
from marvel_sumo.errors import MarvelError
from marvel_sumo.policies.base import register
from marvel_sumo.policies.lru import same_costs
from marvel_sumo.policies.time_grid import BinnedCosts, TimeGrid
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

_DONE = -1
_NEGLIGIBLE = 1e-13  # branches less likely than this are dropped
_TIE = 1e-12
_KEEP = 4  # programs kept per policy (training alternates between scenarios)
_MAX_NODES, _MAX_UNCERTAIN = 64, 12  # beyond these the joint state space is out of reach


class TeamProgram:
    """W of the module docstring for one scenario, memoised.

    Robot states are ints: ``_DONE``, or ``edge · stride + departure bin``; knowledge is the
    base-3 code Σ_u state_u·3^u over the scenario's uncertain edges (``UNKNOWN``/``OPEN``/
    ``CLOSED``).
    """

    def __init__(self, scenario: Scenario, bins: int, max_states: int) -> None:
        net = scenario.network
        uncertain = int((scenario.p < 1.0).sum())
        if net.num_nodes > _MAX_NODES or uncertain > _MAX_UNCERTAIN:
            raise MarvelError(f"team-dp: {scenario.name} has {net.num_nodes} nodes and "
                              f"{uncertain} uncertain edges; the exact team program is meant "
                              f"for small scenarios (at most {_MAX_NODES} nodes and "
                              f"{_MAX_UNCERTAIN} uncertain edges, like the illustrative one)")
        self.scenario = scenario
        self.robots = scenario.robots
        self.grid = TimeGrid(max(r.budget for r in scenario.robots) / bins)
        self.horizon = int(np.ceil(max(r.budget for r in scenario.robots) / self.grid.delta)) + 1
        self.stride = self.horizon + 2
        self.max_states = max_states
        costs = BinnedCosts(scenario, self.grid, self.horizon)
        zero = [int(e) for e in range(net.num_edges) if costs.min_bin[e] < 1]
        if zero:
            tail, head = net.node_ids[net.tail[zero[0]]], net.node_ids[net.head[zero[0]]]
            raise MarvelError(f"team-dp: edge {tail}->{head} can take less than one bin "
                              f"(δ = {self.grid.delta:g}); use more bins (--set bins=...)")
        # per edge: the hazard q[a] / P(k ≥ a) of arriving after a bins, indexed by a
        self.hazard = []
        for e in range(net.num_edges):
            k, q = costs.of(e)
            pmf = np.zeros(self.stride + 1)
            inside = k <= self.stride
            pmf[k[inside]] = q[inside]
            pmf /= pmf.sum()
            survival = np.cumsum(pmf[::-1])[::-1]
            self.hazard.append(np.divide(pmf, survival, out=np.ones_like(pmf),
                                         where=survival > _NEGLIGIBLE).tolist())
        self.head = net.head.tolist()
        self.uncertain = [int(e) for e in np.flatnonzero(scenario.p < 1.0)]
        slot = {e: u for u, e in enumerate(self.uncertain)}
        self.p_open = [float(scenario.p[e]) for e in self.uncertain]
        self.power = [3 ** u for u in range(len(self.uncertain))]
        # per node: its certain out-edges and its uncertain ones (edge, slot)
        self.sure = [[int(e) for e in net.out_of(v) if int(e) not in slot]
                     for v in range(net.num_nodes)]
        self.unsure = [[(int(e), slot[int(e)]) for e in net.out_of(v) if int(e) in slot]
                       for v in range(net.num_nodes)]
        self.is_zone = net.is_zone.tolist()
        # per node: the uncertain slots whose tail can be reached from it (itself included)
        reach = _reachable(net.tail, net.head, net.num_nodes)
        tails = net.tail[self.uncertain] if self.uncertain else np.zeros(0, dtype=np.int64)
        self.ahead = [[u for u, v in enumerate(tails.tolist()) if reach[node, v]]
                      for node in range(net.num_nodes)]
        budgets = [r.budget / self.grid.delta for r in scenario.robots]
        self.on_time = [[min(1.0, max(0.0, b - k + 0.5)) for k in range(self.horizon + 2)]
                        for b in budgets]
        self.bound = [int(2 * b) for b in budgets]  # the engine's time bound, 2·T_j
        self.weight = [r.weight for r in scenario.robots]
        self.memo: dict[tuple, float] = {}

    # --- the recursion ------------------------------------------------------------------
    def value(self, t: int, states: tuple[int, ...], code: int) -> float:
        """W(t, S, K)."""
        key = (t, states, code)
        found = self.memo.get(key)
        if found is not None:
            return found
        if len(self.memo) >= self.max_states:
            raise MarvelError(f"team-dp: more than {self.max_states} states; the exact team "
                              "program is meant for small scenarios (the illustrative one)")
        total = 0.0
        moving = [j for j, x in enumerate(states) if x != _DONE]
        free = [j for j in moving if not self._touches(states[j], code)] \
            if len(moving) > 1 else []
        if free and t < self.horizon:
            # a robot that can reach no unknown edge is independent of the others from here
            rest = list(states)
            for j in free:
                rest[j] = _DONE
                alone = [_DONE] * len(states)
                alone[j] = states[j]
                total += self.value(t, tuple(alone), code)
            total += self.value(t, tuple(rest), code)
        elif t < self.horizon and moving:
            chances = []
            for j in moving:
                edge, since = divmod(states[j], self.stride)
                a = t + 1 - since
                chances.append(self.hazard[edge][a] if a < len(self.hazard[edge]) else 1.0)
            for arrive in itertools.product((False, True), repeat=len(moving)):
                chance = 1.0
                for h, yes in zip(chances, arrive):
                    chance *= h if yes else 1.0 - h
                if chance < _NEGLIGIBLE:
                    continue
                if not any(arrive):
                    total += chance * self.value(t + 1, states, code)
                    continue
                arrived = [(j, self.head[states[j] // self.stride])
                           for j, yes in zip(moving, arrive) if yes]
                total += chance * self.arrive(t + 1, states, code, arrived)
        self.memo[key] = total
        return total

    def _touches(self, state: int, code: int) -> bool:
        """Whether a robot moving in ``state`` can still reach an unknown edge's tail."""
        return any((code // self.power[u]) % 3 == UNKNOWN
                   for u in self.ahead[self.head[state // self.stride]])

    def arrive(self, t: int, states: tuple[int, ...], code: int,
               arrived: list[tuple[int, int]]) -> float:
        """D(t, S, K, A): the robots of ``arrived`` stand at their nodes at bin t."""
        after = list(states)
        reward = 0.0
        deciders = []
        for j, node in arrived:
            after[j] = _DONE
            if node == self.robots[j].destination:
                reward += self.weight[j] * self.on_time[j][min(t, self.horizon + 1)]
            elif t <= self.bound[j]:
                deciders.append((j, node))
        if not deciders:
            return reward + self.value(t, tuple(after), code)
        total = 0.0
        for chance, revealed in self.reveals(code, [node for _, node in deciders]):
            total += chance * self.best(t, after, revealed, deciders)[0]
        return reward + total

    def reveals(self, code: int, nodes: list[int]) -> list[tuple[float, int]]:
        """Every outcome of revealing the unknown out-edges of ``nodes``: (chance, new code)."""
        slots = sorted({u for v in nodes for _, u in self.unsure[v]
                        if (code // self.power[u]) % 3 == UNKNOWN})
        outcomes = []
        for states in itertools.product((OPEN, CLOSED), repeat=len(slots)):
            chance, new = 1.0, code
            for u, state in zip(slots, states):
                chance *= self.p_open[u] if state == OPEN else 1.0 - self.p_open[u]
                new += state * self.power[u]
            if chance > 0.0:
                outcomes.append((chance, new))
        return outcomes

    def choices(self, j: int, node: int, code: int) -> list[int]:
        """The edges robot j may take at ``node`` (the engine's `allowed_choices`)."""
        if self.is_zone[node] and node != self.robots[j].origin:
            return []
        return self.sure[node] + [e for e, u in self.unsure[node]
                                  if (code // self.power[u]) % 3 == OPEN]

    def best(self, t: int, after: list[int], code: int, deciders: list[tuple[int, int]]
             ) -> tuple[float, tuple[int, ...]]:
        """max over the deciders' joint choices of W(t, ·): (value, the choices)."""
        options = [self.choices(j, node, code) or [_DONE] for j, node in deciders]
        best_value, best_joint = -1.0, ()
        for joint in itertools.product(*options):
            states = list(after)
            for (j, _), edge in zip(deciders, joint):
                states[j] = _DONE if edge == _DONE else edge * self.stride + t
            v = self.value(t, tuple(states), code)
            if v > best_value + _TIE:
                best_value, best_joint = v, joint
        return best_value, best_joint

    def team_value(self) -> float:
        """The team's optimal expected Σ λ_j·1[on time]: D at bin 0, everyone at the origin."""
        start = [_DONE] * len(self.robots)
        arrived = [(j, r.origin) for j, r in enumerate(self.robots)]
        return self.arrive(0, tuple(start), 0, arrived)

    # --- reading the engine's state -------------------------------------------------------
    def decide(self, obs: Observation) -> int:
        """The deciding robot's edge of the best joint choice from the team's current state."""
        team = obs.team
        t = int(round(obs.time / self.grid.delta))
        code = sum(int(obs.knowledge.state[e]) * self.power[u]
                   for u, e in enumerate(self.uncertain))
        after = []
        deciders = [(obs.robot, obs.node)]
        net = obs.scenario.network
        for j in range(len(self.robots)):
            if j == obs.robot or team.status[j] in (ARRIVED, FAILED):
                after.append(_DONE)
            elif team.status[j] == DECIDING:
                after.append(_DONE)
                deciders.append((j, int(team.node[j])))
            else:
                edge = net.edge(int(team.node[j]), int(team.next_node[j]))
                since = min(int(round(team.since[j] / self.grid.delta)), t)
                after.append(edge * self.stride + since)
        _, joint = self.best(t, after, code, deciders)
        return int(joint[0]) if joint and joint[0] != _DONE else int(obs.choices[0])


def _same_problem(a: Scenario, b: Scenario) -> bool:
    """Whether two scenarios pose the same team problem (so one program serves both)."""
    return a is b or (same_costs(a, b) and a.robots == b.robots and np.array_equal(a.p, b.p))


def _reachable(tail: np.ndarray, head: np.ndarray, n: int) -> np.ndarray:
    """``[n, n]`` booleans: v can be reached from u (u itself included)."""
    reach = np.eye(n, dtype=bool)
    reach[tail, head] = True
    for _ in range(max(1, int(np.ceil(np.log2(max(n, 2))))) + 1):
        reach = (reach.astype(np.int64) @ reach.astype(np.int64)) > 0
    return reach


@register("team-dp", "the exact Bayes-optimal team policy: DP over positions, knowledge and "
          "time bins (small scenarios only)")
@dataclass
class TeamDP:
    """The policy of `TeamProgram` (module docstring); one program per scenario, kept.

    Args:
        bins: grid bins up to the team's largest budget (δ = T_max / bins).
        max_states: memoised states allowed before it gives up (small scenarios only).
    """

    bins: int = ranged(240, 10)
    max_states: int = ranged(3_000_000, 1000)
    name: str = field(default="team-dp", init=False)
    _programs: list[TeamProgram] = field(default_factory=list, init=False, repr=False)
    _program: TeamProgram | None = field(default=None, init=False, repr=False)

    def reset(self, scenario: Scenario, seed: int) -> None:
        for program in self._programs:
            if _same_problem(program.scenario, scenario):
                self._program = program
                return
        # the recursion is as deep as the grid; give it room (frames, not memory)
        sys.setrecursionlimit(max(sys.getrecursionlimit(), 20 * self.bins + 1000))
        self._program = TeamProgram(scenario, self.bins, self.max_states)
        self._programs = [self._program, *self._programs[:_KEEP - 1]]

    def decide(self, obs: Observation) -> int:
        return self._program.decide(obs)

    def settled(self, obs: Observation) -> int:
        """The choice where nothing unknown is at stake (training's cheap label): exact too."""
        return self._program.decide(obs)

    def team_value(self) -> float:
        """The exact team value of the scenario last reset on."""
        return self._program.team_value()
