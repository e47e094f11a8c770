"""FMA's four-moment score (issue 9): Cornish–Fisher against Monte Carlo, and FMA ≠ LET at tf ≤ 1."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ndtr

from marvel_sumo.evaluate import evaluate
from marvel_sumo.policies import PolicySpec
from marvel_sumo.policies.four_moment import on_time_probability
from marvel_sumo.policies.link_moments import cumulants
from test_baselines_sota import certain_scenario


@pytest.mark.parametrize("links", [1, 4])
def test_cornish_fisher_matches_monte_carlo_where_the_skew_of_truncation_matters(links):
    rows = [(1, 2, 1.0), (2, 3, 0.6), (3, 4, 0.3), (4, 5, 1.5)][-links:] if links > 1 else \
        [(1, 2, 1.5)]
    s = certain_scenario(rows, rows[0][0], rows[-1][1], budget=3.0, cv=0.4)
    path = np.arange(links)
    kappa = cumulants(s.travel_time.raw_moments(s.mu, s.sigma, 4))[:, path].sum(axis=1,
                                                                                 keepdims=True)
    assert kappa[2, 0] / kappa[1, 0] ** 1.5 > 0.4  # the truncation's skew is large
    rng = np.random.default_rng(0)
    draws = s.travel_time.quantile(s.mu[path], s.sigma[path],
                                   rng.random((400_000, links))).sum(axis=1)
    taus = np.quantile(draws, [0.05, 0.2, 0.5, 0.8, 0.95])
    mc = np.array([(draws <= t).mean() for t in taus])
    cf = np.array([on_time_probability(kappa, t)[0] for t in taus])
    normal = ndtr((taus - kappa[0, 0]) / np.sqrt(kappa[1, 0]))
    tolerance = 0.005 if links > 1 else 0.025  # one cv-0.4 link is the hardest case
    assert np.abs(cf - mc).max() < tolerance
    assert np.abs(cf - mc).max() < 0.5 * np.abs(normal - mc).max()


def two_routes(tf: float) -> "Scenario":  # noqa: F821
    """Route A: six links, mean 2.0 (narrow); route B: one link, mean 2.05 (wide). LET takes A;
    with the budget at or below the means the spread of B is worth more than its extra mean."""
    rows = [(1, 3, 2 / 6), (3, 4, 2 / 6), (4, 5, 2 / 6), (5, 6, 2 / 6), (6, 7, 2 / 6),
            (7, 2, 2 / 6), (1, 2, 2.05)]
    return certain_scenario(rows, 1, 2, budget=tf * 2.0, cv=0.3)


@pytest.mark.parametrize("tf", [0.95, 1.0])
def test_fma_differs_from_let_at_tf_at_most_one_and_the_markov_bound_does_not(tf):
    s = two_routes(tf)
    score = {name: evaluate(s, PolicySpec(*spec), episodes=2000, seed=0)["team_sota"]
             for name, spec in {"let": ("let",), "fma": ("fma",),
                                "markov": ("fma", {"score": "markov"}),
                                "dot": ("dot",)}.items()}
    assert score["fma"] > score["let"] + 0.1
    assert score["fma"] == pytest.approx(score["dot"], abs=1e-9)  # the optimum here
    assert score["markov"] == pytest.approx(score["let"], abs=1e-9)  # the old degenerate bound
