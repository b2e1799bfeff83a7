"""Circles from anti-aliased coverage maps: exact moments for whole discs, a sub-pixel edge
fit for discs that are occluded, cut by the image edge or merged with a same-coloured
neighbour."""

from __future__ import annotations

import math

import cv2
import numpy as np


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
