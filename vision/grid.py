"""The detection grid: where the objects are, from one point sample per ``step`` x ``step``
cell of the frame.

A sample is a candidate if it is strongly coloured or dark relative to the fitted
illumination (so the grey bodies, the background and the lighting gradient are not), and
each candidate gets its nearest palette colour. After a 3x3 opening (which removes the thin
laser beam) and connected-component labelling, every region's samples of each colour seed
a disc fit at full resolution: their count gives its area, their mean its centre.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def nearest(r, g, b, rgb, norm2):  # pragma: no cover - compiled
    """Index of the palette colour nearest ``(r, g, b)``: argmin |c|^2 - 2 p.c."""
    best, arg = math.inf, 0
    for k in range(rgb.shape[0]):
        s = norm2[k] - 2.0 * (r * rgb[k, 0] + g * rgb[k, 1] + b * rgb[k, 2])
        if s < best:
            best, arg = s, k
    return arg


@njit(cache=True, nogil=True)
def squared_norms(rgb):  # pragma: no cover - compiled
    """``|c|^2`` of each palette colour (row of ``rgb``), for :func:`nearest`."""
    out = np.zeros(rgb.shape[0])
    for k in range(rgb.shape[0]):
        out[k] = rgb[k, 0] ** 2 + rgb[k, 1] ** 2 + rgb[k, 2] ** 2
    return out


@njit(cache=True, nogil=True)
def _sample(frame, step, coef, chroma_min, dark_max):  # pragma: no cover - compiled
    h, w = frame.shape[0], frame.shape[1]
    gh, gw = h // step, w // step
    half = step // 2
    mask = np.zeros((gh, gw), np.uint8)
    for i in range(gh):
        y = i * step + half
        g0 = coef[0] + coef[2] * (y + 0.5)
        for j in range(gw):
            x = j * step + half
            r, g, b = np.int32(frame[y, x, 0]), np.int32(frame[y, x, 1]), np.int32(frame[y, x, 2])
            gain = max(g0 + coef[1] * (x + 0.5), 0.05)
            hi, lo = max(max(r, g), b), min(min(r, g), b)
            mask[i, j] = (hi - lo > chroma_min * gain) | (hi < dark_max * gain)
    return mask


@njit(cache=True, nogil=True)
def _label(mask):  # pragma: no cover - compiled
    """8-connected components of ``mask`` by runs and union-find: labels (0 is
    background; regions numbered in raster order of their first cell) and OpenCV's stats
    (x, y, width, height, area)."""
    gh, gw = mask.shape
    labels = np.zeros((gh, gw), np.int32)
    most = gh * ((gw + 1) // 2) + 1
    row, first, last = np.empty(most, np.int32), np.empty(most, np.int32), np.empty(most, np.int32)
    parent = np.empty(most + 1, np.int32)
    n = 0
    for i in range(gh):
        j = 0
        while j < gw:
            if mask[i, j] == 0:
                j += 1
                continue
            start = j
            while j < gw and mask[i, j]:
                j += 1
            n += 1
            row[n], first[n], last[n], parent[n] = i, start, j, n
            if i > 0:  # merge with every run of the row above touching [start - 1, j]
                for jj in range(max(start - 1, 0), min(j + 1, gw)):
                    other = labels[i - 1, jj]
                    if other:
                        a, b = _find(parent, n), _find(parent, other)
                        if a != b:
                            parent[max(a, b)] = min(a, b)
            labels[i, start:j] = n
    final, count = numbered(parent, 1, n + 1)
    stats = np.zeros((count, 5), np.int32)
    stats[:, 0], stats[:, 1] = gw, gh
    stats[:, 2], stats[:, 3] = -1, -1  # the right and bottom edges, for now
    for k in range(1, n + 1):
        f = final[k]
        labels[row[k], first[k] : last[k]] = f
        stats[f, 0] = min(stats[f, 0], first[k])
        stats[f, 1] = min(stats[f, 1], row[k])
        stats[f, 2] = max(stats[f, 2], last[k] - 1)
        stats[f, 3] = max(stats[f, 3], row[k])
        stats[f, 4] += last[k] - first[k]
    stats[0, 0], stats[0, 1], stats[0, 2], stats[0, 3], stats[0, 4] = 0, 0, gw, gh, gh * gw
    for k in range(1, count):  # as OpenCV's: widths and heights; the background's row
        stats[k, 2] = stats[k, 2] - stats[k, 0] + 1
        stats[k, 3] = stats[k, 3] - stats[k, 1] + 1
        stats[0, 4] -= stats[k, 4]
    return count, labels, stats


@njit(cache=True, nogil=True)
def numbered(parent, lo, hi):  # pragma: no cover - compiled
    """Union-find items ``lo..hi-1`` (each root the smallest of its set) numbered by set,
    1, 2, ... in the order of their roots; and one more than the last number."""
    out = np.zeros(hi, np.int64)
    count = 1
    for k in range(lo, hi):
        root = _find(parent, k)
        if root == k:
            out[k] = count
            count += 1
        else:
            out[k] = out[root]
    return out, count


@njit(cache=True, nogil=True)
def _find(parent, k):  # pragma: no cover - compiled
    while parent[k] != k:
        parent[k] = parent[parent[k]]
        k = parent[k]
    return k


@njit(cache=True, nogil=True)
def _tally(frame, coef, rgb, labels, count, step):  # pragma: no cover - compiled
    """Each labelled cell's palette class (-1: unlabelled); per region and class the
    samples' count, mean position and box (x min, y min, x max, y max)."""
    norm2 = squared_norms(rgb)
    classes = rgb.shape[0]
    half = step // 2
    n = np.zeros((count, classes), np.int64)
    sx = np.zeros((count, classes))
    sy = np.zeros((count, classes))
    box = np.zeros((count, classes, 4))
    box[:, :, 0] = np.inf
    box[:, :, 1] = np.inf
    box[:, :, 2] = -np.inf
    box[:, :, 3] = -np.inf
    cell_class = np.full(labels.shape, -1, np.int64)
    for i in range(labels.shape[0]):
        y = i * step + half
        for j in range(labels.shape[1]):
            k = labels[i, j]
            if k == 0:
                continue
            x = j * step + half
            g = max(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)
            c = nearest(frame[y, x, 0] / g, frame[y, x, 1] / g, frame[y, x, 2] / g, rgb, norm2)
            cell_class[i, j] = c
            px, py = x + 0.5, y + 0.5
            n[k, c] += 1
            sx[k, c] += px
            sy[k, c] += py
            box[k, c, 0] = min(box[k, c, 0], px)
            box[k, c, 1] = min(box[k, c, 1], py)
            box[k, c, 2] = max(box[k, c, 2], px)
            box[k, c, 3] = max(box[k, c, 3], py)
    mean = np.full((count, classes, 2), np.nan)
    for k in range(count):
        for c in range(classes):
            if n[k, c]:
                mean[k, c, 0], mean[k, c, 1] = sx[k, c] / n[k, c], sy[k, c] / n[k, c]
    return n, mean, box, cell_class


_KERNEL = np.ones((3, 3), np.uint8)


class Grid:
    """The detection grid of one frame: ``labels`` ``(H // step, W // step)`` (0: nothing),
    ``stats`` (OpenCV's x, y, w, h, area per region, in cells), each labelled cell's palette
    class ``cell_class`` (-1 elsewhere), and per region and palette class the sample
    ``count``, sample centre ``mean`` (full-resolution px) and ``box``."""

    def __init__(
        self,
        frame: np.ndarray,
        coef: np.ndarray,
        rgb: np.ndarray,
        chroma_min: float,
        dark_max: float,
        step: int = 4,
    ):
        self.step = step
        mask = _sample(frame, step, coef, chroma_min, dark_max)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _KERNEL)
        self.regions, self.labels, self.stats = _label(mask)
        self.count, self.mean, self.box, self.cell_class = _tally(
            frame, coef, rgb, self.labels, self.regions, step
        )
