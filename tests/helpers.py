"""Small networks and scenarios built in memory for engine and policy tests."""

from __future__ import annotations

import numpy as np

from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.network.tntp import LinkTable
from marvel_sumo.engine import Knowledge
from marvel_sumo.engine.observation import Observation, TeamView
from marvel_sumo.scenario.model import CostModel, Robot, Scenario, UncertainSpec


def network_from_edges(edges: list[tuple[int, int, float]], name: str = "toy", zones: int = 0,
                       first_thru_node: int = 1) -> RoadNetwork:
    """A network from ``(u, v, mean)`` rows with TNTP ids; lengths equal the means."""
    init, term, mu = (np.array(column) for column in zip(*edges))
    n = len(edges)
    nodes = int(max(init.max(), term.max()))
    links = LinkTable(zones=zones or nodes, nodes=nodes, first_thru_node=first_thru_node,
                      init=init.astype(np.int64), term=term.astype(np.int64),
                      capacity=np.full(n, 1000.0), length=mu.astype(float),
                      free_flow_time=mu.astype(float), b=np.full(n, 0.15), power=np.full(n, 4.0),
                      speed=np.zeros(n), toll=np.zeros(n), link_type=np.ones(n, dtype=np.int64))
    return RoadNetwork(name=name, links=links)


def random_scenario(seed: int, nodes: int = 7, robots: int = 2) -> Scenario:
    """A random strongly connected network (a ring plus chords) with a random team."""
    rng = np.random.default_rng(seed)
    edges = {(i, i % nodes + 1) for i in range(1, nodes + 1)}
    edges |= {(i % nodes + 1, i) for i in range(1, nodes + 1) if rng.random() < 0.5}
    for _ in range(nodes):
        u, v = rng.choice(np.arange(1, nodes + 1), 2, replace=False)
        edges.add((int(u), int(v)))
    rows = [(u, v, float(rng.uniform(0.5, 2.0))) for u, v in sorted(edges)]
    network = network_from_edges(rows, name=f"random{seed}")
    uncertain = {int(e): float(rng.uniform(0.3, 0.9))
                 for e in rng.choice(network.num_edges, size=network.num_edges // 3,
                                     replace=False)}
    base = Scenario(name=f"random{seed}", network=network, robots=(),
                    cost=CostModel(mean="free_flow", cv=(0.0, 0.4)),
                    uncertain=UncertainSpec(edges=uncertain), seed=seed)
    team = []
    weights = np.full(robots, 1.0 / robots)
    for i in range(robots):
        o, d = (int(x) for x in rng.choice(network.num_nodes, 2, replace=False))
        team.append(Robot(id=str(i), origin=o, destination=d,
                          budget=1.1 * base.let_time(o, d), weight=float(weights[i])))
    return base.with_robots(tuple(team))


def at_node_10(scenario, time: float = 1.0) -> Observation:
    """Robot A standing at node 10 at ``time``; B on its way 1 -> 2; nothing revealed yet."""
    net = scenario.network
    team = TeamView(scenario)
    a, b = 0, 1
    team.node[a] = net.index(10)
    team.since[a] = time
    team.next_node[b] = net.index(2)
    team.status[b] = "moving"
    knowledge = Knowledge(scenario.p)
    choices = net.out_of(net.index(10))
    return Observation(scenario=scenario, robot=a, node=net.index(10), time=time,
                       knowledge=knowledge, team=team, choices=choices,
                       path=(net.index(9), net.index(10)))
