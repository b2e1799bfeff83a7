"""Circles from anti-aliased coverage maps: exact moments for whole discs, a sub-pixel edge
fit for discs that are occluded, cut by the image edge or merged with a same-coloured
neighbour.

A pixel a disc of colour ``c`` partly covers, over a surface of colour ``u``, is the mix
``u + alpha (c - u)``: ``alpha``, its coverage, is the pixel's projection on the axis
``c - u`` (linear unmixing). Anti-aliasing makes coverage exact, so a whole disc's area,
centre and second moment come from the coverage map's moments, to a small fraction of a
pixel. :func:`whole_discs` does that for every region of the detection grid in one compiled
pass; what it cannot vouch for (a disc occluded, cut by the image edge, merged with a
neighbour) goes to :func:`seeds` and :func:`fit_edges`.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numba import njit

from vision.grid import nearest


def moments(alpha: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    """``(cx, cy, area, roundness)`` of a coverage map; ``roundness`` is 1 for a whole disc
    (its second moment is ``area^2 / 2 pi``), more for elongated or merged shapes."""
    area = float(alpha.sum())
    if area <= 0:
        return math.nan, math.nan, 0.0, math.inf
    cx = float((alpha * xs).sum() / area)
    cy = float((alpha * ys).sum() / area)
    second = float((alpha * ((xs - cx) ** 2 + (ys - cy) ** 2)).sum())
    return cx, cy, area, 2 * math.pi * second / (area * area)


def seeds(mask: np.ndarray, min_radius: float) -> list[tuple[float, float, float]]:
    """Initial circles ``(x, y, r)`` (ROI pixel coordinates) at the distance transform's
    peaks: one per disc of a merged chain, greedily, strongest first."""
    dist = cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5)
    peak = (dist >= cv2.dilate(dist, np.ones((5, 5), np.uint8))) & (dist >= min_radius)
    ys, xs = np.nonzero(peak)
    order = np.argsort(-dist[ys, xs])
    chosen: list[tuple[float, float, float]] = []
    for i in order:
        x, y, r = float(xs[i]) + 0.5, float(ys[i]) + 0.5, float(dist[ys[i], xs[i]])
        if all(math.hypot(x - cx, y - cy) > 0.7 * max(r, cr) for cx, cy, cr in chosen):
            chosen.append((x, y, r))
    return chosen


def fit_edges(
    alpha: np.ndarray,
    valid: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    circles: list[tuple[float, float, float]],
    bands: tuple[float, ...] = (6.0, 4.0, 2.5, 1.5, 1.5, 1.5),
) -> list[tuple[float, float, float]]:
    """Refine ``circles`` on their visible edges.

    A pixel of partial coverage ``alpha`` straddles the edge, which lies ``alpha - 1/2`` px
    beyond its centre along the radius; those sub-pixel edge points, each given to the
    circle whose rim is nearest, are fitted by least squares (Kasa's algebraic fit), in
    passes that take edge points ever nearer the current rim (``bands``, px): wide at first,
    since a seed from a partly hidden disc can be several px off.
    Pixels that are not ``valid`` (covered by another object, outside the image) say
    nothing about the edge and are left out.
    """
    # partial pixels on the boundary of the half-covered mask (noise makes interior and
    # exterior pixels look partial too; they are not edge evidence)
    half = (alpha > 0.5).astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    band_mask = cv2.dilate(half, kernel).astype(bool) & ~cv2.erode(half, kernel).astype(bool)
    edge = valid & band_mask & (alpha > 0.02) & (alpha < 0.98)
    ex, ey, ea = xs[edge], ys[edge], alpha[edge]
    out = list(circles)
    for band in bands:
        if not out or len(ex) < 8:
            break
        rim = np.stack([np.abs(np.hypot(ex - cx, ey - cy) - r) for cx, cy, r in out])
        owner = np.argmin(rim, axis=0)
        new = []
        for k, (cx, cy, r) in enumerate(out):
            mine = (owner == k) & (rim[k] < band)
            if mine.sum() < 8:
                new.append((cx, cy, r))
                continue
            px, py, pa = ex[mine], ey[mine], ea[mine]
            d = np.maximum(np.hypot(px - cx, py - cy), 1e-9)
            shift = pa - 0.5
            qx, qy = px + shift * (px - cx) / d, py + shift * (py - cy) / d
            a = np.column_stack([qx, qy, np.ones_like(qx)])
            b = -(qx * qx + qy * qy)
            (dd, ee, ff), *_ = np.linalg.lstsq(a, b, rcond=None)
            ncx, ncy = -dd / 2, -ee / 2
            rr = ncx * ncx + ncy * ncy - ff
            new.append((float(ncx), float(ncy), float(math.sqrt(rr))) if rr > 0 else (cx, cy, r))
        out = _merge_close(new)
    return out


def _merge_close(circles: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """Two seeds on one partly hidden disc fit two circles near its centre: merge circles
    closer than ~their radius (neighbours in a chain sit ~1.5 radii apart)."""
    out: list[tuple[float, float, float]] = []
    for c in sorted(circles, key=lambda c: -c[2]):
        near = [
            k
            for k, o in enumerate(out)
            if math.hypot(c[0] - o[0], c[1] - o[1]) < 0.8 * max(c[2], o[2])
        ]
        if near:
            o = out[near[0]]
            out[near[0]] = ((o[0] + c[0]) / 2, (o[1] + c[1]) / 2, max(o[2], c[2]))
        else:
            out.append(c)
    return out


# --- whole discs, compiled ----------------------------------------------------------------

#: columns of :func:`whole_discs`' result
DISC_FIELDS = ("region", "colour", "x", "y", "r", "marker", "red", "green", "blue")
_RING_POINTS = 64
_SATURATED = 250.0  # grey levels: above this a channel may be clipped at 255


@njit(cache=True, nogil=True)
def whole_discs(
    frame, coef, rgb, count, mean, box, step, min_radius, ring_body, resid_max
):  # pragma: no cover - compiled
    """Fit a whole disc to every region's samples of each object colour (classes >= 2).

    ``count``, ``mean``, ``box`` are the detection grid's per-region, per-class tallies.
    Returns ``(discs, fallback)``: one row per disc (:data:`DISC_FIELDS`) of the regions
    that passed, and per region whether it needs the general path: a disc there is cut
    by the image edge, partly hidden (more than 1 % of its support is neither its colour
    nor what lies under it), not round (second moment 3 % over a disc's), or inconsistent
    with its samples.
    """
    norm2 = np.zeros(rgb.shape[0])
    for k in range(rgb.shape[0]):
        norm2[k] = rgb[k, 0] ** 2 + rgb[k, 1] ** 2 + rgb[k, 2] ** 2
    regions, classes = count.shape
    out = np.zeros((regions * classes, len(DISC_FIELDS)))
    fallback = np.zeros(regions, np.bool_)
    m = 0
    for k in range(1, regions):
        first = m
        for c in range(2, classes):
            n = count[k, c]
            if n * step * step < math.pi * min_radius**2:
                continue  # too few samples for a disc of the smallest size
            row = _whole_disc(
                frame, coef, rgb, norm2, c, mean[k, c, 0], mean[k, c, 1],
                math.sqrt(n * step * step / math.pi), resid_max, ring_body,
            )  # fmt: skip
            x, y, area, roundness, hidden, support, marker, cut = row[:8]
            r = math.sqrt(max(area, 0.0) / math.pi)
            ok = (
                cut == 0
                and hidden <= 0.01 * support
                and roundness < 1.03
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
            out[m, 5], out[m, 6], out[m, 7], out[m, 8] = marker, row[8], row[9], row[10]
            m += 1
        if fallback[k]:
            m = first
    return out[:m], fallback


@njit(cache=True, nogil=True, fastmath=True)
def _row(row, x0, x1, cx, gain, slope, under, axis, use, resid_max):  # pragma: no cover
    """Coverage sums over pixels ``x0..x1`` of one row: ``sum a, sum a dx, sum a dx^2``,
    the pixels that are a mix of this colour and ``under``, the core pixels (``a > 1/2``)
    and their colour sums (under even light). Only the channels ``use`` (1 or 0) count: a
    channel the camera saturates is not linear in the coverage. The gain is ``gain + slope
    (x + 1/2 - cx)`` and its inverse its second-order expansion about ``cx`` (the gain
    varies by a few percent across a disc). Single precision and branch-free, so that it
    vectorizes."""
    one, zero, half = np.float32(1.0), np.float32(0.0), np.float32(0.5)
    inv0, e, c = np.float32(1.0 / gain), np.float32(slope / gain), np.float32(cx)
    ur, ug, ub = np.float32(under[0]), np.float32(under[1]), np.float32(under[2])
    wr, wg, wb = np.float32(use[0]), np.float32(use[1]), np.float32(use[2])
    ar, ag, ab = np.float32(axis[0]) * wr, np.float32(axis[1]) * wg, np.float32(axis[2]) * wb
    iaa = one / (ar * ar + ag * ag + ab * ab)
    rm = np.float32(resid_max * resid_max)
    s0 = sx = s2 = seen = core = mr = mg = mb = zero
    for x in range(x0, x1):
        dx = np.float32(x) + half - c
        t = e * dx
        inv = inv0 * (one - t + t * t)
        er, eg, eb = (
            np.float32(row[x, 0]) * inv,
            np.float32(row[x, 1]) * inv,
            np.float32(row[x, 2]) * inv,
        )
        qr, qg, qb = er - ur, eg - ug, eb - ub
        # the unmixed coverage, unclipped: camera noise then averages out of the moments
        # (clipped to [0, 1] it would bias the area low and the second moment high)
        a = (qr * ar + qg * ag + qb * ab) * iaa
        b = min(max(a, zero), one)
        tr, tg, tb = (qr - b * ar) * wr, (qg - b * ag) * wg, (qb - b * ab) * wb
        # a pixel of another object's colour (far from the segment under-colour) is no
        # evidence of this disc
        mine = one if tr * tr + tg * tg + tb * tb < rm else zero
        a *= mine
        s0 += a
        sx += a * dx
        s2 += a * dx * dx
        seen += mine
        k = one if a > half else zero
        core += k
        mr += k * er
        mg += k * eg
        mb += k * eb
    return s0, sx, s2, seen, core, mr, mg, mb


@njit(cache=True, nogil=True, fastmath=True)
def _whole_disc(
    frame, coef, rgb, norm2, c, cx, cy, r0, resid_max, ring_body
):  # pragma: no cover - compiled
    """One disc of class ``c`` seeded at ``(cx, cy, r0)``: what lies under it (a marker sits
    on a robot's grey body, an obstacle on the background: a ring of points just outside
    tells), then the coverage moments, coarse (every other pixel, a wide support) and fine
    (every pixel within 2.5 px of the rim). Returns ``x, y, area, roundness, hidden,
    support, marker, cut, mean r, g, b``."""
    h, w = frame.shape[0], frame.shape[1]
    res = np.full(11, np.nan)
    body = ground = 0
    for i in range(_RING_POINTS):
        a = 2.0 * math.pi * i / _RING_POINTS
        px, py = cx + (r0 + 6.0) * math.cos(a), cy + (r0 + 6.0) * math.sin(a)
        x, y = int(math.floor(px)), int(math.floor(py))
        if 0 <= x < w and 0 <= y < h:
            g = max(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)
            q = nearest(frame[y, x, 0] / g, frame[y, x, 1] / g, frame[y, x, 2] / g, rgb, norm2)
            body += q == 1
            ground += q == 0
    marker = body > ring_body * max(body + ground, 1)
    u = 1 if marker else 0
    cut = False
    s0 = s2 = seen = core = mr = mg = mb = 0.0
    support = 0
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
    for fine in range(2):
        # coarse: every third row, a wide support; fine: every row, 2.5 px beyond the rim
        stride, rs = (1, r0 + 2.5) if fine else (3, r0 + 6.0)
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
        if s0 <= 0:
            return res
        mx, my = sx / s0, sy / s0
        s2 -= s0 * (mx * mx + my * my)  # about the centroid
        cx, cy = cx + mx, cy + my
        s0, s2, seen, support = s0 * stride, s2 * stride, seen * stride, support * stride
        r0 = math.sqrt(s0 / math.pi)
    core = max(core, 1.0)
    res[0], res[1], res[2], res[3] = cx, cy, s0, 2.0 * math.pi * s2 / (s0 * s0)
    res[4], res[5], res[6], res[7] = support - seen, support, marker, cut
    res[8], res[9], res[10] = mr / core, mg / core, mb / core
    return res
