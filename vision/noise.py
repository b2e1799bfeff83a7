"""The camera's pixel noise, estimated from the frame itself.

Whether a pixel is "a mix of this disc's colour and what lies under it" is a distance
test, and the distance a pixel may stray by noise alone grows with the camera's noise: a
threshold set for a clean camera calls a sixth of a noisy disc's pixels hidden, and sends
every disc to the slow general path. So :func:`perceive <vision.perceive>` measures the
noise first.

Neighbouring pixels differ by noise alone, except where an object's edge passes between
them (the illumination varies over hundreds of pixels, not one, and the objects are flat):
the median absolute difference of horizontal neighbours is ``0.6745 sqrt(2) sigma`` for
Gaussian noise of standard deviation ``sigma``, whatever share of the pairs straddles an
edge (well under half); the pairs within reach of it then give the standard deviation to
a fraction of a grey level.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: median |N(0, 2 sigma^2)| / sigma: the median absolute difference of two noisy pixels
_MAD_PAIR = 0.6744897501960817 * math.sqrt(2.0)
#: a channel this bright (or this near 0) may be clipped, which hides the noise
_CLIPPED = 250


def noise_level(frame: np.ndarray, step: int = 16) -> float:
    """The camera noise's standard deviation (grey levels, per channel) in ``frame``, an
    RGB ``uint8`` image, from pairs of horizontal neighbours every ``step`` px (pairs with a
    channel near 0 or 255, where the camera clips the noise, left out); 0 when there are
    too few pairs."""
    return float(_noise(frame, step))


@njit(cache=True, nogil=True)
def _noise(frame, step):  # pragma: no cover - compiled
    h, w = frame.shape[0], frame.shape[1]
    # the differences are whole grey levels: a histogram gives the median and the trimmed
    # mean square without sorting
    hist = np.zeros(256, np.int64)
    n = 0
    for y in range(step // 2, h, step):
        for x in range(step // 2, w - 1, step):
            usable = True
            for dx in range(2):
                p = frame[y, x + dx]
                usable &= (
                    max(p[0], p[1], p[2]) < _CLIPPED and min(p[0], p[1], p[2]) > 255 - _CLIPPED
                )
            if not usable:
                continue
            for k in range(3):
                # signed: uint8 arithmetic would wrap (and index out of the histogram)
                hist[abs(np.int64(frame[y, x + 1, k]) - np.int64(frame[y, x, k]))] += 1
                n += 1
    if n < 30:
        return 0.0
    median = (_order(hist, (n - 1) // 2) + _order(hist, n // 2)) / 2.0
    # the median is robust but coarse (whole grey levels); the mean square of the pairs
    # within 3.5 sigma of it is not (the edge pairs are beyond)
    reach = 3.5 * math.sqrt(2.0) * median / _MAD_PAIR + 1.0
    count = total = 0.0
    for d in range(min(int(math.floor(reach)), 255) + 1):
        count += hist[d]
        total += hist[d] * d * d
    return math.sqrt(total / count / 2.0)


@njit(cache=True, nogil=True)
def _order(hist, k):  # pragma: no cover - compiled
    """The ``k``-th smallest value (0-based) of the values a histogram counts."""
    seen = 0
    for v in range(len(hist)):
        seen += hist[v]
        if seen > k:
            return float(v)
    return float(len(hist) - 1)
