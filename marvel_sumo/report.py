"""Human-readable accounts of episodes and comparisons (tables now; plots live beside them)."""

from __future__ import annotations

from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.scenario.model import Scenario


def narrate(scenario: Scenario, result: EpisodeResult, unit: str = "min") -> str:
    """A few lines: each robot's route, what was revealed when, arrival against budget, team J."""
    net = scenario.network
    ids = net.node_ids
    lines = [f"episode seed {result.seed} ({result.engine} engine)"]
    for robot, outcome in zip(scenario.robots, result.robots):
        route = " -> ".join(str(ids[v]) for v in outcome.path)
        if outcome.arrival_time is None:
            end = f"did not arrive ({outcome.failure})"
        else:
            verdict = "on time" if outcome.on_time else "late"
            end = (f"arrived at {outcome.arrival_time:.2f} {unit}, budget {robot.budget:.2f} "
                   f"{unit}: {verdict}")
        lines.append(f"  robot {robot.id} (weight {robot.weight:.1f}): {route}; {end}")
    for reveal in result.reveals:
        state = "open" if reveal.open else "CLOSED"
        lines.append(f"  t={reveal.time:6.2f}: robot {scenario.robots[reveal.robot].id} revealed "
                     f"edge {net.edge_label(reveal.edge)} {state}")
    lines.append(f"  team on-time score J = {result.team_sota:.2f}")
    return "\n".join(lines)


def comparison_table(summaries: list[dict]) -> str:
    """One row per policy: team SOTA with its interval, all-on-time rate, per-robot SOTA."""
    if not summaries:
        return ""
    ids = [r["id"] for r in summaries[0]["robots"]]
    head = f"{'policy':<12}{'team SOTA':>10}{'95% CI':>18}{'all on time':>13}" + "".join(
        f"{'P_' + i:>8}" for i in ids)
    rows = [head, "-" * len(head)]
    for s in summaries:
        low, high = s["team_sota_ci95"]
        rows.append(f"{s['policy']:<12}{s['team_sota']:>10.4f}{f'{low:.3f}-{high:.3f}':>18}"
                    f"{s['all_on_time']:>13.4f}" + "".join(f"{r['sota']:>8.4f}"
                                                          for r in s["robots"]))
    return "\n".join(rows)


def plot_comparison(summaries: list[dict], path) -> None:
    """A bar chart of team SOTA per policy with 95 % intervals, and per-robot SOTA beside it.

    Written atomically (`marvel_sumo.atomic`); the format follows the suffix.
    """
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from marvel_sumo.atomic import write_with

    path = Path(path)
    names = [s["policy"] for s in summaries]
    team = np.array([s["team_sota"] for s in summaries])
    ci = np.array([s["team_sota_ci95"] for s in summaries])
    robots = [r["id"] for r in summaries[0]["robots"]]
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    x = np.arange(len(names))
    left.bar(x, team, yerr=[team - ci[:, 0], ci[:, 1] - team], capsize=4, color="tab:blue")
    left.set_xticks(x, names, rotation=30, ha="right")
    left.set_ylabel("team on-time probability J")
    left.set_ylim(0, 1)
    left.set_title(f"{summaries[0]['scenario']} ({summaries[0]['episodes']} episodes)")
    width = 0.8 / len(robots)
    for j, robot in enumerate(robots):
        right.bar(x + (j - (len(robots) - 1) / 2) * width,
                  [s["robots"][j]["sota"] for s in summaries], width,
                  label=f"robot {robot} (λ={summaries[0]['robots'][j]['weight']:.2f})")
    right.set_xticks(x, names, rotation=30, ha="right")
    right.set_ylabel("P(on time)")
    right.set_ylim(0, 1.2)
    right.legend(fontsize=8, loc="upper center", ncol=len(robots))
    try:
        write_with(path, lambda p: figure.savefig(p, format=path.suffix.lstrip(".") or "png",
                                                  dpi=120))
    finally:
        plt.close(figure)
