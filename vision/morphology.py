"""Binary morphology and the chamfer distance transform, compiled, for small windows.

The general path (:mod:`vision.occluded`) dilates, erodes and measures one blob's window
after another; each window is a few thousand pixels, so OpenCV's per-call overhead, not
its arithmetic, was most of their cost. These kernels compute exactly what the OpenCV
calls they stand for compute (twins in :mod:`vision.reference`, compared in the tests):

- :func:`dilate` and :func:`erode` with a square, as ``cv2.dilate`` / ``cv2.erode`` with
  ``np.ones((k, k))`` and the default border (pixels outside the window are ignored);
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
    return _square(mask, k, True)


@njit(cache=True, nogil=True)
def erode(mask, k):  # pragma: no cover - compiled
    """``mask`` (0/1 ``uint8``) eroded by a ``k`` x ``k`` square (``k`` odd)."""
    return _square(mask, k, False)


@njit(cache=True, nogil=True)
def _square(mask, k, grow):  # pragma: no cover - compiled
    """The square's max (``grow``) or min over the pixels inside the window: along rows,
    then along columns (a square is the product of two segments), each segment's count of
    set pixels from running sums (set anywhere: max 1; set everywhere inside: min 1)."""
    h, w = mask.shape
    r = k // 2
    runs = np.zeros((h + 1, w + 1), np.int32)
    for y in range(h):
        for x in range(w):
            runs[y, x + 1] = runs[y, x] + (mask[y, x] != 0)
    rows = np.empty((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            lo, hi = max(x - r, 0), min(x + r + 1, w)
            n = runs[y, hi] - runs[y, lo]
            rows[y, x] = (n > 0) if grow else (n == hi - lo)
    runs[0, :w] = 0
    for y in range(h):
        for x in range(w):
            runs[y + 1, x] = runs[y, x] + rows[y, x]
    out = np.empty((h, w), np.uint8)
    for y in range(h):
        lo, hi = max(y - r, 0), min(y + r + 1, h)
        full = hi - lo
        for x in range(w):
            n = runs[hi, x] - runs[lo, x]
            out[y, x] = (n > 0) if grow else (n == full)
    return out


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
