"""Circles from anti-aliased coverage maps: exact moments for whole discs, a sub-pixel edge
fit for discs that are occluded, cut by the image edge or merged with a same-coloured
neighbour.

A pixel a disc of colour ``c`` partly covers, over a surface of colour ``u``, is the mix
``u + alpha (c - u)``: ``alpha``, its coverage, is the pixel's projection on the axis
``c - u`` (linear unmixing). Anti-aliasing makes coverage exact, so a whole disc's area,
centre and second moment come from the coverage map's moments, to a small fraction of a
pixel. :func:`whole_discs` does that for every region of the detection grid in one compiled
pass, each disc measured in its own light (:func:`_own_light`: the course's background is
shaded, its discs are not); what it cannot vouch for (a disc occluded, cut by the image
edge, merged with a neighbour) goes to :mod:`vision.occluded`, which seeds circles and
refines them on their visible edges with :func:`_fit_points` and :func:`_join_split`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena_planners.vision.grid import nearest, squared_norms
from arena_planners.vision.linalg import solve3s

#: columns of a disc fitted from a seed (:func:`refit_discs`' rows)
FIT_FIELDS = (
    "x", "y", "area", "roundness", "hidden", "support", "marker", "cut", "red", "green", "blue",
)  # fmt: skip
FIT_X, FIT_Y, FIT_AREA, FIT_ROUND, FIT_HIDDEN, FIT_SUPPORT, FIT_MARKER, FIT_CUT = range(8)
FIT_RED, FIT_GREEN, FIT_BLUE = 8, 9, 10
#: columns of :func:`coverage_map`'s ``stats``: the coverage moments, the hidden and support
#: pixel counts, whether the support touches the window's left, top, right and bottom edges,
#: and the blob's mean colour
COVERAGE_FIELDS = (
    "x", "y", "area", "roundness", "hidden", "support",
    "left", "top", "right", "bottom", "red", "green", "blue",
)  # fmt: skip
COV_X, COV_Y, COV_AREA, COV_ROUND, COV_HIDDEN, COV_SUPPORT = range(6)
COV_LEFT, COV_RED = 6, 10

#: a whole disc hides at most this share of its support, and is at most this much less round
#: (second moment over a disc's) than a disc. The course's discs are hard-edged and then
#: smoothed: whole ones measure 1.01-1.04 (1.00 drawn anti-aliased), up to 1.05 under noise;
#: two same-coloured discs merged, 0.8 radii apart, measure 1.06
WHOLE_HIDDEN, WHOLE_ROUNDNESS = 0.02, 1.06


#: a marker's surround is robot (body, plate, ring) all round: this much background
#: around a disc makes it an obstacle (one between black obstacles in a chain, one of a
#: marker's colour touching a robot)
_GROUND_MAX = 0.1


@njit(cache=True, nogil=True)
def what_is_under(body, plate, ground, dark, ring_body, surfaces, c):  # pragma: no cover
    """From the classes just outside a disc (counts of the flat body grey, the course's
    light plate, the background and the dark ring colour): whether it is a marker (mostly
    on a robot, or in a dark ring, and next to no background), and the class whose colour
    lies under it (the ring's, the plate's, the body's or the background's). ``surfaces``:
    the plate's and the ring's classes (-1: none); ``c``: the disc's own class (a
    ring-coloured disc in a ring is no marker: the ring's own pieces)."""
    total = max(body + plate + ground + dark, 1)
    marker = body + plate + dark > ring_body * total and ground <= _GROUND_MAX * total
    if not marker:
        return False, 0
    if dark > body + plate and surfaces[1] >= 0:
        return (True, surfaces[1]) if c != surfaces[1] else (False, 0)
    return True, (surfaces[0] if plate > body and surfaces[0] >= 0 else 1)


@njit(cache=True, nogil=True)
def is_whole_disc(cut, hidden, support, roundness):  # pragma: no cover - compiled
    """Whether a fitted disc is whole: not cut by the image edge, not partly hidden (at most
    2 % of its support neither its colour nor what lies under it), and round."""
    return not cut and hidden <= WHOLE_HIDDEN * support and roundness < WHOLE_ROUNDNESS


@njit(cache=True, nogil=True)
def _fit_points(ex, ey, ea, circles, bands):  # pragma: no cover - compiled
    """Refine ``circles`` on their visible edges ``(ex, ey)`` of coverage ``ea``.

    A pixel of partial coverage ``alpha`` straddles the edge, which lies ``alpha - 1/2`` px
    beyond its centre along the radius; those sub-pixel edge points, each given to the
    circle whose rim is nearest, are fitted by least squares (Kasa's algebraic fit), in
    passes that take edge points ever nearer the current rim (``bands``, px): wide at
    first, since a seed from a partly hidden disc can be several px off. A pass that
    repeats the band before it is skipped once that band has settled (no circle moved by
    :data:`_SETTLED` px). Points covered by another object or outside the image say
    nothing about the edge and are not given."""
    out = circles.copy()
    n = len(ex)
    owner = np.empty(n, np.int64)
    rim = np.empty(n)
    reach = np.empty(n)  # each point's distance from its circle's centre
    settled = False
    for b in range(len(bands)):
        band = bands[b]
        if len(out) == 0 or n < 8 or (settled and band == bands[b - 1]):
            break
        k_n = len(out)
        # each point goes to the circle whose rim is nearest (the first of equals): circle
        # by circle over all the points, which LLVM vectorizes
        rim[:] = np.inf
        owner[:] = 0
        reach[:] = 0.0
        for k in range(k_n):
            cx, cy, r = out[k, 0], out[k, 1], out[k, 2]
            for i in range(n):
                dx, dy = ex[i] - cx, ey[i] - cy
                c = math.sqrt(dx * dx + dy * dy)
                d = abs(c - r)
                nearer = d < rim[i]
                rim[i] = d if nearer else rim[i]
                owner[i] = k if nearer else owner[i]
                reach[i] = c if nearer else reach[i]
        # Kasa's fit, x^2 + y^2 + D x + E y + F = 0, each circle's sums in one pass over
        # the points, about the circle's current centre (the fit does not depend on the
        # origin; a near one keeps the sums well conditioned)
        sums = np.zeros((k_n, 9))  # count, sxx, sxy, syy, sx, sy, sz, sxz, syz
        for i in range(n):
            if rim[i] >= band:
                continue
            k = owner[i]
            cx, cy = out[k, 0], out[k, 1]
            # the edge lies alpha - 1/2 px beyond the pixel centre, radially
            d = max(reach[i], 1e-9)
            shift = ea[i] - 0.5
            qx = (ex[i] - cx) * (1.0 + shift / d)
            qy = (ey[i] - cy) * (1.0 + shift / d)
            z = qx * qx + qy * qy
            sums[k, 0] += 1.0  # (no view of the row here: its reference count costs more)
            sums[k, 1] += qx * qx
            sums[k, 2] += qx * qy
            sums[k, 3] += qy * qy
            sums[k, 4] += qx
            sums[k, 5] += qy
            sums[k, 6] += z
            sums[k, 7] += qx * z
            sums[k, 8] += qy * z
        new = out.copy()
        moved = 0.0
        for k in range(k_n):
            s = sums[k]
            if s[0] < 8:
                continue
            d, e, f, regular = solve3s(
                s[1], s[2], s[4], s[2], s[3], s[5], s[4], s[5], s[0], -s[7], -s[8], -s[6]
            )  # fmt: skip
            if not regular:
                continue
            ncx, ncy = -d / 2, -e / 2
            rr = ncx * ncx + ncy * ncy - f
            if rr > 0:
                new[k, 0], new[k, 1], new[k, 2] = ncx + out[k, 0], ncy + out[k, 1], math.sqrt(rr)
                moved = max(moved, abs(ncx), abs(ncy), abs(new[k, 2] - out[k, 2]))
        out = _merge_close(new) if k_n > 1 else new
        settled = len(out) == k_n and moved < _SETTLED
    return out


#: px: a pass of the edge fit that moves no circle by more than this has settled
_SETTLED = 1e-6


#: two circles whose centres are nearer than this share of their radii's sum may be one disc
#: seen in two pieces (neighbours in a chain sit at about 0.8)
_JOIN_NEAR = 0.75
#: one circle in place of two is the better model when it explains at least this share of
#: the edge points the two do (it has three parameters fewer). Measured on 1,800 pairs:
#: true neighbours score 0.14-0.96, one disc split in two 1.09-1.30 without noise and
#: 0.97-1.0 under camera noise of 16 grey levels
_JOIN_SHARE = 0.97


@njit(cache=True, nogil=True)
def _explained(ex, ey, ea, circles):  # pragma: no cover - compiled
    """How many edge points lie within 1 px of some circle's rim (the edge point sits
    ``alpha - 1/2`` px beyond its pixel centre, radially)."""
    n = 0
    for i in range(len(ex)):
        for k in range(len(circles)):
            dx, dy = ex[i] - circles[k, 0], ey[i] - circles[k, 1]
            if abs(dx) > circles[k, 2] + 1.5 or abs(dy) > circles[k, 2] + 1.5:
                continue  # beyond the rim by more than 1 px however ``ea`` shifts it
            d = math.sqrt(dx * dx + dy * dy) + ea[i] - 0.5
            if abs(d - circles[k, 2]) < 1.0:
                n += 1
                break
    return n


@njit(cache=True, nogil=True)
def _join_split(ex, ey, ea, circles, bands):  # pragma: no cover - compiled
    """One disc whose middle its neighbours cover shows two lobes, and the distance
    transform seeds one small circle in each. Try each near pair as one circle (seeded on
    the circle round both, refitted with the others): a circle fewer that explains at least
    as many edge points is the better model, and is kept."""
    out = circles
    joined = True
    while joined and len(out) >= 2:
        joined = False
        base = _explained(ex, ey, ea, out)
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                d = math.hypot(out[i, 0] - out[j, 0], out[i, 1] - out[j, 1])
                if d >= _JOIN_NEAR * (out[i, 2] + out[j, 2]):
                    continue
                trial = np.empty((len(out) - 1, 3))
                m = 0
                for k in range(len(out)):
                    if k != i and k != j:
                        trial[m] = out[k]
                        m += 1
                trial[m, 0] = (out[i, 0] + out[j, 0]) / 2
                trial[m, 1] = (out[i, 1] + out[j, 1]) / 2
                trial[m, 2] = d / 2 + max(out[i, 2], out[j, 2])
                trial = _fit_points(ex, ey, ea, trial, bands)
                if _explained(ex, ey, ea, trial) >= _JOIN_SHARE * base:
                    out, joined = trial, True
                    break
            if joined:
                break
    return out


#: circles closer than this share of the larger radius are one disc
_MERGE = 0.8


@njit(cache=True, nogil=True)
def _merge_close(circles):  # pragma: no cover - compiled
    """Two seeds on one partly hidden disc fit two circles near its centre: merge circles
    closer than ``_MERGE`` of the larger radius (neighbours in a chain sit ~1.5 radii
    apart)."""
    order = np.argsort(-circles[:, 2], kind="mergesort")
    out = np.empty_like(circles)
    m = 0
    for i in order:
        x, y, r = circles[i, 0], circles[i, 1], circles[i, 2]
        merged = False
        for k in range(m):
            if math.hypot(x - out[k, 0], y - out[k, 1]) < _MERGE * max(r, out[k, 2]):
                out[k, 0], out[k, 1] = (out[k, 0] + x) / 2, (out[k, 1] + y) / 2
                out[k, 2] = max(out[k, 2], r)
                merged = True
                break
        if not merged:
            out[m] = circles[i]
            m += 1
    return out[:m]


@njit(cache=True, nogil=True)
def coverage_map(
    even, cls, blob, support, ring, c, rgb, resid_max, ring_body, surfaces, x0, y0
):  # pragma: no cover - compiled
    """The coverage of class ``c`` over a window (``even``: the pixels under even light,
    ``cls``: their nearest classes), for the general path. What lies under the disc
    (:func:`what_is_under`) is told by the ``ring`` around it: a robot's body or plate or
    a dark ring for a marker, else the background. Within
    ``support``, a pixel that is no mix of the colour and what lies under it (farther than
    ``resid_max``) is hidden: not ``valid``, coverage 0.

    Returns ``marker, alpha, valid, stats`` with ``stats`` by :data:`COVERAGE_FIELDS`
    (``x0, y0``: the window's origin in the frame).
    """
    h, w = cls.shape
    body = plate = ground = dark = 0
    for y in range(h):
        for x in range(w):
            if ring[y, x] and not support[y, x]:
                body += cls[y, x] == 1
                plate += cls[y, x] == surfaces[0]
                ground += cls[y, x] == 0
                dark += cls[y, x] == surfaces[1]
    marker, u = what_is_under(body, plate, ground, dark, ring_body, surfaces, c)
    ar, ag, ab = rgb[c, 0] - rgb[u, 0], rgb[c, 1] - rgb[u, 1], rgb[c, 2] - rgb[u, 2]
    aa = ar * ar + ag * ag + ab * ab
    inverse = 1.0 / aa
    alpha = np.zeros((h, w), np.float32)
    valid = np.zeros((h, w), np.bool_)
    s0 = sx = sy = sxx = 0.0
    hidden = count = blob_n = 0
    mr = mg = mb = 0.0
    edges = np.zeros(4, np.bool_)
    for y in range(h):
        for x in range(w):
            if blob[y, x]:
                blob_n += 1
                mr += even[y, x, 0]
                mg += even[y, x, 1]
                mb += even[y, x, 2]
            if not support[y, x]:
                continue
            count += 1
            qr, qg = even[y, x, 0] - rgb[u, 0], even[y, x, 1] - rgb[u, 1]
            qb = even[y, x, 2] - rgb[u, 2]
            a = min(max((qr * ar + qg * ag + qb * ab) * inverse, 0.0), 1.0)
            tr, tg, tb = qr - a * ar, qg - a * ag, qb - a * ab
            if tr * tr + tg * tg + tb * tb >= resid_max * resid_max:
                hidden += 1
                continue
            valid[y, x] = True
            alpha[y, x] = a
            px, py = x0 + x + 0.5, y0 + y + 0.5
            s0 += a
            sx += a * px
            sy += a * py
            sxx += a * (px * px + py * py)
    stats = np.full(len(COVERAGE_FIELDS), np.nan)
    if s0 > 0:
        cx, cy = sx / s0, sy / s0
        second = sxx - s0 * (cx * cx + cy * cy)
        stats[COV_X], stats[COV_Y], stats[COV_AREA] = cx, cy, s0
        stats[COV_ROUND] = 2 * math.pi * second / (s0 * s0)
    else:
        stats[COV_AREA], stats[COV_ROUND] = 0.0, math.inf
    stats[COV_HIDDEN], stats[COV_SUPPORT] = hidden, count
    for y in range(h):  # whether the support touches the window's left and right edges
        edges[0] |= support[y, 0] != 0
        edges[2] |= support[y, w - 1] != 0
    for x in range(w):  # ... its top and bottom edges
        edges[1] |= support[0, x] != 0
        edges[3] |= support[h - 1, x] != 0
    for k in range(4):
        stats[COV_LEFT + k] = edges[k]
    n = max(blob_n, 1)
    stats[COV_RED], stats[COV_RED + 1], stats[COV_RED + 2] = mr / n, mg / n, mb / n
    return marker, alpha, valid, stats


# --- whole discs, compiled ----------------------------------------------------------------

#: columns of :func:`whole_discs`' result
DISC_FIELDS = ("region", "colour", "x", "y", "r", "marker", "red", "green", "blue")
_RING_POINTS = 64
_RING_COS = np.array([math.cos(2.0 * math.pi * i / _RING_POINTS) for i in range(_RING_POINTS)])
_RING_SIN = np.array([math.sin(2.0 * math.pi * i / _RING_POINTS) for i in range(_RING_POINTS)])
_SATURATED = 250.0  # grey levels: above this a channel may be clipped at 255
_FINE_MARGIN = (
    1.5  # px beyond the rim: partial pixels reach 0.71 px; a neighbour 1.5 px off is no hindrance
)


@njit(cache=True, nogil=True)
def whole_discs(
    frame, coef, rgb, count, mean, box, step, min_radius, ring_body, surfaces, resid_max
):  # pragma: no cover - compiled
    """Fit a whole disc to every region's samples of each object colour (classes >= 2).

    ``count``, ``mean``, ``box`` are the detection grid's per-region, per-class tallies.
    Returns ``(discs, fallback)``: one row per disc (:data:`DISC_FIELDS`) of the regions
    that passed, and per region whether it needs the general path: a disc there is cut
    by the image edge, partly hidden (more than 2 % of its support is neither its colour
    nor what lies under it), not round (second moment 6 % over a disc's), or inconsistent
    with its samples.
    """
    norm2 = squared_norms(rgb)
    regions, classes = count.shape
    out = np.zeros((regions * classes, len(DISC_FIELDS)))
    fallback = np.zeros(regions, np.bool_)
    m = 0
    for k in range(1, regions):
        first = m
        for c in range(2, classes):
            if c >= surfaces[0]:
                continue  # the plate (and a ring of no obstacle's colour): surfaces
            n = count[k, c]
            if n * step * step < math.pi * min_radius**2:
                continue  # too few samples for a disc of the smallest size
            row = _whole_disc(
                frame, coef, rgb, norm2, c, mean[k, c, 0], mean[k, c, 1],
                math.sqrt(n * step * step / math.pi), resid_max, ring_body, surfaces, -1,
            )  # fmt: skip
            x, y, area = row[FIT_X], row[FIT_Y], row[FIT_AREA]
            r = math.sqrt(max(area, 0.0) / math.pi)
            ok = (
                is_whole_disc(row[FIT_CUT], row[FIT_HIDDEN], row[FIT_SUPPORT], row[FIT_ROUND])
                and r >= min_radius
                and 0.5 * area < n * step * step < 1.6 * area
                and box[k, c, 0] > x - r - step
                and box[k, c, 1] > y - r - step
                and box[k, c, 2] < x + r + step
                and box[k, c, 3] < y + r + step
            )
            if not ok:
                fallback[k] = True
                break
            out[m, 0], out[m, 1], out[m, 2], out[m, 3], out[m, 4] = k, c, x, y, r
            out[m, 5], out[m, 6] = row[FIT_MARKER], row[FIT_RED]
            out[m, 7], out[m, 8] = row[FIT_GREEN], row[FIT_BLUE]
            m += 1
        if fallback[k]:
            m = first
    return out[:m], fallback


@njit(cache=True, nogil=True)
def refit_discs(frame, coef, rgb, seeds, resid_max, ring_body, surfaces, under):  # pragma: no cover
    """Whole discs fitted again from seeds ``(x, y, r, class)`` (rows), as
    :func:`whole_discs` fits them from the detection grid: one row of :data:`FIT_FIELDS`
    each, for the caller to vouch for. ``under``: the class every disc is known to lie on
    (1: a marker on its robot's body), so that the ring of points that would tell is not
    looked at; -1: look."""
    norm2 = squared_norms(rgb)
    out = np.empty((len(seeds), len(FIT_FIELDS)))
    for i in range(len(seeds)):
        x, y, r, c = seeds[i, 0], seeds[i, 1], seeds[i, 2], int(seeds[i, 3])
        out[i] = _whole_disc(
            frame, coef, rgb, norm2, c, x, y, r, resid_max, ring_body, surfaces, under
        )
    return out


#: the fixed point of :func:`_row`'s sums: coverage in 1/65536ths, colour in 1/256ths of a
#: grey level
_COVER_ONE, _COLOUR_ONE = 65536.0, 256.0


@njit(cache=True, nogil=True)
def _row(row, x0, x1, cx, gain, slope, under, axis, use, resid_max):  # pragma: no cover
    """Coverage sums over pixels ``x0..x1`` of one row: ``sum a, sum a dx, sum a dx^2``,
    the pixels that are a mix of this colour and ``under``, the core pixels (``a > 1/2``)
    and their colour sums (under even light). Only the channels ``use`` (1 or 0) count: a
    channel the camera saturates is not linear in the coverage. The gain is ``gain + slope
    (x + 1/2 - cx)`` and its inverse its second-order expansion about ``cx`` (the gain
    varies by a few percent across a disc).

    Each pixel is worked in single precision, branch-free, and summed in fixed point
    (:data:`_COVER_ONE`, :data:`_COLOUR_ONE`): integer sums are exact in any order, so
    LLVM vectorizes the loop (2.6x) and every build of the kernel gives the same sums.
    (Float sums in an order of LLVM's choosing, with ``fastmath``, were apart in the 8th
    digit between a kernel compiled afresh and one loaded from numba's cache: enough to
    change a match, which ``tests/test_slow.py`` plays cold and warm.)"""
    one, zero, half = np.float32(1.0), np.float32(0.0), np.float32(0.5)
    inv0, e = np.float32(1.0 / gain), np.float32(slope / gain)
    c0 = np.float32(x0 + 0.5 - cx)  # dx of the first pixel
    ur, ug, ub = np.float32(under[0]), np.float32(under[1]), np.float32(under[2])
    wr, wg, wb = np.float32(use[0]), np.float32(use[1]), np.float32(use[2])
    ar, ag, ab = np.float32(axis[0]) * wr, np.float32(axis[1]) * wg, np.float32(axis[2]) * wb
    iaa = one / (ar * ar + ag * ag + ab * ab)
    rm = np.float32(resid_max * resid_max)
    # (the coverage bounded, so that its fixed point fits: no real pixel comes near)
    cover, colour, bound = np.float32(_COVER_ONE), np.float32(_COLOUR_ONE), np.float32(1e4)
    s0 = s1 = s2 = seen = core = mr = mg = mb = np.int64(0)
    for i in range(x1 - x0):
        dx = np.float32(i) + c0
        t = e * dx
        inv = inv0 * (one - t + t * t)
        er = np.float32(row[x0 + i, 0]) * inv
        eg = np.float32(row[x0 + i, 1]) * inv
        eb = np.float32(row[x0 + i, 2]) * inv
        qr, qg, qb = er - ur, eg - ug, eb - ub
        # the unmixed coverage, unclipped: camera noise then averages out of the moments
        # (clipped to [0, 1] it would bias the area low and the second moment high)
        a = (qr * ar + qg * ag + qb * ab) * iaa
        b = min(max(a, zero), one)
        tr, tg, tb = (qr - b * ar) * wr, (qg - b * ag) * wg, (qb - b * ab) * wb
        # a pixel of another object's colour (far from the segment under-colour) is no
        # evidence of this disc
        mine = tr * tr + tg * tg + tb * tb < rm
        q = np.int64(math.floor(min(max(a, -bound), bound) * cover + half)) if mine else 0
        s0 += q
        s1 += q * i
        s2 += q * (i * i)
        seen += 1 if mine else 0
        k = 1 if (a > half) & mine else 0
        core += k
        mr += k * np.int64(er * colour + half)
        mg += k * np.int64(eg * colour + half)
        mb += k * np.int64(eb * colour + half)
    # back to px: dx = i + c0
    c = float(c0)
    a0, a1, a2 = s0 / _COVER_ONE, s1 / _COVER_ONE, s2 / _COVER_ONE
    return (
        a0, a1 + c * a0, a2 + 2.0 * c * a1 + c * c * a0, float(seen), float(core),
        mr / _COLOUR_ONE, mg / _COLOUR_ONE, mb / _COLOUR_ONE,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _whole_disc(
    frame, coef, rgb, norm2, c, cx, cy, r0, resid_max, ring_body, surfaces, under_known
):  # pragma: no cover - compiled
    """One disc of class ``c`` seeded at ``(cx, cy, r0)``: what lies under it (a marker sits
    on a robot's grey body, an obstacle on the background: a ring of points just outside
    tells), then the coverage moments, coarse (every third row, a wide support, in the
    fitted light) and fine (every pixel within 1.5 px of the rim, in the disc's own light,
    :func:`_own_light`), the fine ones again where that light leaves too much of the disc
    unexplained. Returns a row of :data:`FIT_FIELDS`."""
    h, w = frame.shape[0], frame.shape[1]
    res = np.full(len(FIT_FIELDS), np.nan)
    body = plate = ground = dark = 0
    for i in range(_RING_POINTS if under_known < 0 else 0):
        px, py = cx + (r0 + 6.0) * _RING_COS[i], cy + (r0 + 6.0) * _RING_SIN[i]
        x, y = int(math.floor(px)), int(math.floor(py))
        if 0 <= x < w and 0 <= y < h:
            g = max(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)
            q = nearest(frame[y, x, 0] / g, frame[y, x, 1] / g, frame[y, x, 2] / g, rgb, norm2)
            body += q == 1
            plate += q == surfaces[0]
            ground += q == 0
            dark += q == surfaces[1]
    if under_known < 0:
        marker, u = what_is_under(body, plate, ground, dark, ring_body, surfaces, c)
    else:
        marker, u = under_known != 0, under_known
    under, axis = rgb[u], rgb[c] - rgb[u]
    # the channels the camera does not saturate anywhere on the disc, at either end of
    # the mix (an orange marker's red, the background's green under bright light)
    top = coef[0] + coef[1] * cx + coef[2] * cy + (abs(coef[1]) + abs(coef[2])) * (r0 + 6.0)
    use = np.zeros(3)
    weight = 0.0
    for k in range(3):
        if top * max(rgb[c, k], rgb[u, k]) < _SATURATED:
            use[k] = 1.0
            weight += axis[k] * axis[k]
    if weight < 40.0**2:  # too little contrast left to unmix
        return res
    # coarse: every third row, a wide support, to centre the fine pass
    m = _moments(frame, coef, cx, cy, r0 + 6.0, 3, under, axis, use, resid_max)
    if m[_M_AREA] <= 0:
        return res
    cx, cy, r0 = m[_M_X], m[_M_Y], math.sqrt(m[_M_AREA] / math.pi)
    # fine: every row, 1.5 px beyond the rim, in the disc's own light (the course's
    # background is shaded, its discs are not: in the light fitted to the background, 3-5 %
    # off at a disc, a whole disc read 0.24 px small), told by every third row of its
    # deep inside
    scale = _own_light(frame, coef, cx, cy, r0 - _DEEP, rgb[c], use, 3)
    light = coef * scale if abs(scale - 1.0) > _RELIGHT_MIN else coef
    m = _moments(frame, light, cx, cy, r0 + _FINE_MARGIN, 1, under, axis, use, resid_max)
    if m[_M_AREA] <= 0:
        return res
    if not m[_M_CUT] and m[_M_SUPPORT] - m[_M_SEEN] > WHOLE_HIDDEN * m[_M_SUPPORT]:
        # too much unexplained: the own light again, from every row of the deep inside
        # (measured in that light, the disc may be whole)
        scale = _own_light(frame, light, cx, cy, r0 - _DEEP, rgb[c], use, 1)
        if abs(scale - 1.0) > _RELIGHT_MIN:
            relit = _moments(
                frame, light * scale, cx, cy, r0 + _FINE_MARGIN, 1, under, axis, use, resid_max
            )  # fmt: skip
            hidden = relit[_M_SUPPORT] - relit[_M_SEEN]
            if relit[_M_AREA] > 0 and hidden <= WHOLE_HIDDEN * relit[_M_SUPPORT]:
                m = relit
    s0, support, core = m[_M_AREA], m[_M_SUPPORT], max(m[_M_CORE], 1.0)
    res[FIT_X], res[FIT_Y], res[FIT_AREA] = m[_M_X], m[_M_Y], s0
    res[FIT_ROUND] = 2.0 * math.pi * m[_M_SECOND] / (s0 * s0)
    res[FIT_HIDDEN], res[FIT_SUPPORT] = support - m[_M_SEEN], support
    res[FIT_MARKER], res[FIT_CUT] = marker, m[_M_CUT]
    res[FIT_RED], res[FIT_GREEN] = m[_M_COLOUR] / core, m[_M_COLOUR + 1] / core
    res[FIT_BLUE] = m[_M_COLOUR + 2] / core
    return res


#: fields of :func:`_moments`' result
_M_AREA, _M_SECOND, _M_SUPPORT, _M_SEEN, _M_CORE, _M_COLOUR = 0, 1, 2, 3, 4, 5
_M_CUT, _M_X, _M_Y = 8, 9, 10


@njit(cache=True, nogil=True)
def _moments(frame, coef, cx, cy, rs, stride, under, axis, use, resid_max):  # pragma: no cover
    """The coverage moments over the disc of radius ``rs`` round ``(cx, cy)``, every
    ``stride``-th row (:func:`_row` a row): ``area, second moment about the centroid,
    support, seen, core, core red, green, blue, cut, centroid x, y`` (the ``_M_*`` fields;
    area, second moment, support and seen scaled by ``stride``)."""
    h, w = frame.shape[0], frame.shape[1]
    s0 = sx = sy = s2 = seen = core = mr = mg = mb = 0.0
    support = 0
    y0, y1 = int(math.floor(cy - rs)), int(math.ceil(cy + rs))
    cut = y0 < 0 or y1 >= h or cx - rs < 0 or cx + rs >= w
    for y in range(max(y0, 0), min(y1 + 1, h), stride):
        dy = y + 0.5 - cy
        half2 = rs * rs - dy * dy
        if half2 <= 0:
            continue
        half = math.sqrt(half2)
        x0 = max(int(math.ceil(cx - half - 0.5)), 0)
        x1 = min(int(math.floor(cx + half - 0.5)) + 1, w)
        if x1 <= x0:
            continue
        gain = max(coef[0] + coef[1] * cx + coef[2] * (y + 0.5), 0.05)
        r = _row(frame[y], x0, x1, cx, gain, coef[1], under, axis, use, resid_max)
        s0 += r[0]
        sx += r[1]
        sy += r[0] * dy
        s2 += r[2] + r[0] * dy * dy
        seen += r[3]
        core += r[4]
        mr += r[5]
        mg += r[6]
        mb += r[7]
        support += x1 - x0
    out = np.zeros(11)
    out[_M_CUT] = cut
    if s0 <= 0:
        return out
    mx, my = sx / s0, sy / s0
    s2 -= s0 * (mx * mx + my * my)  # about the centroid
    out[_M_AREA], out[_M_SECOND] = s0 * stride, s2 * stride
    out[_M_SUPPORT], out[_M_SEEN], out[_M_CORE] = support * stride, seen * stride, core
    out[_M_COLOUR], out[_M_COLOUR + 1], out[_M_COLOUR + 2] = mr, mg, mb
    out[_M_X], out[_M_Y] = cx + mx, cy + my
    return out


#: px inside the rim: a disc's deep inside, whose colour tells its own light
_DEEP = 2.5
#: its own light differs from the fitted one by more than this share: measure it again
_RELIGHT_MIN = 0.005
#: grey levels: a deep pixel this far from the disc's colour is something else (an occluder)
_OWN_COLOUR = 60.0


@njit(cache=True, nogil=True)
def _own_light(frame, coef, cx, cy, rd, colour, use, stride):  # pragma: no cover - compiled
    """How much brighter the disc's deep inside (within ``rd`` of ``(cx, cy)``) is, under
    the fitted light ``coef``, than its palette ``colour``: the least-squares scale over
    the channels ``use`` of the pixels near that colour (1 when there are too few), from
    every ``stride``-th row."""
    h, w = frame.shape[0], frame.shape[1]
    num = 0.0
    n = 0
    y0, y1 = max(int(math.floor(cy - rd)), 0), min(int(math.ceil(cy + rd)) + 1, h)
    for y in range(y0, y1, stride):
        dy = y + 0.5 - cy
        for x in range(max(int(math.floor(cx - rd)), 0), min(int(math.ceil(cx + rd)) + 1, w)):
            dx = x + 0.5 - cx
            if dx * dx + dy * dy >= rd * rd:
                continue
            g = max(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)
            er, eg, eb = frame[y, x, 0] / g, frame[y, x, 1] / g, frame[y, x, 2] / g
            gap = (er - colour[0]) ** 2 + (eg - colour[1]) ** 2 + (eb - colour[2]) ** 2
            if gap >= _OWN_COLOUR * _OWN_COLOUR:
                continue
            num += use[0] * er * colour[0] + use[1] * eg * colour[1] + use[2] * eb * colour[2]
            n += 1
    den = n * (use[0] * colour[0] ** 2 + use[1] * colour[1] ** 2 + use[2] * colour[2] ** 2)
    return num / den if n * stride >= 20 and den > 0 else 1.0
