"""HOP's shortest times in its N scenarios, compiled with numba: one Dijkstra per scenario.

`hop.ScenarioCopies.distances` stacks the changed scenarios as disjoint copies of the reversed
network and runs one scipy Dijkstra on the stacked matrix; building that matrix and scipy's
Fibonacci heap are most of a Winnipeg episode. Here each scenario is a binary-heap Dijkstra
(lazy deletion) straight on the reversed network's CSR slots and the scenario's weight row.
The times are identical bit for bit: a label-setting search returns, for every node, the least
over paths of the path's cost summed edge by edge from the destination (the relaxation
``d[x] + w < d[y]`` is the same as scipy's, and floating-point addition of a non-negative weight
is monotone, so the least is reached whatever the order of the search); infinite weights
(closed edges) are no edges, as in scipy. `tests/test_hop_dijkstra.py` checks it against scipy.

numba is optional (the ``fast`` extra); `hop` imports this module on its first solve and runs
scipy when numba is missing.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _push(heap_d, heap_v, size, d, v):  # pragma: no cover - compiled
    """Binary min-heap push (the hole moves up; no swaps)."""
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if heap_d[parent] <= d:
            break
        heap_d[i], heap_v[i] = heap_d[parent], heap_v[parent]
        i = parent
    heap_d[i], heap_v[i] = d, v
    return size + 1


@njit(cache=True)
def _pop(heap_d, heap_v, size):  # pragma: no cover - compiled
    """Binary min-heap pop (the last entry sinks from the root's hole; no swaps)."""
    d, v = heap_d[0], heap_v[0]
    size -= 1
    last_d, last_v = heap_d[size], heap_v[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and heap_d[child + 1] < heap_d[child]:
            child += 1
        if last_d <= heap_d[child]:
            break
        heap_d[i], heap_v[i] = heap_d[child], heap_v[child]
        i = child
    heap_d[i], heap_v[i] = last_d, last_v
    return d, v, size


@njit(cache=True)
def distances(indptr, indices, slot_edge, cost, is_open, rows, destination,
              out):  # pragma: no cover - compiled
    """out[r, :] = shortest times to ``destination`` in scenario ``rows[r]`` (link costs
    ``cost[rows[r]]``, the links with ``is_open[rows[r]]`` False closed), on the reversed
    network's CSR (``indptr``, ``indices``, the edge of every slot ``slot_edge``)."""
    n = len(indptr) - 1
    heap_d = np.empty(len(indices) + n + 1)
    heap_v = np.empty(len(indices) + n + 1, dtype=np.int64)
    for r in range(len(rows)):
        row = rows[r]
        d = out[r]
        d[:] = np.inf
        d[destination] = 0.0
        size = _push(heap_d, heap_v, 0, 0.0, destination)
        _settle(indptr, indices, slot_edge, cost[row], is_open[row], is_open[row], d, heap_d,
                heap_v, size)


@njit(cache=True)
def _settle(indptr, indices, slot_edge, cost, open_a, open_b, d, heap_d, heap_v,
            size):  # pragma: no cover - compiled
    """Dijkstra from the heap's labels over the links open in both ``open_a`` and ``open_b``
    (a popped label above the node's current one is stale and skipped)."""
    while size:
        dx, x, size = _pop(heap_d, heap_v, size)
        if dx > d[x]:
            continue
        for s in range(indptr[x], indptr[x + 1]):
            e = slot_edge[s]
            if not (open_a[e] and open_b[e]):
                continue
            y = indices[s]
            nd = dx + cost[e]
            if nd < d[y]:
                d[y] = nd
                size = _push(heap_d, heap_v, size, nd, y)


@njit(cache=True)
def repair(indptr, indices, slot_edge, out_ptr, out_slot, tail, head, in_template, cost,
           is_open, was_open, rows, edges, destination, out):  # pragma: no cover - compiled
    """Update the shortest times ``out[r]`` of scenario ``rows[r]`` from the links open in
    ``was_open`` to those open in ``is_open`` (they differ on ``edges`` only), exactly.

    Closings first (dynamic shortest paths, Ramalingam & Reps 1996): a node loses its time
    when no tight link (c + d(head) = d(tail), same floating-point sum) still open leads to a
    node that kept its own; those nodes are re-labelled by a Dijkstra seeded from the nodes
    that kept theirs. Then openings: a Dijkstra from the tails the opened links improve. Each
    phase returns the least path sums, as a full Dijkstra would, bit for bit. A tight link that
    adds nothing in floating point (d(head) = d(tail): zero-cost ties could support each other)
    makes the row fall back to a full Dijkstra. ``out_ptr``/``out_slot``: the CSR slots of each
    node's out-links (original direction)."""
    n = len(indptr) - 1
    heap_d = np.empty(len(indices) + n + 1)
    heap_v = np.empty(len(indices) + n + 1, dtype=np.int64)
    affected = np.zeros(n, dtype=np.bool_)
    queue = np.empty(len(indices) + len(edges) + 1, dtype=np.int64)
    lost = np.empty(n, dtype=np.int64)
    for r in range(len(rows)):
        row = rows[r]
        d = out[r]
        c, now, before = cost[row], is_open[row], was_open[row]
        top = 0
        for e in edges:
            if in_template[e] and before[e] and not now[e]:
                queue[top] = tail[e]
                top += 1
        n_lost, unsafe = 0, False
        while top and not unsafe:
            top -= 1
            u = queue[top]
            if u == destination or affected[u] or d[u] == np.inf:
                continue
            supported = False
            for k in range(out_ptr[u], out_ptr[u + 1]):
                s = out_slot[k]
                e = slot_edge[s]
                v = head[e]
                if not (before[e] and now[e]) or affected[v]:
                    continue
                if d[v] + c[e] == d[u]:
                    if d[v] == d[u]:
                        unsafe = True
                    supported = True
                    break
            if supported:
                continue
            affected[u] = True
            lost[n_lost] = u
            n_lost += 1
            for s in range(indptr[u], indptr[u + 1]):
                e = slot_edge[s]
                y = indices[s]
                if before[e] and not affected[y] and d[u] + c[e] == d[y]:
                    queue[top] = y
                    top += 1
        if unsafe:
            for i in range(n_lost):
                affected[lost[i]] = False
            d[:] = np.inf
            d[destination] = 0.0
            size = _push(heap_d, heap_v, 0, 0.0, destination)
            _settle(indptr, indices, slot_edge, c, now, now, d, heap_d, heap_v, size)
            continue
        for i in range(n_lost):
            d[lost[i]] = np.inf
        size = 0
        for i in range(n_lost):
            u = lost[i]
            best = np.inf
            for k in range(out_ptr[u], out_ptr[u + 1]):
                e = slot_edge[out_slot[k]]
                v = head[e]
                if before[e] and now[e] and not affected[v]:
                    nd = d[v] + c[e]
                    if nd < best:
                        best = nd
            if best < np.inf:
                d[u] = best
                size = _push(heap_d, heap_v, size, best, u)
        for i in range(n_lost):
            affected[lost[i]] = False
        _settle(indptr, indices, slot_edge, c, before, now, d, heap_d, heap_v, size)
        size = 0
        for e in edges:
            if in_template[e] and now[e] and not before[e]:
                u, v = tail[e], head[e]
                nd = d[v] + c[e]
                if nd < d[u]:
                    d[u] = nd
                    size = _push(heap_d, heap_v, size, nd, u)
        _settle(indptr, indices, slot_edge, c, now, now, d, heap_d, heap_v, size)
