"""SUMO bundles for the tests, converted once per test session into pytest's temporary folder."""

from __future__ import annotations

import functools
from dataclasses import replace
from pathlib import Path

import numpy as np

from marvel_sumo.network import open_network
from marvel_sumo.scenario import CostModel, Scenario, team_scenario
from marvel_sumo.sumo import Bundle, convert_network
from marvel_sumo.sumo.convert import ConvertOptions

SHARED_NETWORKS = ("SiouxFalls", "Anaheim", "Winnipeg", "Barcelona", "Eastern-Massachusetts",
                   "Berlin-Friedrichshain", "Berlin-Mitte-Center")


@functools.cache
def bundle_for(name: str, base: Path) -> Bundle:
    """The bundle of network ``name`` with unrouted background trips (the equilibrium
    assignment is tested on its own: on the big networks it takes minutes), converted at most
    once per session."""
    return convert_network(open_network(name), base / "bundles" / name,
                           options=ConvertOptions(assignment="none"))


def random_mission(network_name: str, robots: int = 3, fraction: float = 0.3, seed: int = 1
                   ) -> Scenario:
    """A random team on a shared network with many uncertain edges (so closures happen)."""
    return team_scenario(open_network(network_name), robots, 1.2, seed,
                         cost=CostModel(mean="free_flow"), fraction=fraction,
                         rng=np.random.default_rng(seed), name=f"{network_name}_test")


def user_equilibrium(network, iterations: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Link volumes and BPR costs of the trip table's user equilibrium (Frank-Wolfe), for
    giving a small test network the ``_flow.tntp`` the real networks ship."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra
    links = network.links
    t0, cap = network.free_flow_time.astype(float), network.capacity.astype(float)

    def cost(x):
        return t0 * (1 + links.b * (x / cap) ** links.power)

    def all_or_nothing(c):
        n = network.num_nodes
        volume = np.zeros(network.num_edges)
        trips = network.trips
        for o in np.unique(trips.origin):
            # zones are sources and sinks only: no path leaves a zone other than its origin
            through_zone = network.is_zone[network.tail] & (network.tail != network.index(int(o)))
            weight = np.where(through_zone, 1e9, c + 1e-9)
            graph = csr_matrix((weight, (network.tail, network.head)), shape=(n, n))
            _, pred = dijkstra(graph, indices=network.index(int(o)), return_predecessors=True)
            for d, f in zip(trips.destination[trips.origin == o], trips.flow[trips.origin == o]):
                v = network.index(int(d))
                while v != network.index(int(o)):
                    u = pred[v]
                    volume[network.edge(int(u), int(v))] += f
                    v = u
        return volume

    x = all_or_nothing(t0)
    for k in range(1, iterations):
        y = all_or_nothing(cost(x))
        x = x + (y - x) / (k + 1)  # method of successive averages
    return x, cost(x)


def network_with_equilibrium(name: str, folder: Path, demand_factor: float = 2.0) -> Path:
    """A copy of shipped network ``name`` in ``folder`` with its trip table times
    ``demand_factor`` and the matching equilibrium written as ``<name>_flow.tntp``."""
    import shutil
    from marvel_sumo.network import tntp
    source = open_network(name)
    target = folder / name
    target.mkdir(parents=True, exist_ok=True)
    for kind in ("net", "node"):
        shutil.copy(source.sources[kind], target / f"{name}_{kind}.tntp")
    tntp.write_trips(target / f"{name}_trips.tntp",
                     replace(source.trips, flow=demand_factor * source.trips.flow))
    network = open_network(target)
    volume, cost = user_equilibrium(network)
    tntp.write_flow(target / f"{name}_flow.tntp", tntp.FlowTable(
        init=network.links.init, term=network.links.term, volume=volume, cost=cost))
    return target
