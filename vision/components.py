"""Connected components of a packed mask, as runs, compiled.

The general path (:mod:`vision.occluded`) labels each colour's mask window by window, and
then looks at each blob's pixels only: who owns it, where its window lies, which of its
pixels to copy. Labelled pixel by pixel (unpacked, scanned, written back as a label image),
that cost three passes over every window. Here the runs of set pixels are read straight
off the packed words (a run starts at a set bit whose left neighbour is unset, and ends at
one whose right neighbour is), joined by union-find over the runs of neighbouring rows,
and each blob is the list of its runs: 8-connected components, numbered in raster order of
their first pixel as :func:`vision.grid._label` numbers them (the tests hold the two, and
OpenCV, to the same partition).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from arena_planners.vision.grid import _find, numbered
from arena_planners.vision.morphology import lowest_bit, popcount

_ONE = np.uint64(1)
_TOP = np.uint64(63)


@njit(cache=True, nogil=True)
def runs(bits):  # pragma: no cover - compiled
    """The runs of set pixels of packed ``bits`` (:func:`vision.morphology.pack`), in
    raster order: arrays of their rows, first pixels and ends (one past the last)."""
    h, nw = bits.shape
    n = 0
    for y in range(h):  # count the runs: the set bits with an unset left neighbour
        carry = np.uint64(0)
        for j in range(nw):
            v = bits[y, j]
            n += popcount(v & ~((v << _ONE) | carry))
            carry = v >> _TOP
    row, start, end = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    k = e = 0
    for y in range(h):
        carry = np.uint64(0)
        for j in range(nw):
            v = bits[y, j]
            nxt = bits[y, j + 1] << _TOP if j + 1 < nw else np.uint64(0)
            firsts = v & ~((v << _ONE) | carry)  # a run's first pixel
            lasts = v & ~((v >> _ONE) | nxt)  # a run's last pixel
            carry = v >> _TOP
            while firsts:
                row[k], start[k] = y, (j << 6) + lowest_bit(firsts)
                firsts &= firsts - _ONE
                k += 1
            while lasts:
                end[e] = (j << 6) + lowest_bit(lasts) + 1
                lasts &= lasts - _ONE
                e += 1
    return row, start, end


@njit(cache=True, nogil=True)
def components(row, start, end):  # pragma: no cover - compiled
    """The 8-connected components of the runs (:func:`runs`' arrays): their count
    (background included, as OpenCV counts), each run's component (1, 2, ... in raster
    order of each component's first pixel), OpenCV's stats (x, y, width, height, area;
    row 0 left empty) and the runs grouped by component: component ``j``'s runs are
    ``order[first[j]:first[j + 1]]``, in raster order."""
    n = len(row)
    parent = np.arange(n, dtype=np.int32)
    lo = 0  # the first run of the row above that may still touch
    for k in range(n):
        y = row[k]
        while lo < k and row[lo] < y - 1:
            lo += 1
        for q in range(lo, k):
            if row[q] != y - 1:
                continue
            if start[q] <= end[k] and end[q] >= start[k]:  # touching, diagonals too
                a, b = _find(parent, k), _find(parent, q)
                if a != b:
                    parent[max(a, b)] = min(a, b)
    label, count = numbered(parent, 0, n)  # a root is its component's first run
    stats = np.zeros((count, 5), np.int64)
    box = np.empty((count, 4), np.int64)
    box[:, 0], box[:, 1], box[:, 2], box[:, 3] = 1 << 62, 1 << 62, -1, -1
    first = np.zeros(count + 1, np.int64)
    for k in range(n):
        j = label[k]
        box[j, 0], box[j, 1] = min(box[j, 0], start[k]), min(box[j, 1], row[k])
        box[j, 2], box[j, 3] = max(box[j, 2], end[k]), max(box[j, 3], row[k])
        stats[j, 4] += end[k] - start[k]
        first[j + 1] += 1
    for j in range(1, count):
        stats[j, 0], stats[j, 1] = box[j, 0], box[j, 1]
        stats[j, 2], stats[j, 3] = box[j, 2] - box[j, 0], box[j, 3] - box[j, 1] + 1
    for j in range(count):
        first[j + 1] += first[j]
    order = np.empty(n, np.int64)
    fill = first[:-1].copy()
    for k in range(n):  # stable: each component's runs stay in raster order
        order[fill[label[k]]] = k
        fill[label[k]] += 1
    return count, label, stats, order, first
