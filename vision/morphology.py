"""Binary morphology and the chamfer distance transform, compiled, for small windows.

The general path (:mod:`vision.occluded`) dilates, erodes and measures one blob's window
after another; each window is a few thousand pixels, so OpenCV's per-call overhead, not
its arithmetic, was most of their cost. These kernels compute exactly what the OpenCV
calls they stand for compute (twins in :mod:`vision.reference`, compared in the tests):

- :func:`dilate` and :func:`erode` with a square, as ``cv2.dilate`` / ``cv2.erode`` with
  ``np.ones((k, k))`` and the default border (pixels outside the window are ignored);
  :func:`close3` and :func:`open_disc5`, as ``cv2.morphologyEx`` closing with a 3x3 square
  and opening with ``cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))``;
- :func:`dilate_max5` of a float image over a 5x5 square, the same;
- :func:`distance` as ``cv2.distanceTransform(mask, cv2.DIST_L2, 5)``: Borgefors' 5x5
  chamfer (steps 1, 1.4 and 2.1969 px straight, diagonally and as a knight moves) in single
  precision, a forward and a backward pass, the window's outside infinitely far.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: the chamfer's straight, diagonal and knight's-move steps (px), in single precision
_STEP, _DIAG, _KNIGHT = 1.0, 1.4, 2.1969
_FAR = np.finfo(np.float32).max  # no unset pixel: a step beyond it rounds back to it


@njit(cache=True, nogil=True)
def dilate(mask, k):  # pragma: no cover - compiled
    """``mask`` (0/1 ``uint8``) dilated by a ``k`` x ``k`` square (``k`` odd)."""
    return _rect(mask, k, k, True)


@njit(cache=True, nogil=True)
def erode(mask, k):  # pragma: no cover - compiled
    """``mask`` (0/1 ``uint8``) eroded by a ``k`` x ``k`` square (``k`` odd)."""
    return _rect(mask, k, k, False)


@njit(cache=True, nogil=True)
def open_disc5(mask):  # pragma: no cover - compiled
    """``mask`` opened by OpenCV's 5x5 ellipse (a 5 x 3 bar and a 1 x 5 bar crossed):
    eroded by both bars (by their union: where both erosions hold), then dilated by them."""
    eroded = _rect(mask, 3, 5, False) & _rect(mask, 5, 1, False)
    return _rect(eroded, 3, 5, True) | _rect(eroded, 5, 1, True)


@njit(cache=True, nogil=True)
def close3(mask):  # pragma: no cover - compiled
    """``mask`` closed by a 3x3 square: dilated, then eroded."""
    return _rect(_rect(mask, 3, 3, True), 3, 3, False)


@njit(cache=True, nogil=True)
def _rect(mask, kh, kw, grow):  # pragma: no cover - compiled
    """The ``kh`` x ``kw`` rectangle's max (``grow``) or min over the pixels inside the
    window: along rows, then along columns (a rectangle is the product of two segments),
    each a few passes of whole rows shifted against each other (pairs that would reach
    outside the window are not made, so the outside is ignored)."""
    h, w = mask.shape
    src = np.empty((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            src[y, x] = mask[y, x] != 0
    rows = src.copy()
    for y in range(h):
        _shifted(rows[y], src[y], kw // 2, grow)
    out = rows.copy()
    for y in range(h):
        o = out[y]
        for u in range(max(y - kh // 2, 0), min(y + kh // 2 + 1, h)):
            _combine(o, rows[u], 0, len(o), 0, grow)
    return out


@njit(cache=True, nogil=True, inline="always")
def _shifted(row, src, r, grow):  # pragma: no cover - compiled
    """``row`` combined with ``src`` shifted by 1..``r`` either way."""
    w = len(row)
    for d in range(1, min(r, w - 1) + 1):
        _combine(row, src, 0, w - d, d, grow)
        _combine(row, src, d, w, -d, grow)


@njit(cache=True, nogil=True, inline="always")
def _combine(row, src, lo, hi, shift, grow):  # pragma: no cover - compiled
    """``row[x] |= src[x + shift]`` (``grow``; else ``&=``) for ``lo <= x < hi``."""
    if grow:
        for x in range(lo, hi):
            row[x] |= src[x + shift]
    else:
        for x in range(lo, hi):
            row[x] &= src[x + shift]


@njit(cache=True, nogil=True)
def dilate_max5(img):  # pragma: no cover - compiled
    """The largest value of ``img`` (float32) in each pixel's 5x5 square (inside)."""
    h, w = img.shape
    rows = np.empty((h, w), np.float32)
    for y in range(h):
        for x in range(w):
            v = img[y, x]
            for u in range(max(x - 2, 0), min(x + 3, w)):
                v = max(v, img[y, u])
            rows[y, x] = v
    out = rows.copy()
    for y in range(h):
        for u in range(max(y - 2, 0), min(y + 3, h)):
            for x in range(w):
                out[y, x] = max(out[y, x], rows[u, x])
    return out


@njit(cache=True, nogil=True)
def distance(mask):  # pragma: no cover - compiled
    """Each set pixel's chamfer distance (px, float32) to the nearest unset one (the
    float32 maximum where there is none)."""
    h, w = mask.shape
    far = np.float32(_FAR)
    step, diag, knight = np.float32(_STEP), np.float32(_DIAG), np.float32(_KNIGHT)
    t = np.full((h + 4, w + 4), far, np.float32)  # a 2 px border, infinitely far
    for y in range(h):
        for x in range(w):
            if not mask[y, x]:
                t[y + 2, x + 2] = 0
                continue
            i, j = y + 2, x + 2
            d = min(t[i - 2, j - 1], t[i - 2, j + 1], t[i - 1, j - 2], t[i - 1, j + 2]) + knight
            d = min(d, min(t[i - 1, j - 1], t[i - 1, j + 1]) + diag)
            t[i, j] = min(d, min(t[i - 1, j], t[i, j - 1]) + step)
    for y in range(h - 1, -1, -1):
        for x in range(w - 1, -1, -1):
            i, j = y + 2, x + 2
            d = t[i, j]
            if d > step:
                d = min(d, min(t[i + 2, j + 1], t[i + 2, j - 1], t[i + 1, j + 2]) + knight)
                d = min(d, t[i + 1, j - 2] + knight)
                d = min(d, min(t[i + 1, j + 1], t[i + 1, j - 1]) + diag)
                t[i, j] = min(d, min(t[i + 1, j], t[i, j + 1]) + step)
    return t[2 : h + 2, 2 : w + 2].copy()
