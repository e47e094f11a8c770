"""Calibration: each link's travel-time mean and standard deviation, as the robots meet it.

Probe robots drive in the SUMO engine itself: the robot vehicle type, its per-edge speed
factors, the bundle's warm background traffic and the scenario's closures sampled per episode
(closed edges reroute the traffic around them, as in every episode). Each probe follows a
coverage-seeking walk (at every node the open turn onto the least-measured edge, ties broken by
the episode seed) until its time bound, so every link gets driven. An edge's traversal runs from
leaving the edge before it (or departing) to leaving it: the junction at its start included, as
in the TNTP link model.

Links with fewer than ``min_samples`` traversals are *assumed*: mean = the median slowdown of the
measured links (measured mean / uncongested time) times the link's uncongested SUMO time, std =
the measured links' median coefficient of variation times that mean. The file lists which links
were measured and which assumed.

The output, in the network's time unit, is the calibration file a scenario names with
``[cost] mean = "calibrated"`` and ``calibration = "FILE"``:
``{"bundle_id": ..., "edges": {"u-v": {"mean": m, "std": s, "samples": n, "assumed": bool}}}``;
``bundle_id`` ties it to the bundle it was measured in (:mod:`~marvel_sumo.sumo.consistency`).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from marvel_sumo.atomic import write_text
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.sumo.bundle import Bundle

log = logging.getLogger(__name__)

MIN_SAMPLES = 5
#: The cv assumed for thinly observed links when no link has enough samples either.
FALLBACK_CV = 0.1
#: Probes drive until this many times their budget (the engine's time bound).
PROBE_TIME_FACTOR = 3.0


@dataclass
class CoverageWalk:
    """A probe policy: at each node, the open turn onto the least-measured edge."""

    counts: np.ndarray
    name: str = "coverage_walk"
    rng: np.random.Generator = field(default_factory=np.random.default_rng)

    def reset(self, scenario: Scenario, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 31])

    def decide(self, obs) -> int:
        choices = np.asarray(obs.choices)
        fewest = choices[self.counts[choices] == self.counts[choices].min()]
        edge = int(self.rng.choice(fewest))
        self.counts[edge] += 1  # claimed now, so robots of one episode spread out
        return edge


def measure(bundle: Bundle, scenario: Scenario, episodes: int, seed: int = 0
            ) -> dict[int, list[float]]:
    """Edge index -> traversal seconds of the probe robots over ``episodes`` episodes."""
    from tqdm import tqdm

    from marvel_sumo.engine.sumo import SumoEngine
    engine = SumoEngine(bundle=str(bundle.directory), time_bound_factor=PROBE_TIME_FACTOR,
                        max_steps=10 * scenario.network.num_nodes)
    engine.prepare(scenario)
    probe = CoverageWalk(np.zeros(scenario.network.num_edges, dtype=int))
    samples: dict[int, list[float]] = {}
    for k in tqdm(range(episodes), desc=f"calibrating {bundle.name}", unit="ep", leave=False):
        result = engine.run_episode(scenario, probe, seed + k)
        for times in result.traffic.robot_edge_times:
            for edge, seconds in times:
                samples.setdefault(edge, []).append(seconds)
    return samples


def calibrate(bundle: Bundle, scenario: Scenario, episodes: int = 20, seed: int = 0,
              min_samples: int = MIN_SAMPLES) -> dict:
    """Measure every link of ``bundle`` with probe robots on ``scenario``'s team and closures;
    returns the calibration document (network time unit)."""
    network = scenario.network
    ids = bundle.edge_ids(network)
    samples = measure(bundle, scenario, episodes, seed)
    units = bundle.units
    observed = [np.asarray(samples.get(e, ()), dtype=float) for e in range(network.num_edges)]
    uncongested = np.array([bundle.links[sid].get("uncongested_s",
                                                   bundle.links[sid]["length_m"] /
                                                   bundle.links[sid]["speed_ms"])
                            for sid in ids])
    good = [e for e in range(network.num_edges) if len(observed[e]) >= min_samples]
    cv = float(np.median([observed[e].std(ddof=1) / observed[e].mean() for e in good
                          if observed[e].mean() > 0])) if good else FALLBACK_CV
    # Links no probe drove get the typical slowdown of the driven ones (junctions, traffic),
    # not the bare uncongested time, which would make them look faster than any measured link.
    slowdown = float(np.median([observed[e].mean() / uncongested[e] for e in good
                                if uncongested[e] > 0])) if good else 1.0
    edges, assumed = {}, []
    for e in range(network.num_edges):
        label = network.edge_label(e)
        values = observed[e]
        if len(values) >= min_samples:
            mean, std = values.mean(), values.std(ddof=1)
        else:
            mean = slowdown * uncongested[e]
            std = cv * mean
            assumed.append(label)
        edges[label] = {"mean": float(units.from_seconds(mean)),
                        "std": float(units.from_seconds(std)), "samples": int(len(values)),
                        "assumed": len(values) < min_samples}
    assumption = (f"links with fewer than {min_samples} traversals: mean = {slowdown:.3f} x the "
                  "link's uncongested SUMO time (median slowdown of the measured links), "
                  f"std = {cv:.3f} x mean (median cv of the measured links)")
    log.info("calibrated %d links, %d assumed", len(edges), len(assumed))
    return {"bundle": str(bundle.directory), "bundle_id": bundle.identity,
            "network": bundle.name, "scenario": scenario.name,
            "time_unit_s": units.time_unit_s, "episodes": episodes, "seed": seed,
            "probe": "robot vehicle type, per-edge speed factors, warm background, the "
                     "scenario's closures sampled per episode, coverage-seeking walks",
            "min_samples": min_samples, "too_few": len(assumed), "assumption": assumption,
            "measured": [network.edge_label(e) for e in good], "assumed": assumed,
            "edges": edges}


def write_calibration(document: dict, path: str | Path) -> Path:
    """Write ``document`` atomically (a temporary file renamed into place)."""
    return write_text(path, json.dumps(document, indent=1))
