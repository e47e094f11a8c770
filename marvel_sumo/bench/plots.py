"""The report's figures: paper Fig. 4 (grouped bars per network) and on-time against budget.

Both read plain tables (method -> tf -> `Estimate`) and write a PNG atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from marvel_sumo.atomic import write_with
from marvel_sumo.bench.stats import Estimate


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(figure, path: Path) -> None:
    write_with(path, lambda temporary: figure.savefig(temporary, format="png", dpi=120))
    _pyplot().close(figure)


def grouped_bars(network: str, table: dict[str, dict[float, Estimate]],
                 bound: dict[float, Estimate], path: Path) -> None:
    """Paper Fig. 4: one group of bars per tf, one bar per method with its 95 % interval; the
    clairvoyant bound drawn as a black line over each group."""
    plt = _pyplot()
    methods = list(table)
    tfs = sorted({tf for row in table.values() for tf in row} | set(bound))
    figure, axes = plt.subplots(figsize=(max(8, 0.45 * len(methods) * len(tfs)), 4),
                                constrained_layout=True)
    width = 0.85 / max(len(methods), 1)
    colours = plt.get_cmap("tab20")(np.linspace(0, 1, max(len(methods), 2)))
    for j, method in enumerate(methods):
        x = np.arange(len(tfs)) + (j - (len(methods) - 1) / 2) * width
        means = [table[method].get(tf, Estimate(np.nan, 0, 0, 0, 0)).mean for tf in tfs]
        halves = [np.nan_to_num(table[method].get(tf, Estimate(np.nan, 0, 0, 0, 0)).half)
                  for tf in tfs]
        axes.bar(x, means, width, yerr=halves, capsize=2, label=method, color=colours[j],
                 edgecolor="black" if method == "marvel" else None)
    for i, tf in enumerate(tfs):
        if tf in bound:
            axes.hlines(bound[tf].mean, i - 0.45, i + 0.45, colors="black", linewidth=2,
                        label="clairvoyant bound" if i == 0 else None)
    axes.set_xticks(np.arange(len(tfs)), [f"tf = {tf:g}" for tf in tfs])
    axes.set_ylabel("team on-time probability J")
    axes.set_ylim(0, 1.2)
    axes.set_yticks(np.linspace(0, 1, 6))
    axes.set_title(f"{network}: 2-robot teams (95 % intervals over cases)")
    axes.legend(fontsize=7, ncol=min(len(methods) + 1, 8), loc="upper center")
    _save(figure, path)


def on_time_vs_budget(curves: dict[str, dict[str, dict[float, float]]], path: Path) -> None:
    """Robot A's on-time probability against its budget factor: one panel per network, one
    line per method (``curves[network][method][tf]``)."""
    plt = _pyplot()
    networks = list(curves)
    figure, axes = plt.subplots(1, max(len(networks), 1), figsize=(4 * max(len(networks), 1), 3.6),
                                constrained_layout=True, squeeze=False)
    for panel, network in zip(axes[0], networks):
        for method, points in curves[network].items():
            tfs = sorted(points)
            style = dict(linewidth=2.5, color="black") if method == "marvel" else \
                dict(linestyle="--", color="grey") if method == "oracle" else {}
            panel.plot(tfs, [points[tf] for tf in tfs], marker="o", markersize=3, label=method,
                       **style)
        panel.set_title(network)
        panel.set_xlabel("budget factor tf (robot A)")
        panel.set_ylabel("P(robot A on time)")
        panel.set_ylim(0, 1)
    axes[0][-1].legend(fontsize=7, loc="upper left")
    _save(figure, path)


def share_by_time(times: np.ndarray, shares: dict[str, np.ndarray], edges: np.ndarray,
                  title: str, xlabel: str, ylabel: str, path: Path) -> None:
    """One line per method: the share of episodes with ``shares[method]`` true, per bin of
    ``times`` (bins ``edges``; bins holding fewer than 30 episodes are left out)."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
    centres = (edges[:-1] + edges[1:]) / 2
    which = np.digitize(times, edges) - 1
    inside = (which >= 0) & (which < len(centres))
    counts = np.bincount(which[inside], minlength=len(centres))
    keep = counts >= 30
    for method, hits in shares.items():
        total = np.bincount(which[inside], weights=hits[inside].astype(float),
                            minlength=len(centres))
        style = dict(linewidth=2.5, color="black") if method == "marvel" else {}
        axes.plot(centres[keep], total[keep] / counts[keep], marker="o", markersize=3,
                  label=method, **style)
    axes.set_title(title)
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    axes.set_ylim(-0.02, 1.02)
    axes.legend(fontsize=8)
    _save(figure, path)
