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
def _sample(frame, step, coef, rgb, norm2, chroma_min, dark_max):  # pragma: no cover
    h, w = frame.shape[0], frame.shape[1]
    gh, gw = h // step, w // step
    half = step // 2
    mask = np.zeros((gh, gw), np.uint8)
    cls = np.zeros((gh, gw), np.int8)
    for i in range(gh):
        y = i * step + half
        for j in range(gw):
            x = j * step + half
            r, g, b = int(frame[y, x, 0]), int(frame[y, x, 1]), int(frame[y, x, 2])
            gain = max(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)
            hi, lo = max(r, g, b), min(r, g, b)
            if hi - lo > chroma_min * gain or hi < dark_max * gain:
                mask[i, j] = 1
                cls[i, j] = nearest(r / gain, g / gain, b / gain, rgb, norm2)
    return mask, cls


@njit(cache=True, nogil=True)
def _tally(labels, cls, count, classes, step):  # pragma: no cover - compiled
    half = step // 2
    n = np.zeros((count, classes), np.int64)
    sx = np.zeros((count, classes))
    sy = np.zeros((count, classes))
    box = np.zeros((count, classes, 4))  # x min, y min, x max, y max of the sample points
    box[:, :, 0] = np.inf
    box[:, :, 1] = np.inf
    box[:, :, 2] = -np.inf
    box[:, :, 3] = -np.inf
    for i in range(labels.shape[0]):
        y = i * step + half + 0.5
        for j in range(labels.shape[1]):
            k = labels[i, j]
            if k == 0:
                continue
            c = cls[i, j]
            x = j * step + half + 0.5
            n[k, c] += 1
            sx[k, c] += x
            sy[k, c] += y
            box[k, c, 0] = min(box[k, c, 0], x)
            box[k, c, 1] = min(box[k, c, 1], y)
            box[k, c, 2] = max(box[k, c, 2], x)
            box[k, c, 3] = max(box[k, c, 3], y)
    return n, sx, sy, box


class Grid:
    """The detection grid of one frame: ``labels`` ``(H // step, W // step)`` (0: nothing),
    ``stats`` (OpenCV's x, y, w, h, area per region, in cells), and per region and palette
    class the sample ``count``, sample centre ``mean`` (full-resolution px) and ``box``."""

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
        norm2 = (rgb**2).sum(axis=1)
        mask, self.cls = _sample(frame, step, coef, rgb, norm2, chroma_min, dark_max)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        self.regions, self.labels, self.stats, _ = cv2.connectedComponentsWithStats(
            mask, connectivity=8
        )
        self.count, sx, sy, self.box = _tally(
            self.labels, self.cls, self.regions, rgb.shape[0], step
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            self.mean = np.stack([sx / self.count, sy / self.count], axis=-1)
