"""Calibration: each link's travel-time mean and standard deviation measured in SUMO.

The bundle's background traffic runs (no robots, no closures) for ``seeds`` SUMO seeds; every
vehicle's route is written with its edge exit times, and a traversal of edge ``e_k`` lasts
``exit_k − exit_{k−1}`` (the junction before it included, as in the TNTP link model); a route's
first edge counts from the vehicle's actual departure at its start (no junction before it). Links
with fewer than ``min_samples`` traversals get the free-flow time of their SUMO edge times the
median slowdown (measured mean / free-flow time) of the well-observed links as mean, and the
median coefficient of variation of those links times that as standard deviation.

The output, in the network's time unit, is the calibration file a scenario names with
``[cost] mean = "calibrated"`` and ``calibration = "FILE"``:
``{"edges": {"u-v": {"mean": m, "std": s, "samples": n, "assumed": bool}}, ...}``.
"""

from __future__ import annotations

import json
import logging
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from marvel_sumo.atomic import write_text
from marvel_sumo.children import staging_dir
from marvel_sumo.sumo.bundle import Bundle
from marvel_sumo.sumo.session import sumo_command
from marvel_sumo.sumo.tools import run_tool

log = logging.getLogger(__name__)

MIN_SAMPLES = 5
#: The cv assumed for thinly observed links when no link has enough samples either.
FALLBACK_CV = 0.1


def traversal_times(vehroutes: Path) -> dict[str, list[float]]:
    """SUMO edge id -> traversal seconds, from a ``--vehroute-output.exit-times`` file."""
    times: dict[str, list[float]] = {}
    for _, element in ET.iterparse(vehroutes):
        if element.tag != "vehicle":
            continue
        route = element.find("route")
        if route is not None and route.get("exitTimes"):
            edges = route.get("edges").split()
            exits = [float(element.get("depart"))]
            exits += [float(t) for t in route.get("exitTimes").split()]
            for edge, begin, end in zip(edges, exits, exits[1:]):
                times.setdefault(edge, []).append(end - begin)
        element.clear()
    return times


def _run_seed(bundle: Bundle, seed: int, end_s: float, folder: Path) -> dict[str, list[float]]:
    output = folder / f"vehroutes.{seed}.xml"
    command = sumo_command(bundle, seed, extra=["--end", f"{end_s:g}", "--vehroute-output",
                                                str(output), "--vehroute-output.exit-times"])
    run_tool("sumo", command[1:], folder)
    return traversal_times(output)


def calibrate(bundle: Bundle, seeds: int = 3, end_s: float | None = None,
              min_samples: int = MIN_SAMPLES, workers: int = 1, progress: bool = False) -> dict:
    """Measure every link of ``bundle``; returns the calibration document (network time unit)."""
    end_s = end_s or bundle.document["demand"].get("period_s", 3600.0)
    samples: dict[str, list[float]] = {}
    tmp = staging_dir(Path(tempfile.gettempdir()), "marvel-calibrate")  # stale ones removed
    try:
        with ThreadPoolExecutor(max(1, workers)) as pool:
            runs = pool.map(lambda s: _run_seed(bundle, s, end_s, tmp), range(seeds))
            for run in tqdm(runs, total=seeds, desc=f"calibrate {bundle.name}", unit="SUMO run",
                            disable=not progress, file=sys.stderr):
                for edge, values in run.items():
                    samples.setdefault(edge, []).extend(values)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    units = bundle.units
    observed = {label: np.asarray(samples.get(link["sumo"], ()), dtype=float)
                for label, link in bundle.links.items()}
    free_flow = {label: link["length_m"] / link["speed_ms"] for label, link in bundle.links.items()}
    good = {label: v for label, v in observed.items() if len(v) >= min_samples}
    cv = float(np.median([v.std(ddof=1) / v.mean() for v in good.values() if v.mean() > 0])) \
        if good else FALLBACK_CV
    # Links no vehicle drove get the typical slowdown of the driven ones (junctions, traffic),
    # not the bare free-flow time, which would make them look faster than any measured link.
    slowdown = float(np.median([v.mean() / free_flow[label] for label, v in good.items()
                                if free_flow[label] > 0])) if good else 1.0
    edges, thin = {}, 0
    for label, values in observed.items():
        if len(values) >= min_samples:
            mean, std, assumed = values.mean(), values.std(ddof=1), False
        else:
            mean, assumed = slowdown * free_flow[label], True
            std, thin = cv * mean, thin + 1
        edges[label] = {"mean": float(units.from_seconds(mean)),
                        "std": float(units.from_seconds(std)), "samples": int(len(values)),
                        "assumed": assumed}
    assumption = (f"links with fewer than {min_samples} traversals: mean = {slowdown:.3f} x the "
                  "SUMO edge's free-flow time (median slowdown of the measured links), "
                  f"std = {cv:.3f} x mean (median cv of the measured links)")
    log.info("calibrated %d links, %d with too few observations", len(edges), thin)
    return {"bundle": str(bundle.directory), "network": bundle.name,
            "time_unit_s": units.time_unit_s, "seeds": seeds, "end_s": end_s,
            "min_samples": min_samples, "too_few": thin, "assumption": assumption,
            "edges": edges}


def write_calibration(document: dict, path: str | Path) -> Path:
    """Write ``document`` atomically (a temporary file renamed into place)."""
    return write_text(path, json.dumps(document, indent=1))
