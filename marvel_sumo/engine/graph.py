"""The graph engine: continuous-time, discrete-event team episodes by the rules of DESIGN §1.

Events are robot arrivals at nodes, processed in time order. All arrivals at the same instant are
revealed first (the origin counts, at time 0), then the robots standing there decide in robot
order, so a tie never hides a simultaneous reveal from a teammate. Robots interact only through
the shared knowledge.
"""

from __future__ import annotations

import heapq
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from marvel_sumo.engine.knowledge import OPEN, Knowledge
from marvel_sumo.engine.observation import (ARRIVED, DECIDING, FAILED, MOVING, Observation, TeamView,
                                            policy_seed)
from marvel_sumo.engine.result import (LATE, STEP_LIMIT, STRANDED, TIME_BOUND, EpisodeResult,
                                       Reveal, RobotOutcome)
from marvel_sumo.engine.world import World
from marvel_sumo.errors import PolicyError
from marvel_sumo.scenario.model import Scenario


def allowed_choices(scenario: Scenario, knowledge: Knowledge, robot: int, node: int
                    ) -> np.ndarray:
    """The open out-edges of ``node`` that robot ``robot`` may take (zones: only from its origin)."""
    net = scenario.network
    if net.is_zone[node] and node != scenario.robots[robot].origin:
        return net.out_of(node)[:0]
    edges = net.out_of(node)
    return edges[knowledge.state[edges] == OPEN]


@dataclass(frozen=True)
class GraphEngine:
    """Runs episodes on the graph model.

    Args:
        time_bound_factor: a robot still travelling after ``factor · budget`` fails ("time_bound").
        max_steps: decisions allowed per robot (default ``4 · |V|``) before it fails ("step_limit").
    """

    time_bound_factor: float = 2.0
    max_steps: int | None = None
    name: str = "graph"

    def run_episode(self, scenario: Scenario, policy, episode_seed: int) -> EpisodeResult:
        """One episode of ``policy`` on ``scenario`` with the truth drawn from ``episode_seed``."""
        world = World(scenario, episode_seed)
        net = scenario.network
        robots = scenario.robots
        knowledge = Knowledge(scenario.p)
        team = TeamView(scenario)
        max_steps = self.max_steps or 4 * net.num_nodes
        outcomes = [RobotOutcome(robot=i, path=[r.origin]) for i, r in enumerate(robots)]
        reveals: list[Reveal] = []
        traversals: list[defaultdict[int, int]] = [defaultdict(int) for _ in robots]
        policy.reset(scenario, policy_seed(episode_seed))
        shown = knowledge.view()
        events = [(0.0, i) for i in range(len(robots))]
        heapq.heapify(events)
        while events:
            now = events[0][0]
            arriving = []
            while events and events[0][0] == now:
                arriving.append(heapq.heappop(events)[1])
            arriving.sort()
            for i in arriving:
                node = int(team.node[i] if team.next_node[i] < 0 else team.next_node[i])
                team.node[i], team.next_node[i], team.since[i] = node, -1, now
                if node == robots[i].destination:
                    team.status[i] = ARRIVED
                    outcome = outcomes[i]
                    outcome.arrival_time = now
                    outcome.on_time = now <= robots[i].budget
                    outcome.failure = None if outcome.on_time else LATE
                    continue
                team.status[i] = DECIDING
                for e in knowledge.reveal(net.out_of(node), world.is_open):
                    reveals.append(Reveal(edge=e, time=now, open=bool(world.is_open[e]), robot=i))
            for i in arriving:
                if team.status[i] != DECIDING:
                    continue
                node = int(team.node[i])
                outcome = outcomes[i]
                choices = allowed_choices(scenario, knowledge, i, node)
                failure = (STRANDED if len(choices) == 0 else
                           TIME_BOUND if now > self.time_bound_factor * robots[i].budget else
                           STEP_LIMIT if outcome.decisions >= max_steps else None)
                if failure:
                    team.status[i] = FAILED
                    outcome.failure = failure
                    continue
                obs = Observation(scenario=scenario, robot=i, node=node, time=now,
                                  knowledge=shown, team=team, choices=choices,
                                  path=tuple(outcome.path))
                edge = int(policy.decide(obs))
                if edge not in choices:
                    raise PolicyError(f"policy {getattr(policy, 'name', policy)!r} chose edge "
                                      f"{edge}, not an open out-edge of node "
                                      f"{net.node_ids[node]} (choices {choices.tolist()})")
                cost = world.cost(i, edge, traversals[i][edge])
                traversals[i][edge] += 1
                outcome.decisions += 1
                head = int(net.head[edge])
                outcome.path.append(head)
                team.next_node[i], team.status[i] = head, MOVING
                heapq.heappush(events, (now + cost, i))
        return EpisodeResult(seed=episode_seed, engine=self.name, robots=outcomes,
                             reveals=reveals, weights=tuple(r.weight for r in robots))
