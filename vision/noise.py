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


def noise_level(frame: np.ndarray, step: int = 8) -> float:
    """The camera noise's standard deviation (grey levels, per channel) in ``frame``, an
    RGB ``uint8`` image, from pairs of horizontal neighbours every ``step`` px (pairs with a
    channel near 0 or 255, where the camera clips the noise, left out); 0 when there are
    too few pairs."""
    return float(_noise(frame, step))


@njit(cache=True, nogil=True)
def _noise(frame, step):  # pragma: no cover - compiled
    h, w = frame.shape[0], frame.shape[1]
    diffs = np.empty(3 * ((h + step - 1) // step) * ((w + step - 1) // step))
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
                diffs[n] = abs(float(frame[y, x + 1, k]) - float(frame[y, x, k]))
                n += 1
    if n < 30:
        return 0.0
    d = diffs[:n]
    # the median is robust but coarse (whole grey levels); the mean square of the pairs
    # within 3.5 sigma of it is not (the edge pairs are beyond)
    reach = 3.5 * math.sqrt(2.0) * np.median(d) / _MAD_PAIR + 1.0
    inside = d[d <= reach]
    return math.sqrt(np.mean(inside * inside) / 2.0)
