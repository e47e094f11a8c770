"""Missions where information matters: *scout* missions and their *mirror* (paper §V, Fig. 1).

A random team rarely meets a situation where a teammate's reveal changes a decision, so a
policy trained only on random teams learns LET. A scout mission is built around one such
situation, found on any network by this rule (all times are expected times, μ):

1. The high-priority robot H (λ = 0.7) gets an OD pair whose LET route P has an uncertain edge
   x = (a, b) after a *branch node* c ≠ O_H: the best route Q that avoids x leaves P at c.
   Learning at a that x is closed forces the *late* route (P up to a, then the best way around
   x), which is much longer than Q. H's budget is ``tf · t_LET`` with tf ∈ {0.95, 1.0, 1.05}
   mostly, sometimes outside (0.9, 1.1, 1.2).
2. x is kept only if knowing its state at c is worth at least ``min_gain`` to H,

       gain = min((1 − p)·[Φ_Q − Φ_late], p·[Φ_P − Φ_Q])                               (*)

   (Φ_R = Φ((T − m_R)/s_R): the Gaussian on-time chance of route R, with the travel-time model's
   true mean m and variance s² — truncation raises the mean above μ). The first term is what the
   reveal saves when x is closed, the second what it saves over always taking Q: a policy
   without the reveal gets max(p·Φ_P + (1 − p)·Φ_late, Φ_Q), one with it p·Φ_P + (1 − p)·Φ_Q.
3. The scout S (λ = 0.3, budget about 1.2 · t_LET) gets an OD pair whose LET route does *not*
   pass a, but a modest detour through a does (at most ``max_detour`` · t_LET,S more), and the
   predicted team gain of scouting (H's gain times the chance that S reaches a before H
   reaches c, minus what the detour costs S) is positive: scouting pays, in expectation.

Mirror missions put the same geometry the other way round, so that a robot should *not*
detour: the weights are swapped (the scout matters more than what it could reveal), or p_x is
high (little to learn), or the scout's budget is tight (its detour makes it late). Together
they keep a learner from detouring whenever it can.

`mission` is seeded: ``(base scenario, kind, seed)`` always gives the same team. Robot 0 is
the high-priority robot, as in `team.random_team`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.special import ndtr

from marvel_sumo.scenario.split import HELD_OUT, held_out_edge, split_team
from marvel_sumo.network.paths import follow_path
from marvel_sumo.scenario.model import Robot, Scenario, UncertainSpec
from marvel_sumo.scenario.team import HIGH_WEIGHT, LOW_PRIORITY_FACTOR, random_team

KINDS = ("random", "scout", "mirror", "mixed")
#: Kind shares of ``mixed`` (training): random teams, scout missions, mirror missions.
MIXED_SHARES = {"random": 0.4, "scout": 0.4, "mirror": 0.2}
PAPER_TF = (0.95, 1.0, 1.05)
OUTSIDE_TF = (0.9, 1.1, 1.2)
_STREAM = 0x5C07


@dataclass(frozen=True)
class Situation:
    """The scout situation a mission was built around (node / edge indices)."""

    edge: int          # the uncertain edge x = (a, b) on H's route
    branch: int        # c: where the route avoiding x leaves H's route
    p: float           # p_x
    gain: float        # (*) for H: what knowing x at c is worth, in on-time probability
    team_gain: float   # the predicted team gain of scouting (see `find_situation`)
    scout_detour: float  # the scout's extra expected time through a


class _Paths:
    """Least-μ distances under the zone rule, cached per (target, blocked edge)."""

    def __init__(self, scenario: Scenario) -> None:
        self.s = scenario
        self.net = scenario.network
        self._to: dict[tuple[int, int], np.ndarray] = {}
        # the travel-time model's true moments (rejection truncation raises the mean above μ)
        m = scenario.travel_time.raw_moments(scenario.mu, scenario.sigma, 2)
        self.mean, self.var = m[1], np.maximum(m[2] - m[1] ** 2, 0.0)

    def _mask(self, blocked: int) -> np.ndarray | None:
        if blocked < 0:
            return None
        mask = np.zeros(self.net.num_edges, dtype=bool)
        mask[blocked] = True
        return mask

    def to(self, target: int, blocked: int = -1) -> np.ndarray:
        key = (target, blocked)
        if key not in self._to:
            self._to[key] = self.s.reverse_graph.cost_to_go(self.s.mu, target,
                                                            self._mask(blocked))[0]
        return self._to[key]

    def route(self, origin: int, target: int, blocked: int = -1) -> list[int]:
        """The least-μ route's edges (the first step may leave a zone, later ones may not)."""
        return follow_path(self.net, self.s.mu, self.to(target, blocked), origin, target,
                           self._mask(blocked))

    def on_time(self, budget: float, edges: list[int]) -> float:
        """Φ((T − m)/s) for a route with the model's true mean m and variance s²."""
        mu = float(self.mean[edges].sum())
        var = float(self.var[edges].sum())
        return float(ndtr((budget - mu) / np.sqrt(max(var, 1e-12))))


def _nodes(net, origin: int, route: list[int]) -> list[int]:
    return [origin] + [int(net.head[e]) for e in route]


def _draw_tf(rng: np.random.Generator, outside: float) -> float:
    return float(rng.choice(OUTSIDE_TF if rng.random() < outside else PAPER_TF))


def find_situation(scenario: Scenario, rng: np.random.Generator, *, split: str | None = None,
                   holdout: float = 0.2, min_gain: float = 0.06, min_team_gain: float = 0.02,
                   max_detour: float = 0.25, outside: float = 0.2, max_tries: int = 3000
                   ) -> tuple[tuple[Robot, Robot], Situation]:
    """Draw (high-priority robot, scout) and the situation by the rule of the module doc.

    A situation is kept when (*) ≥ ``min_gain`` for H and the predicted team gain,

        λ_H · gain · P(scout reaches a before H reaches c) − λ_S · [Φ_S,LET − Φ_S,via a],

    is at least ``min_team_gain`` (Gaussian arrival times from μ and σ). Returns the two robots
    with the paper's weights and budgets (H first) and the situation. Raises ``ValueError``
    when ``max_tries`` draws find none.
    """
    net = scenario.network
    paths = _Paths(scenario)
    zones = net.zone_nodes
    eligible = net.through_edge & (scenario.mu > 0)
    low_weight = round(1.0 - HIGH_WEIGHT, 10)
    for _ in range(max_tries):
        oh, dh = (int(x) for x in rng.choice(zones, 2, replace=False))
        route = paths.route(oh, dh)
        if len(route) < 3:
            continue
        budget = _draw_tf(rng, outside) * float(scenario.mu[route].sum())
        nodes = _nodes(net, oh, route)
        found = []
        for k, x in enumerate(route[1:], start=1):
            if not eligible[x] or (split is not None and held_out_edge(
                    scenario, x, holdout) != (split == HELD_OUT)):
                continue
            avoid = paths.route(oh, dh, blocked=x)
            recover = paths.route(nodes[k], dh, blocked=x)
            if not avoid or not recover:
                continue
            avoid_nodes = _nodes(net, oh, avoid)
            common = 0
            while (common + 1 < min(len(nodes), len(avoid_nodes))
                   and nodes[common + 1] == avoid_nodes[common + 1]):
                common += 1
            if common == 0 or common >= k:
                continue  # branches at the origin (nobody can reveal in time) or after a
            p = float(rng.uniform(0.4, 0.8))
            phi_p, phi_q = paths.on_time(budget, route), paths.on_time(budget, avoid)
            phi_late = paths.on_time(budget, route[:k] + recover)
            gain = min((1 - p) * (phi_q - phi_late), p * (phi_p - phi_q))
            if gain >= min_gain:
                found.append((gain, x, common, k, p))
        rng.shuffle(found)
        for gain, x, common, k, p in found[:3]:
            a, before = nodes[k], route[:common]
            t_branch = float(paths.mean[before].sum())
            var_branch = float(paths.var[before].sum())
            scout = _find_scout(paths, rng, a, (oh, dh), max_detour)
            if scout is None:
                continue
            os_, ds, let_s, to_a, via = scout
            factor = LOW_PRIORITY_FACTOR if rng.random() >= outside else float(
                rng.choice((1.1, 1.4)))
            budget_s = factor * float(scenario.mu[let_s].sum())
            in_time = float(ndtr((t_branch - paths.mean[to_a].sum()) / np.sqrt(max(
                var_branch + paths.var[to_a].sum(), 1e-12))))
            cost = paths.on_time(budget_s, let_s) - paths.on_time(budget_s, via)
            team_gain = HIGH_WEIGHT * gain * in_time - low_weight * cost
            if team_gain < min_team_gain:
                continue
            high = Robot(id="A", origin=oh, destination=dh, budget=float(budget),
                         weight=HIGH_WEIGHT)
            low = Robot(id="B", origin=os_, destination=ds, budget=float(budget_s),
                        weight=low_weight)
            detour = float(scenario.mu[via].sum() - scenario.mu[let_s].sum())
            return (high, low), Situation(edge=int(x), branch=int(nodes[common]), p=p,
                                          gain=float(gain), team_gain=float(team_gain),
                                          scout_detour=detour)
    raise ValueError(f"no scout situation found on {net.name!r} in {max_tries} draws")


def _find_scout(paths: _Paths, rng: np.random.Generator, a: int, taken: tuple[int, int],
                max_detour: float, tries: int = 80):
    """A scout OD pair whose LET route misses ``a`` and whose detour through ``a`` is at most
    ``max_detour`` · t_LET: ``(origin, destination, LET route, route to a, route via a)``."""
    scenario, net = paths.s, paths.net
    zones = net.zone_nodes
    for _ in range(tries):
        o, d = (int(x) for x in rng.choice(zones, 2, replace=False))
        if a in (o, d) or (o, d) == taken:
            continue
        route = paths.route(o, d)
        if len(route) < 2 or a in _nodes(net, o, route):
            continue  # LET passes a: scouting is no decision
        to_a, from_a = paths.route(o, a), paths.route(a, d)
        if not to_a or not from_a:
            continue
        let_s = float(scenario.mu[route].sum())
        detour = float(scenario.mu[to_a].sum() + scenario.mu[from_a].sum()) - let_s
        if 0.02 * let_s < detour <= max_detour * let_s:
            return o, d, route, to_a, to_a + from_a
    return None


def _scenario(base: Scenario, robots: tuple[Robot, ...], p_overrides: dict[int, float],
              name: str) -> Scenario:
    edges = {int(e): float(base.p[e]) for e in base.uncertain_edges}
    edges.update(p_overrides)
    other = replace(base, robots=robots, name=name,
                    uncertain=UncertainSpec(edges=edges, p=base.uncertain.p))
    for cached in ("_moments", "reverse_graph"):  # same costs and graph: share the arrays
        if cached in base.__dict__:
            other.__dict__[cached] = base.__dict__[cached]
    return other


def mission(base: Scenario, kind: str, seed: int, **options) -> Scenario:
    """A mission of ``kind`` on ``base``'s network (see `mission_and_situation`)."""
    return mission_and_situation(base, kind, seed, **options)[0]


def mission_and_situation(base: Scenario, kind: str, seed: int, *, split: str | None = None,
                          holdout: float = 0.2, robots: int = 2,
                          tf: tuple[float, ...] = PAPER_TF) -> tuple[Scenario, Situation | None]:
    """A mission of ``kind`` on ``base``'s network, costs and uncertain edges.

    ``random``: the paper's random team (`team.random_team`, tf drawn from ``tf``); ``scout``: a
    scout mission; ``mirror``: one where the scout should not detour; ``mixed``: one of the
    three with the shares `MIXED_SHARES` (the training mixture). ``split`` restricts OD pairs to
    the training or held-out split (`marvel_sumo.scenario.split`; scout and mirror missions
    are split by the edge they scout, random teams by their OD pairs). The situation (None for a
    random team) names the edge robot 1 could reveal for robot 0.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    rng = np.random.default_rng([seed, _STREAM])
    if kind == "mixed":
        names = list(MIXED_SHARES)
        kind = names[int(rng.choice(len(names), p=list(MIXED_SHARES.values())))]
    net_name = base.network.name
    if kind == "random" or robots < 2:
        factor = float(rng.choice(tf))
        team = (random_team(base, robots, factor, rng) if split is None else
                split_team(base, robots, factor, rng, split, holdout))
        return base.with_robots(team, name=f"{net_name}_random_tf{factor:g}_s{seed}"), None
    (high, low), situation = find_situation(base, rng, split=split, holdout=holdout)
    overrides = {situation.edge: situation.p}
    if kind == "mirror":
        how = ("weights", "certain", "tight")[int(rng.integers(3))]
        if how == "weights":
            high, low = (Robot(high.id, high.origin, high.destination, high.budget, low.weight),
                         Robot(low.id, low.origin, low.destination, low.budget, high.weight))
        elif how == "certain":
            overrides[situation.edge] = float(rng.uniform(0.95, 0.99))
        else:
            let_s = base.let_time(low.origin, low.destination)
            low = Robot(low.id, low.origin, low.destination, float(1.0 * let_s), low.weight)
        kind = f"mirror-{how}"
    team = (high, low)
    if robots > 2:  # extra robots: random low-priority teammates sharing the low weight
        extra = random_team(base, robots - 1, 1.0, rng)[1:]
        share = low.weight / (robots - 1)
        low = Robot(low.id, low.origin, low.destination, low.budget, share)
        team = (high, low) + tuple(Robot(chr(ord("C") + i), r.origin, r.destination, r.budget,
                                         share) for i, r in enumerate(extra))
    return _scenario(base, team, overrides, f"{net_name}_{kind}_s{seed}"), situation
