"""Binary morphology and the chamfer distance transform, compiled, for small windows.

The general path (:mod:`vision.occluded`) dilates, erodes and measures one blob's window
after another; each window is a few thousand pixels, so OpenCV's per-call overhead, not
its arithmetic, was most of their cost. These kernels compute exactly what the OpenCV
calls they stand for compute (twins in :mod:`vision.reference`, compared in the tests);
the binary ones on masks packed 64 pixels to a word (:func:`pack`), where a shift moves a
row's 64 pixels at once:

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
    w = mask.shape[1]
    return unpack(rect(pack(mask), w, k // 2, k // 2, True), w)


@njit(cache=True, nogil=True)
def erode(mask, k):  # pragma: no cover - compiled
    """``mask`` (0/1 ``uint8``) eroded by a ``k`` x ``k`` square (``k`` odd)."""
    w = mask.shape[1]
    return unpack(rect(pack(mask), w, k // 2, k // 2, False), w)


@njit(cache=True, nogil=True)
def open_disc5(mask):  # pragma: no cover - compiled
    """``mask`` opened by OpenCV's 5x5 ellipse (a 5 x 3 bar and a 1 x 5 bar crossed)."""
    w = mask.shape[1]
    return unpack(opened_disc5(pack(mask), w), w)


@njit(cache=True, nogil=True)
def close3(mask):  # pragma: no cover - compiled
    """``mask`` closed by a 3x3 square: dilated, then eroded."""
    w = mask.shape[1]
    return unpack(closed3(pack(mask), w), w)


# --- packed masks: 64 pixels a word ----------------------------------------------------------
#
# Bit ``x % 64`` of word ``x // 64`` of a row holds pixel ``x``; the bits past the width are
# 0. A rectangle's max (or min) is a segment's along the rows, then one along the columns;
# along a row a shift moves 64 pixels at once, carrying between words. Pixels outside the
# window are ignored, as OpenCV's default border does: a dilation shifts in 0s, an erosion
# 1s.

_ONE = np.uint64(1)
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


@njit(cache=True, nogil=True)
def pack(mask):  # pragma: no cover - compiled
    """``mask`` (``h`` x ``w``, nonzero: set) as ``h`` x ``ceil(w / 64)`` words."""
    return _packed(mask, 0, False)


@njit(cache=True, nogil=True)
def pack_equal(values, v):  # pragma: no cover - compiled
    """Where ``values`` (2-D) equal ``v``, packed as :func:`pack` packs a mask (no mask
    in between)."""
    return _packed(values, v, True)


@njit(cache=True, nogil=True)
def _packed(values, v, equal):  # pragma: no cover - compiled
    """Bits set where ``values`` equal ``v`` (``equal``) or differ from it."""
    h, w = values.shape
    nw = (w + 63) >> 6
    out = np.zeros((h, nw), np.uint64)
    for y in range(h):
        for j in range(nw):
            word = np.uint64(0)
            x0 = j << 6
            for b in range(min(64, w - x0)):
                word |= np.uint64((values[y, x0 + b] == v) == equal) << np.uint64(b)
            out[y, j] = word
    return out


#: de Bruijn's sequence for 64 bits: the top 6 bits of ``b * _DE_BRUIJN``, for ``b`` a
#: single set bit, are distinct for each of the 64 (a table lookup gives the bit's index)
_DE_BRUIJN = np.uint64(0x03F79D71B4CB0A89)
_DE_BRUIJN_INDEX = np.zeros(64, np.int64)
for _i in range(64):
    _DE_BRUIJN_INDEX[((1 << _i) * 0x03F79D71B4CB0A89 & 0xFFFFFFFFFFFFFFFF) >> 58] = _i


@njit(cache=True, nogil=True)
def lowest_bit(v):  # pragma: no cover - compiled
    """The index of the lowest set bit of the nonzero word ``v``."""
    low = v & (~v + _ONE)
    return _DE_BRUIJN_INDEX[(low * _DE_BRUIJN) >> np.uint64(58)]


@njit(cache=True, nogil=True)
def popcount(v):  # pragma: no cover - compiled
    """How many bits of the word ``v`` are set."""
    n = 0
    while v:
        v &= v - _ONE
        n += 1
    return n


@njit(cache=True, nogil=True)
def unpack(bits, w):  # pragma: no cover - compiled
    """Packed ``bits`` as a 0/1 ``uint8`` mask ``w`` pixels wide."""
    h = bits.shape[0]
    out = np.empty((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            out[y, x] = np.uint8((bits[y, x >> 6] >> np.uint64(x & 63)) & _ONE)
    return out


@njit(cache=True, nogil=True)
def rect(bits, w, rh, rw, grow):  # pragma: no cover - compiled
    """Packed ``bits`` (``w`` pixels wide) dilated (``grow``) or eroded by the rectangle
    ``2 rh + 1`` rows by ``2 rw + 1`` columns (radii under 64)."""
    return _columns(_rows(bits, w, rw, grow), rh, grow)


@njit(cache=True, nogil=True)
def closed3(bits, w):  # pragma: no cover - compiled
    """Packed ``bits`` closed by a 3x3 square."""
    return rect(rect(bits, w, 1, 1, True), w, 1, 1, False)


@njit(cache=True, nogil=True)
def opened_disc5(bits, w):  # pragma: no cover - compiled
    """Packed ``bits`` opened by OpenCV's 5x5 ellipse: eroded by its two bars (where both
    erosions hold), then dilated by them (where either dilation does)."""
    eroded = rect(bits, w, 1, 2, False) & _columns(bits, 2, False)
    return rect(eroded, w, 1, 2, True) | _columns(eroded, 2, True)


@njit(cache=True, nogil=True)
def _rows(bits, w, r, grow):  # pragma: no cover - compiled
    """Each row's max (``grow``) or min over the ``2 r + 1`` pixels round each pixel."""
    h, nw = bits.shape
    if r == 0:
        return bits.copy()
    tail = w - ((nw - 1) << 6)  # pixels in the last word
    last = _ALL if tail == 64 else (_ONE << np.uint64(tail)) - _ONE
    outside = np.uint64(0) if grow else _ALL
    out = np.empty_like(bits)
    for y in range(h):
        for j in range(nw):
            cur, prev, nxt = bits[y, j], outside, outside
            if j > 0:
                prev = bits[y, j - 1]
            if j + 1 < nw:
                nxt = bits[y, j + 1]
                if not grow and j + 2 == nw:
                    nxt |= ~last
            elif not grow:
                cur |= ~last
            acc = cur
            for d in range(1, r + 1):
                ud, back = np.uint64(d), np.uint64(64 - d)
                ahead = (cur >> ud) | (nxt << back)  # pixel x + d
                behind = (cur << ud) | (prev >> back)  # pixel x - d
                if grow:
                    acc |= ahead | behind
                else:
                    acc &= ahead & behind
            out[y, j] = acc & last if j + 1 == nw else acc
    return out


@njit(cache=True, nogil=True)
def _columns(bits, r, grow):  # pragma: no cover - compiled
    """Each column's max (``grow``) or min over the ``2 r + 1`` rows round each row
    (rows outside the window ignored)."""
    h, nw = bits.shape
    out = np.empty_like(bits)
    for y in range(h):
        lo, hi = max(y - r, 0), min(y + r + 1, h)
        for j in range(nw):
            acc = bits[lo, j]
            for u in range(lo + 1, hi):
                if grow:
                    acc |= bits[u, j]
                else:
                    acc &= bits[u, j]
            out[y, j] = acc
    return out


@njit(cache=True, nogil=True)
def dilate_max5(img):  # pragma: no cover - compiled
    """The largest value of ``img`` (float32) in each pixel's 5x5 square (inside): along
    the rows, then the columns, each as whole rows shifted against each other."""
    h, w = img.shape
    rows = img.copy()
    for y in range(h):
        src, row = img[y], rows[y]
        for d in (1, 2):
            for x in range(w - d):
                row[x] = max(row[x], src[x + d])
            for x in range(d, w):
                row[x] = max(row[x], src[x - d])
    out = rows.copy()
    for y in range(h):
        o = out[y]
        for u in range(max(y - 2, 0), min(y + 3, h)):
            r = rows[u]
            for x in range(w):
                o[x] = max(o[x], r[x])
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
