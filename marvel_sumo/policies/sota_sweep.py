"""The DOT layer sweep compiled with numba: the loop of `sota_table.solve_sota`, same arithmetic.

`solve_sota` fills J layer by layer (r = 0..L); each layer is a gather over the active (edge,
bin) entries, a grouped max (or p-aware expected max) over each node's out-edges, and, where
zero-bin links couple the layer to itself, a fixed-point iteration. In numpy every layer costs
some twenty array calls whatever its size; on Winnipeg (L ≈ 400, ~8 fixed-point rounds a layer)
those calls are nearly all of a table's time. This module runs the same loop compiled, in the
same order of floating-point operations as the numpy form (`np.bincount` accumulates entries in
order; a row ``sum`` is numpy's pairwise sum; the sort is stable), so the tables are identical
bit for bit — `tests/test_dot_sweep.py` checks that against the numpy loop.

numba is optional (the ``fast`` extra); `sota_table` imports this module on its first table and
runs the numpy loop when numba is missing. Compiled code is cached next to this file
(``cache=True``), so only the first run on a machine pays the compilation (~5 s).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _pairwise_sum(a, n):  # pragma: no cover - compiled
    """numpy's pairwise summation of a[0:n] (loops_utils.h: 8 accumulators from n = 8)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    if n <= 128:
        r = a[:8].copy()
        i = 8
        while i < n - (n % 8):
            for j in range(8):
                r[j] += a[i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return _pairwise_sum(a, half) + _pairwise_sum(a[half:], n - half)


@njit(cache=True)
def _node_value(values, starts, n, groups, index, valid, p, out, v, order, term):  # pragma: no cover
    """`sota_table._ExpectedMax.__call__` into ``out``."""
    count = len(starts)
    for g in range(count):
        end = starts[g + 1] if g + 1 < count else n
        best = values[starts[g]]
        for i in range(starts[g] + 1, end):
            if values[i] > best:
                best = values[i]
        out[g] = best
    width = index.shape[1]
    for a in range(len(groups)):
        for c in range(width):
            v[c] = values[index[a, c]] if valid[a, c] else -1.0
            order[c] = c
        for c in range(1, width):  # stable insertion sort by −v
            o = order[c]
            key = -v[o]
            j = c - 1
            while j >= 0 and -v[order[j]] > key:
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = o
        before = 1.0
        for c in range(width):
            o = order[c]
            pc = p[a, o]
            vc = v[o] if v[o] > 0.0 else 0.0
            term[c] = vc * pc * before
            before = before * (1.0 - pc)
        out[groups[a]] = _pairwise_sum(term, width)


@njit(cache=True)
def sweep(flat, horizon, n, n_nodes, tolerance, later_from, later_base, later_q, later_pos,
          same_from, same_base, same_q, same_pos, starts, nodes_at, group, groups, index, valid,
          p):  # pragma: no cover - compiled
    """The layer loop of `solve_sota` on ``flat`` (in place); returns ``used`` per kept edge."""
    used = np.zeros(n, dtype=np.bool_)
    count = len(starts)
    total = np.zeros(n)
    with_same = np.zeros(n)
    best = np.zeros(count)
    again = np.zeros(count)
    width = max(index.shape[1], 1)
    v = np.zeros(width)
    order = np.zeros(width, dtype=np.int64)
    term = np.zeros(width)
    m_later = 0
    m_same = 0
    for r in range(horizon + 1 if n else 0):
        while m_later < len(later_from) and later_from[m_later] <= r:
            m_later += 1
        while m_same < len(same_from) and same_from[m_same] <= r:
            m_same += 1
        if m_later == 0 and m_same == 0:
            continue
        total[:] = 0.0
        for i in range(m_later):
            total[later_pos[i]] += later_q[i] * flat[later_base[i] + r]
        _node_value(total, starts, n, groups, index, valid, p, best, v, order, term)
        with_same[:] = total
        for _ in range(n_nodes if m_same else 0):
            for g in range(count):
                flat[nodes_at[g] + r] = best[g]
            with_same[:] = 0.0
            for i in range(m_same):
                with_same[same_pos[i]] += same_q[i] * flat[same_base[i] + r]
            for e in range(n):
                with_same[e] = total[e] + with_same[e]
            _node_value(with_same, starts, n, groups, index, valid, p, again, v, order, term)
            change = 0.0
            for g in range(count):
                d = abs(again[g] - best[g])
                if d > change:
                    change = d
            best[:] = again
            if change <= tolerance:
                break
        for g in range(count):
            flat[nodes_at[g] + r] = best[g]
        for e in range(n):
            b = best[group[e]]
            if with_same[e] >= b - 1e-12 and b > 0:
                used[e] = True
    return used
