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
def _values(values, todo, k, starts, uncertain_row, index, valid, p, out, v, order,
            term):  # pragma: no cover - compiled
    """`sota_table._ExpectedMax` of the groups ``todo[:k]`` into ``out``: a group's max, or
    the expected best open edge where it holds an uncertain edge (padded row
    ``uncertain_row[g]``), in numpy's order of operations."""
    width = index.shape[1]
    for c in range(k):
        g = todo[c]
        a = uncertain_row[g]
        if a < 0:
            best = values[starts[g]]
            for i in range(starts[g] + 1, starts[g + 1]):
                if values[i] > best:
                    best = values[i]
            out[g] = best
            continue
        for j in range(width):
            v[j] = values[index[a, j]] if valid[a, j] else -1.0
            order[j] = j
        for j in range(1, width):  # stable insertion sort by −v
            o = order[j]
            key = -v[o]
            i = j - 1
            while i >= 0 and -v[order[i]] > key:
                order[i + 1] = order[i]
                i -= 1
            order[i + 1] = o
        before = 1.0
        for j in range(width):
            o = order[j]
            pj = p[a, o]
            vj = v[o] if v[o] > 0.0 else 0.0
            term[j] = vj * pj * before
            before = before * (1.0 - pj)
        out[g] = _pairwise_sum(term, width)


@njit(cache=True)
def sweep(flat, horizon, n, n_nodes, tolerance, later_from, later_base, later_q, later_pos,
          same_from, same_base, same_q, same_pos, starts, nodes_at, group, groups, index, valid,
          p):  # pragma: no cover - compiled
    """The layer loop of `solve_sota` on ``flat`` (in place); returns ``used`` per kept edge.

    The fixed-point rounds re-evaluate only the groups holding an active zero-bin edge: every
    other group's edges get a backup of exactly 0 added, so its value stays node_value(total),
    as in the numpy loop, which recomputes it. After the first round, only the groups with an
    edge whose value changed in the last round (the rest would repeat their value exactly):
    Winnipeg's aware tables take ~10 rounds a layer, most of them settling a few groups."""
    used = np.zeros(n, dtype=np.bool_)
    count = len(starts)
    starts = np.append(starts, n)  # group g holds the edges starts[g]:starts[g + 1]
    uncertain_row = np.full(count, -1, dtype=np.int64)
    for a in range(len(groups)):
        uncertain_row[groups[a]] = a
    total = np.zeros(n)
    with_same = np.zeros(n)
    extra = np.zeros(n)
    best = np.zeros(count)
    again = np.zeros(count)
    every = np.arange(count)
    width = max(index.shape[1], 1)
    v = np.zeros(width)
    order = np.zeros(width, dtype=np.int64)
    term = np.zeros(width)
    is_coupled = np.zeros(count, dtype=np.bool_)
    coupled = np.zeros(count, dtype=np.int64)
    is_dirty = np.zeros(count, dtype=np.bool_)
    dirty = np.zeros(count, dtype=np.int64)
    n_coupled = 0
    is_touched = np.zeros(n, dtype=np.bool_)
    touched = np.zeros(n, dtype=np.int64)
    n_touched = 0
    m_later = 0
    m_same = 0
    for r in range(horizon + 1 if n else 0):
        while m_later < len(later_from) and later_from[m_later] <= r:
            m_later += 1
        while m_same < len(same_from) and same_from[m_same] <= r:
            e = same_pos[m_same]
            if not is_touched[e]:
                is_touched[e] = True
                touched[n_touched] = e
                n_touched += 1
            g = group[e]
            if not is_coupled[g]:
                is_coupled[g] = True
                coupled[n_coupled] = g
                n_coupled += 1
            m_same += 1
        if m_later == 0 and m_same == 0:
            continue
        total[:] = 0.0
        for i in range(m_later):
            total[later_pos[i]] += later_q[i] * flat[later_base[i] + r]
        _values(total, every, count, starts, uncertain_row, index, valid, p, best, v, order, term)
        with_same[:] = total
        # `dirty[:n_dirty]`: the groups a round re-evaluates. A group none of whose edges'
        # values changed since the last round would give its last value again, bit for bit,
        # so only the first round evaluates every coupled group
        n_dirty = n_coupled
        dirty[:n_coupled] = coupled[:n_coupled]
        for round_ in range(n_nodes if m_same else 0):
            if round_ == 0:
                for g in range(count):
                    flat[nodes_at[g] + r] = best[g]
            else:
                for c in range(n_dirty):
                    g = dirty[c]
                    flat[nodes_at[g] + r] = best[g]
                n_dirty = 0
            for c in range(n_touched):
                extra[touched[c]] = 0.0
            for i in range(m_same):
                extra[same_pos[i]] += same_q[i] * flat[same_base[i] + r]
            for c in range(n_touched):
                e = touched[c]
                value = total[e] + extra[e]
                if round_ > 0 and value != with_same[e] and not is_dirty[group[e]]:
                    is_dirty[group[e]] = True
                    dirty[n_dirty] = group[e]
                    n_dirty += 1
                with_same[e] = value
            _values(with_same, dirty, n_dirty, starts, uncertain_row, index, valid, p, again, v,
                    order, term)
            change = 0.0
            for c in range(n_dirty):
                g = dirty[c]
                is_dirty[g] = False
                d = abs(again[g] - best[g])
                if d > change:
                    change = d
                best[g] = again[g]
            if change <= tolerance:
                break
        for g in range(count):
            flat[nodes_at[g] + r] = best[g]
        for e in range(n):
            b = best[group[e]]
            if with_same[e] >= b - 1e-12 and b > 0:
                used[e] = True
    return used
