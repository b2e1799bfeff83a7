"""The general path's circles, compiled: every blob of every colour in one region, at once.

A disc the whole-disc pass cannot vouch for (partly hidden by a neighbour, cut by the
image edge, merged with a same-coloured one) is measured blob by blob: in a window round
the blob, the coverage of its colour over what lies under it (:func:`coverage_map`); a
whole disc from its moments; otherwise seeds at the distance transform's peaks, one per
disc of a merged chain, refined on the visible sub-pixel edge (:func:`_fit_points`, run
again from where it settled while that moves a circle: :func:`_regrown`) and joined where
one circle explains the edge as well as two (:func:`_join_split`).

The trap's and corridor's walls are chains of 20-30 discs, one blob each; done one Python
call and a dozen OpenCV calls a blob, and each colour's mask labelled over the whole box of
the chain, the calls were most of a frame's time. Here a region is one call. The plain
twin, :func:`vision.reference.region_circles`, does the same with OpenCV's morphology,
labelling and distance transform over the whole box; the tests hold the two equal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena_planners.vision.components import components, runs
from arena_planners.vision.discs import (
    COV_AREA,
    COV_HIDDEN,
    COV_LEFT,
    COV_RED,
    COV_ROUND,
    COV_SUPPORT,
    COV_X,
    COV_Y,
    _fit_points,
    _join_split,
    coverage_map,
    is_whole_disc,
)
from arena_planners.vision.grid import _label
from arena_planners.vision.morphology import (
    closed3,
    dilate,
    dilate_max5,
    distance,
    lowest_bit,
    opened_disc5,
    pack,
    pack_equal,
    popcount,
    rect,
    unpack,
)

#: columns of a blob's circles (:func:`region_circles` adds the class)
CIRCLE_FIELDS = ("x", "y", "r", "marker", "red", "green", "blue")
#: px round a blob's box: its support (5x5, 2 px) and the ring round that (9x9, 4 px
#: more) fit inside
WINDOW_MARGIN = 6
#: px a side of the cells that split a colour's mask into groups no blob spans
CELL = 4
#: px round a group's (grown) cells. Two groups' colour pixels are at least 8 px apart
#: (their grown cells do not touch), beyond the 6 px a closing and an opening reach, and
#: a blob's pixels lie at least 3 px inside its grown cells; the margin puts the window's
#: edge, where the outside is ignored, on background a few px further out
GROUP_MARGIN = 4
#: the edge fit's passes: edge points ever nearer the current rim (px)
BANDS = np.array([6.0, 4.0, 2.5, 1.5, 1.5, 1.5])
#: seeds nearer each other than this share of the larger one's depth are one disc's
SEED_APART = 0.7
#: a dark blob wholly within this of a marker found before is its ring (px)
RING_REACH = 34.0


@njit(cache=True, nogil=True)
def region_circles(
    even, cls, colours, ring_class, roles, labels, region, x0, y0, scale,
    rgb, resid, ring_body, surfaces, size, min_radius,
):  # fmt: skip  # pragma: no cover - compiled
    """The circles of detection-grid ``region`` (``labels``, ``scale`` px a cell), from
    its box at ``x0, y0``: ``even``, its pixels under even light, and ``cls``, their
    nearest classes. ``colours``: the object classes to look for, in order (the ring's
    last: a blob of its colour wholly round a marker found before is that marker's ring,
    not an obstacle); ``roles[c]``: whether class ``c`` is a marker colour. ``size``: the
    frame's ``(w, h)``.

    Each colour's mask is closed over the 1-2 px seams where discs overlap, opened to drop
    thin pieces (anti-aliased rims of other colours, the laser) and labelled, piece by
    piece: the 4x4 cells holding the colour, grown by a cell, fall apart into groups that
    no blob spans, each worked in its own window (a chain's box is mostly other colours),
    packed, its blobs as runs (:mod:`vision.components`).

    Returns rows of :data:`CIRCLE_FIELDS` and a last column, the class.
    """
    h, w = cls.shape
    ncls = len(rgb)
    ch, cw = (h + CELL - 1) // CELL, (w + CELL - 1) // CELL
    occupied = np.zeros((ncls, ch, cw), np.uint8)
    for y in range(h):
        for x in range(w):
            k = cls[y, x]
            if k < ncls:
                occupied[k, y // CELL, x // CELL] = 1
    out = np.empty((0, len(CIRCLE_FIELDS) + 1))
    smallest = math.pi * min_radius * min_radius
    regions = labels.max() + 1
    for c in colours:
        markers = np.empty((0, 2))
        if c == ring_class:
            for i in range(len(out)):
                if out[i, 3] and roles[int(out[i, -1])]:
                    markers = np.concatenate((markers, out[i : i + 1, :2]))
        n, groups, boxes = _label(dilate(occupied[c], 3))
        for g in range(1, n):
            # the group's cells, and as many px round them as the closing and opening reach
            gy0 = max(boxes[g, 1] * CELL - GROUP_MARGIN, 0)
            gx0 = max(boxes[g, 0] * CELL - GROUP_MARGIN, 0)
            gy1 = min((boxes[g, 1] + boxes[g, 3]) * CELL + GROUP_MARGIN, h)
            gx1 = min((boxes[g, 0] + boxes[g, 2]) * CELL + GROUP_MARGIN, w)
            gw = gx1 - gx0
            bits = opened_disc5(closed3(pack_equal(cls[gy0:gy1, gx0:gx1], c), gw), gw)
            row, start, end = runs(bits)
            m, _, stats, order, first = components(row, start, end)
            # each of the window's columns' and rows' detection-grid cell
            cell_x = np.empty(gw, np.int64)
            for x in range(gw):
                cell_x[x] = min(int((x + x0 + gx0) / scale), labels.shape[1] - 1)
            cell_y = np.empty(gy1 - gy0, np.int64)
            for y in range(gy1 - gy0):
                cell_y[y] = min(int((y + y0 + gy0) / scale), labels.shape[0] - 1)
            for j in range(1, m):
                if stats[j, 4] < smallest:
                    continue
                mine = order[first[j] : first[j + 1]]  # its runs, in raster order
                # another group's blob the window reaches into is that group's
                k = mine[0]
                if groups[(row[k] + gy0) // CELL, (start[k] + gx0) // CELL] != g:
                    continue
                if _owner(row, start, end, mine, labels, regions, cell_x, cell_y) != region:
                    continue
                rows = _blob(
                    row, start, end, mine, stats[j], gx0, gy0, even, cls, c, ring_class,
                    x0, y0, rgb, resid, ring_body, surfaces, size, min_radius, markers,
                )  # fmt: skip
                tagged = np.empty((len(rows), len(CIRCLE_FIELDS) + 1))
                tagged[:, :-1], tagged[:, -1] = rows, c
                out = np.concatenate((out, tagged))
    return out


@njit(cache=True, nogil=True)
def _blob(
    row, start, end, mine, box, gx0, gy0, even, cls, c, ring_class, x0, y0,
    rgb, resid, ring_body, surfaces, size, min_radius, markers,
):  # fmt: skip  # pragma: no cover - compiled
    """The blob of runs ``mine`` (:mod:`vision.components`, over a window at ``gx0, gy0``
    in the box; ``box``: its stats there): its circles, none if it is a marker's ring."""
    h, w = cls.shape
    bx0, by0, bw, bh = box[0] + gx0, box[1] + gy0, box[2], box[3]
    wy0, wy1 = max(by0 - WINDOW_MARGIN, 0), min(by0 + bh + WINDOW_MARGIN, h)
    wx0, wx1 = max(bx0 - WINDOW_MARGIN, 0), min(bx0 + bw + WINDOW_MARGIN, w)
    blob = np.zeros((wy1 - wy0, wx1 - wx0), np.uint8)
    for k in mine:
        blob[row[k] + gy0 - wy0, start[k] + gx0 - wx0 : end[k] + gx0 - wx0] = 1
    ox, oy = x0 + wx0, y0 + wy0  # the window's origin in the frame
    if c == ring_class and _is_ring(blob, ox, oy, markers):
        return np.empty((0, len(CIRCLE_FIELDS)))
    return _circles(
        even[wy0:wy1, wx0:wx1], cls[wy0:wy1, wx0:wx1], c, blob, rgb, resid, ring_body,
        surfaces, ox, oy, x0 + wx1, y0 + wy1, size, min_radius,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _owner(row, start, end, mine, labels, regions, columns, rows):  # pragma: no cover
    """The detection-grid region (``labels``, ``regions`` of them) most of the pixels of
    the runs ``mine`` fall in (0: none; ties to the lower-numbered); ``columns``,
    ``rows``: the cell of each of the runs' window's columns and rows."""
    votes = np.zeros(regions, np.int64)
    for k in mine:
        cells = labels[rows[row[k]]]
        for x in range(start[k], end[k]):
            votes[cells[columns[x]]] += 1
    votes[0] = 0
    return int(np.argmax(votes)) if votes.max() > 0 else 0


@njit(cache=True, nogil=True)
def _is_ring(blob, ox, oy, markers):  # pragma: no cover - compiled
    """Whether every pixel of ``blob`` (origin ``ox, oy``) lies within :data:`RING_REACH`
    of one of ``markers``: the dark ring round a course marker, whole or in pieces."""
    for k in range(len(markers)):
        mx, my = markers[k, 0], markers[k, 1]
        far = 0.0
        for y in range(blob.shape[0]):
            for x in range(blob.shape[1]):
                if blob[y, x]:
                    dx, dy = x + ox + 0.5 - mx, y + oy + 0.5 - my
                    far = max(far, dx * dx + dy * dy)
        if far < RING_REACH * RING_REACH:
            return True
    return False


@njit(cache=True, nogil=True)
def _circles(
    even, cls, c, blob, rgb, resid, ring_body, surfaces, ox, oy, ox1, oy1, size, min_radius
):  # pragma: no cover - compiled
    """One blob's circles, in its window (frame box ``ox, oy .. ox1, oy1``)."""
    w = blob.shape[1]
    grown = rect(pack(blob), w, 2, 2, True)
    support, around = unpack(grown, w), unpack(rect(grown, w, 4, 4, True), w)
    marker, alpha, valid, st = coverage_map(
        even, cls, blob, support, around, c, rgb, resid, ring_body, surfaces, ox, oy
    )
    w, h = size
    cut = (
        (ox == 0 and st[COV_LEFT] != 0)
        or (oy == 0 and st[COV_LEFT + 1] != 0)
        or (ox1 == w and st[COV_LEFT + 2] != 0)
        or (oy1 == h and st[COV_LEFT + 3] != 0)
    )
    moments = np.array([[st[COV_X], st[COV_Y], math.sqrt(st[COV_AREA] / math.pi)]])
    if is_whole_disc(cut, st[COV_HIDDEN], st[COV_SUPPORT], st[COV_ROUND]):
        circles = moments
    else:
        circles = _seeds(blob, min_radius)
        circles[:, 0] += ox
        circles[:, 1] += oy
        if len(circles) == 0:
            circles = moments
        ex, ey, ea = _edge_points(alpha, valid, ox, oy)
        circles = _join_split(ex, ey, ea, _regrown(ex, ey, ea, circles), BANDS)
    rows = np.empty((len(circles), len(CIRCLE_FIELDS)))
    for i in range(len(circles)):
        rows[i, 0], rows[i, 1], rows[i, 2] = circles[i, 0], circles[i, 1], circles[i, 2]
        rows[i, 3] = marker
        rows[i, 4], rows[i, 5], rows[i, 6] = st[COV_RED], st[COV_RED + 1], st[COV_RED + 2]
    return rows


@njit(cache=True, nogil=True)
def _seeds(blob, min_radius):  # pragma: no cover - compiled
    """Initial circles ``(x, y, r)`` (window coordinates) at the distance transform's
    peaks: one per disc of a merged chain, greedily, deepest first (ties in raster
    order).

    Worked on the blob's box and 2 px round it where the window has them: a step of the
    chamfer is at most 2 px, so no distance to a pixel beyond those 2 px is shorter than
    to one within them, and a peak (at least ``min_radius`` >= 2 deep) sees only the box
    in its 5x5 square."""
    h, w = blob.shape
    y0, y1, x0, x1 = h, -1, w, -1
    for y in range(h):
        for x in range(w):
            if blob[y, x]:
                y0, y1, x0, x1 = min(y0, y), max(y1, y), min(x0, x), max(x1, x)
    y0, x0 = max(y0 - 2, 0), max(x0 - 2, 0)
    y1, x1 = min(y1 + 3, h), min(x1 + 3, w)
    dist = distance(blob[y0:y1, x0:x1])
    top = dilate_max5(dist)
    px, py, depth = [], [], []
    for y in range(y1 - y0):
        for x in range(x1 - x0):
            if dist[y, x] >= top[y, x] and dist[y, x] >= min_radius:
                px.append(x + x0)
                py.append(y + y0)
                depth.append(-dist[y, x])
    order = np.argsort(np.array(depth, np.float32), kind="mergesort")
    chosen = np.empty((len(order), 3))
    m = 0
    for i in order:
        x, y, r = px[i] + 0.5, py[i] + 0.5, -float(depth[i])
        apart = True
        for k in range(m):
            gap = math.hypot(x - chosen[k, 0], y - chosen[k, 1])
            if gap <= SEED_APART * max(r, chosen[k, 2]):
                apart = False
                break
        if apart:
            chosen[m, 0], chosen[m, 1], chosen[m, 2] = x, y, r
            m += 1
    return chosen[:m]


@njit(cache=True, nogil=True)
def _edge_points(alpha, valid, ox, oy):  # pragma: no cover - compiled
    """The blob's edge evidence: pixels of partial coverage on the boundary of the
    half-covered mask (noise makes interior and exterior pixels look partial too), where
    a hidden pixel inside the closed mask counts as covered; their centres (frame
    coordinates, raster order) and coverage.

    Worked on packed masks (built in one pass over ``alpha``), and the points read off
    the set bits: 2x the pixel-by-pixel version."""
    h, w = alpha.shape
    nw = (w + 63) >> 6
    half = np.zeros((h, nw), np.uint64)
    seen = np.zeros((h, nw), np.uint64)  # valid
    partial = np.zeros((h, nw), np.uint64)  # valid, coverage 0.02-0.98
    lo, hi, mid = np.float32(0.02), np.float32(0.98), np.float32(0.5)
    for y in range(h):
        for j in range(nw):
            vh = vs = vp = np.uint64(0)
            x0 = j << 6
            for b in range(min(64, w - x0)):
                a, ok, bit = alpha[y, x0 + b], valid[y, x0 + b], np.uint64(b)
                vh |= np.uint64(a > mid) << bit
                vs |= np.uint64(ok) << bit
                vp |= np.uint64(ok and a > lo and a < hi) << bit
            half[y, j], seen[y, j], partial[y, j] = vh, vs, vp
    filled = half | (closed3(half, w) & ~seen)  # hidden, inside the closed mask: covered
    edge = rect(filled, w, 1, 1, True) & ~rect(filled, w, 1, 1, False) & partial
    n = 0
    for y in range(h):
        for j in range(nw):
            n += popcount(edge[y, j])
    ex, ey, ea = np.empty(n), np.empty(n), np.empty(n)
    k = 0
    for y in range(h):
        for j in range(nw):
            v = edge[y, j]
            while v:
                x = (j << 6) + lowest_bit(v)
                v &= v - np.uint64(1)
                ex[k], ey[k], ea[k] = float(ox + x) + 0.5, float(oy + y) + 0.5, alpha[y, x]
                k += 1
    return ex, ey, ea


#: px: the edge fit runs its bands again while that moves a circle by more than this
REGROW = 0.05


@njit(cache=True, nogil=True)
def _regrown(ex, ey, ea, seeds):  # pragma: no cover - compiled
    """The edge fit from ``seeds``, its bands run again from where it settled while that
    moves a circle by more than :data:`REGROW` px (at most three times in all). A seed
    deep in a disc's visible crescent is small and off centre, and the first, widest band
    may miss the disc's far arcs: the fit then settles on the near ones (a corridor's
    half-hidden discs came out up to 4.6 px small); from there, the far arcs lie within
    the widest band."""
    out = _fit_points(ex, ey, ea, seeds, BANDS)
    for _ in range(2):
        again = _fit_points(ex, ey, ea, out, BANDS)
        moved = len(again) != len(out)
        for k in range(min(len(again), len(out))):
            for f in range(3):
                moved |= abs(again[k, f] - out[k, f]) > REGROW
        out = again
        if not moved:
            break
    return out
