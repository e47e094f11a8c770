"""Measurements behind ``tools/bench_sumo.py``: conversion time, stepping rate, co-simulation cost.

The co-simulation overhead compares, episode by episode, the wall time of the SUMO engine
(robots driven through libsumo under a policy) with plain libsumo stepping of the same bundle,
the same SUMO seed, the same closures and the same background demand, without robots, for the same
simulated time (start and close included on both sides).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from marvel_sumo.engine.sumo import SumoEngine, sumo_seed
from marvel_sumo.engine.world import sample_open
from marvel_sumo.network import open_network
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.convert import convert_network
from marvel_sumo.sumo.session import Simulation, close_edges, sumo_command


def conversion_time(name: str, folder) -> tuple[float, Bundle]:
    """Wall seconds to convert network ``name`` into ``folder`` (TNTP reading included)."""
    started = time.perf_counter()
    bundle = convert_network(open_network(name), folder)
    return time.perf_counter() - started, bundle


@dataclass
class SteppingRate:
    simulated_s: float
    wall_s: float
    mean_vehicles: float
    speed_ratio: float  # mean vehicle speed / mean allowed speed of the lanes they are on

    @property
    def rate(self) -> float:
        return self.simulated_s / self.wall_s


def stepping_rate(bundle: Bundle, seconds: float, seed: int = 1, sample_every: int = 60
                  ) -> SteppingRate:
    """Plain libsumo stepping of the bundle's background traffic for ``seconds`` simulated s."""
    counts, ratios = [], []
    with Simulation(sumo_command(bundle, seed)) as traci:
        started = time.perf_counter()
        wall_sampling = 0.0
        for step in range(int(seconds)):
            traci.simulationStep()
            if step % sample_every == sample_every - 1:
                tick = time.perf_counter()
                vehicles = traci.vehicle.getIDList()
                counts.append(len(vehicles))
                if vehicles:
                    ratios.append(np.mean([traci.vehicle.getSpeed(v) /
                                           traci.vehicle.getAllowedSpeed(v) for v in vehicles]))
                wall_sampling += time.perf_counter() - tick
        wall = time.perf_counter() - started - wall_sampling
    return SteppingRate(seconds, wall, float(np.mean(counts)), float(np.mean(ratios)))


@dataclass
class Overhead:
    engine_wall_s: float
    plain_wall_s: float
    simulated_s: float
    episodes: int
    arrived: int
    robots: int

    @property
    def ratio(self) -> float:
        return self.engine_wall_s / self.plain_wall_s


def _plain_episode(engine: SumoEngine, bundle: Bundle, scenario: Scenario, seed: int,
                   end_s: float) -> float:
    """Wall seconds of stepping the episode's simulation, without robots, up to ``end_s``."""
    ids = bundle.edge_ids(scenario.network)
    started = time.perf_counter()
    with Simulation(sumo_command(bundle, sumo_seed(seed), engine.background)) as traci:
        close_edges(traci, [ids[e] for e in np.flatnonzero(~sample_open(scenario, seed))])
        traci.simulationStep(engine.warmup_s)
        while traci.simulation.getTime() < end_s:
            traci.simulationStep()
    return time.perf_counter() - started


def overhead(engine: SumoEngine, scenario: Scenario, policy, seeds) -> Overhead:
    """Engine wall time / plain stepping wall time over ``seeds`` (interleaved, same machine)."""
    bundle = engine.resolve_bundle(scenario)
    units = bundle.units
    engine_wall = plain_wall = simulated = 0.0
    arrived = robots = 0
    for seed in seeds:
        started = time.perf_counter()
        result = engine.run_episode(scenario, policy, seed)
        engine_wall += time.perf_counter() - started
        ends = [units.seconds(o.arrival_time) if o.arrival_time is not None else
                units.seconds(engine.time_bound_factor * r.budget)
                for o, r in zip(result.robots, scenario.robots)]
        end_s = engine.warmup_s + float(np.ceil(max(ends)))
        plain_wall += _plain_episode(engine, bundle, scenario, seed, end_s)
        simulated += end_s
        arrived += sum(o.arrival_time is not None for o in result.robots)
        robots += len(result.robots)
    return Overhead(engine_wall, plain_wall, simulated, len(list(seeds)), arrived, robots)
