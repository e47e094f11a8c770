"""PQL's block iterations compiled with numba: `pql._learn`, the same arithmetic in the same order.

A PQL table is 2·10⁴ synchronous Q-learning iterations in blocks of 50; in numpy each block is
some thirty array calls on arrays of a few thousand entries, so the calls, not the arithmetic,
are a table's time (~0.2 s on Winnipeg). This loop performs each block's operations in numpy's
order (`np.bincount` accumulates in sample order, `np.add.reduceat` and a sum over axis 0 add
rows one after another, maxima are exact), so the Q-tables are identical bit for bit —
`tests/test_pql_learn.py` checks that against `pql._learn`.

numba is optional (the ``fast`` extra): `pql` imports this module on its first table and runs
the numpy loop when numba is missing.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def learn(q, all_bins, is_open, decay, scale, last_scale, head, tail_rows, starts, goal, p_open,
          slot, in_group, u_row, to_u, n_nodes, horizon):  # pragma: no cover - compiled
    """`pql._learn` (same arguments, same result)."""
    q = q.copy()
    iterations, n = all_bins.shape
    block = len(decay)
    width = horizon + 2
    groups = len(starts)
    ends = np.empty(groups, dtype=np.int64)
    for g in range(groups):
        ends[g] = starts[g + 1] if g + 1 < groups else n
    uncertain = is_open.shape[0] > 0
    n_u, degree = slot.shape
    value = np.zeros((n_nodes, width))
    hist = np.zeros((n, width))
    target = np.zeros((n, horizon + 1))
    u_value = np.zeros((block, max(n_u, 1), width))
    done = 0
    while done < iterations:
        b = min(block, iterations - done)
        weights = decay[block - b:]
        value[:, :] = 0.0
        for g in range(groups):
            row = tail_rows[g]
            for c in range(horizon + 1):
                best = q[starts[g], c] if p_open[starts[g]] else 0.0
                for e in range(starts[g] + 1, ends[g]):
                    x = q[e, c] if p_open[e] else 0.0
                    if x > best:
                        best = x
                value[row, c + 1] = best
        for c in range(1, width):
            value[goal, c] = 1.0
        # `pql._binned_backup`: each link's weighted bin histogram, bins in ascending order
        hist[:, :] = 0.0
        for i in range(b):
            for e in range(n):
                k = min(all_bins[done + i, e], horizon + 1)
                hist[e, k] += weights[i]
        target[:, :] = 0.0
        for e in range(n):
            h = head[e]
            for k in range(horizon + 1):
                w = hist[e, k]
                if w == 0.0:
                    continue
                for r in range(horizon + 1):
                    column = r - k + 1
                    target[e, r] += w * value[h, column if column > 0 else 0]
        if uncertain:
            for i in range(b):
                for a in range(n_u):
                    u_value[i, a, 0] = 0.0
                    for c in range(horizon + 1):
                        best = 0.0
                        for d in range(degree):
                            s = slot[a, d]
                            x = q[s, c] if (is_open[done + i, s] and in_group[a, d]) else 0.0
                            if d == 0 or x > best:
                                best = x
                        u_value[i, a, c + 1] = best
            for t in to_u:
                a = u_row[head[t]]
                for r in range(horizon + 1):
                    acc = 0.0
                    for i in range(b):
                        column = r - all_bins[done + i, t] + 1
                        acc += weights[i] * u_value[i, a, column if column > 0 else 0]
                    target[t, r] = acc
        factor = scale if b == block else last_scale
        for e in range(n):
            for r in range(horizon + 1):
                q[e, r] = factor * q[e, r] + target[e, r]
        done += b
    return q
