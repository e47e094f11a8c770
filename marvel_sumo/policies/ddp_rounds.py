"""DDP's list rounds compiled with numba: the loop of `ddp.solve_lists`, same arithmetic.

A round of `solve_lists` re-sorts every node's decision list by mean + ζ·std, recomputes the
list weights w_k = p_k·Π_{l<k}(1 − p_l) when the order changed, and re-evaluates the two moments
of the cost-to-go. In numpy each round is some twenty array calls (~0.2 ms on Winnipeg, whose
lists often run all 200 rounds); here a round is two compiled calls and one ``np.exp``. The
floating-point operations are numpy's, in numpy's order: the lexsort by (tail, score, edge) is a
stable sort inside each fixed tail group, ``np.cumsum`` is a sequential sum, a
``np.add.reduceat`` segment is its first entry plus numpy's pairwise sum of the rest, a
``np.multiply.reduceat`` segment a sequential product; the logarithms and exponentials stay
numpy calls (numpy's SIMD ``exp``/``log`` can differ from libm in the last bit). So the lists,
moments and round counts are identical bit for bit — `tests/test_ddp_rounds.py` checks that
against the numpy loop.

numba is optional (the ``fast`` extra); `ddp` imports this module on its first solve and runs
the numpy loop when numba is missing. Compiled code is cached next to this file.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from marvel_sumo.policies.sota_sweep import _pairwise_sum


@njit(cache=True)
def sort_lists(group_ptr, edges, head, link_c1, link_var, mean, second, zeta, order,
               new_order, score):  # pragma: no cover - compiled
    """``new_order`` = np.lexsort((edges, score, tails)) for this round's scores (the groups of
    one tail are fixed: ``group_ptr`` delimits them in ``order``); returns whether it equals
    ``order``."""
    for k in range(len(edges)):
        h = head[k]
        var = link_var[k] + second[h] - mean[h] * mean[h]
        if var < 0.0:
            var = 0.0
        score[k] = link_c1[k] + mean[h] + zeta * np.sqrt(var)
    same = True
    for g in range(len(group_ptr) - 1):
        lo, hi = group_ptr[g], group_ptr[g + 1]
        for i in range(lo, hi):
            new_order[i] = order[i]
        for i in range(lo + 1, hi):  # insertion sort by (score, edge): stable, total order
            x = new_order[i]
            j = i - 1
            while j >= lo:
                y = new_order[j]
                if score[y] > score[x] or (score[y] == score[x] and edges[y] > edges[x]):
                    new_order[j + 1] = y
                    j -= 1
                else:
                    break
            new_order[j + 1] = x
        for i in range(lo, hi):
            if new_order[i] != order[i]:
                same = False
    return same


@njit(cache=True)
def list_logs(group_ptr, order, logs, is_zero, values, log_before, zeros_before,
              none_open):  # pragma: no cover - compiled
    """`ddp._grouped_exclusive_cumprod` up to its ``np.exp`` (``log_before``, ``zeros_before``
    per ordered entry) and ``np.multiply.reduceat(1 − p[e], starts)`` (``none_open``)."""
    total, zeros = 0.0, 0
    for k in range(len(order)):
        i = order[k]
        total += logs[i]
        zeros += is_zero[i]
        log_before[k] = total - logs[i]
        zeros_before[k] = zeros - is_zero[i]
    for g in range(len(group_ptr) - 1):
        lo, hi = group_ptr[g], group_ptr[g + 1]
        base_log, base_zeros = log_before[lo], zeros_before[lo]
        prod = values[order[lo]]
        for k in range(lo, hi):
            log_before[k] = log_before[k] - base_log
            zeros_before[k] = zeros_before[k] - base_zeros
            if k > lo:
                prod *= values[order[k]]
        none_open[g] = prod


@njit(cache=True)
def list_weights(order, p_edge, exp_before, zeros_before, w):  # pragma: no cover - compiled
    """w = p[e]·where(zeros_before > 0, 0, exp(log_before)) per ordered entry."""
    for k in range(len(order)):
        w[k] = p_edge[order[k]] * (0.0 if zeros_before[k] > 0 else exp_before[k])


@njit(cache=True)
def moments(group_ptr, nodes, order, head, c1, c2, w, none_open, penalty, penalty2,
            destination, mean, second, new_mean, new_second, term,
            term2):  # pragma: no cover - compiled
    """The round's moments under the lists (`ddp.solve_lists`); returns max |Δ mean|."""
    for k in range(len(order)):
        i = order[k]
        h = head[i]
        term[k] = w[k] * (c1[i] + mean[h])
        term2[k] = w[k] * (c2[i] + 2 * c1[i] * mean[h] + second[h])
    new_mean[:] = penalty
    new_second[:] = penalty2
    for g in range(len(group_ptr) - 1):
        lo, hi = group_ptr[g], group_ptr[g + 1]
        s1 = term[lo] + _pairwise_sum(term[lo + 1:hi], hi - lo - 1)
        s2 = term2[lo] + _pairwise_sum(term2[lo + 1:hi], hi - lo - 1)
        new_mean[nodes[g]] = s1 + none_open[g] * penalty
        new_second[nodes[g]] = s2 + none_open[g] * penalty2
    new_mean[destination] = 0.0
    new_second[destination] = 0.0
    change = 0.0
    for v in range(len(mean)):
        d = abs(new_mean[v] - mean[v])
        if d > change or d != d:
            change = d
    return change


def iterate(edges: np.ndarray, tails: np.ndarray, head: np.ndarray, c1: np.ndarray,
            c2: np.ndarray, link_var: np.ndarray, p_edge: np.ndarray, mean: np.ndarray,
            second: np.ndarray, penalty: float, destination: int, zeta: float, theta: float,
            max_it: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, bool]:
    """The rounds of `ddp.solve_lists` on its edges (arrays indexed like ``edges``: heads, link
    moments, open probabilities); returns (order, mean, second, rounds, converged)."""
    n = len(edges)
    order = np.lexsort((edges, tails))
    t = tails[order]
    starts = np.flatnonzero(np.r_[True, t[1:] != t[:-1]])
    group_ptr = np.r_[starts, n].astype(np.int64)
    nodes = t[starts]
    values = 1.0 - p_edge
    is_zero = values <= 0
    logs = np.log(np.where(is_zero, 1.0, values))
    is_zero = is_zero.astype(np.int64)
    score, new_order = np.empty(n), np.empty(n, dtype=np.int64)
    log_before, zeros_before = np.empty(n), np.empty(n, dtype=np.int64)
    none_open, w = np.empty(len(nodes)), np.empty(n)
    term, term2 = np.empty(n), np.empty(n)
    new_mean, new_second = np.empty_like(mean), np.empty_like(mean)
    penalty2 = penalty ** 2
    zeta = float(zeta)
    rounds, converged, first = 0, False, True
    for rounds in range(1, max_it + 1):
        same = sort_lists(group_ptr, edges, head, c1, link_var, mean, second, zeta, order,
                          new_order, score) and not first
        order, new_order = new_order, order
        if not same:
            list_logs(group_ptr, order, logs, is_zero, values, log_before, zeros_before,
                      none_open)
            list_weights(order, p_edge, np.exp(log_before), zeros_before, w)
        first = False
        change = moments(group_ptr, nodes, order, head, c1, c2, w, none_open, penalty,
                         penalty2, destination, mean, second, new_mean, new_second, term,
                         term2)
        mean, new_mean = new_mean, mean
        second, new_second = new_second, second
        if same and change <= theta:
            converged = True
            break
    return order, mean, second, rounds, converged
