"""The scene's illumination, as a smooth gain field fitted to the background.

The camera's lighting varies smoothly across the arena (a gradient, vignetting). Fitting a
plane ``g(x, y) = a + b x + c y`` to the brightness of background samples, relative to the
palette's background, lets every colour comparison be made as if under even light.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from arena_planners.vision.linalg import solve3


def fit_gain(
    frame: np.ndarray,
    background: tuple[int, int, int],
    step: int = 16,
    chroma_max: float = 40.0,
) -> np.ndarray:
    """Plane coefficients ``(a, b, c)`` of the gain in full-resolution pixel coordinates,
    from point samples of ``frame`` every ``step`` px (about a thousand on 640x480).

    Samples: low-chroma pixels (background and grey bodies); bodies are darker than the
    background, so robust passes drop the samples far from the fit.
    """
    return _fit_plane(frame, step, sum(background) / 3.0, chroma_max)


@njit(cache=True, nogil=True)
def _fit_plane(frame, step, background, chroma_max):  # pragma: no cover - compiled
    h, w = frame.shape[0], frame.shape[1]
    half = step // 2
    n_max = ((h - half + step - 1) // step) * ((w - half + step - 1) // step)
    xs = np.empty(n_max)
    ys = np.empty(n_max)
    zs = np.empty(n_max)
    n = 0
    for y in range(half, h, step):
        for x in range(half, w, step):
            r, g, b = int(frame[y, x, 0]), int(frame[y, x, 1]), int(frame[y, x, 2])
            if max(r, g, b) - min(r, g, b) >= chroma_max:
                continue
            z = (r + g + b) / (3.0 * background)
            if z <= 0.4:
                continue
            # coordinates in thousands of px keep the normal equations well conditioned
            xs[n], ys[n], zs[n] = (x + 0.5) / 1000.0, (y + 0.5) / 1000.0, z
            n += 1
    keep = np.ones(n, dtype=np.bool_)
    coef = np.array([1.0, 0.0, 0.0])
    for _ in range(3):
        # the normal equations of z ~ a + b x + c y over the kept samples
        m = np.zeros((3, 3))
        v = np.zeros(3)
        count = 0
        for i in range(n):
            if keep[i]:
                count += 1
                x, y, z = xs[i], ys[i], zs[i]
                m[0, 1] += x
                m[0, 2] += y
                m[1, 1] += x * x
                m[1, 2] += x * y
                m[2, 2] += y * y
                v[0] += z
                v[1] += x * z
                v[2] += y * z
        if count < 10:
            return np.array([1.0, 0.0, 0.0])
        m[0, 0] = count
        m[1, 0], m[2, 0], m[2, 1] = m[0, 1], m[0, 2], m[1, 2]
        coef, regular = solve3(m, v)
        if not regular:
            return np.array([v[0] / count, 0.0, 0.0])
        for i in range(n):
            model = coef[0] + coef[1] * xs[i] + coef[2] * ys[i]
            if keep[i] and abs(zs[i] / model - 1.0) >= 0.1:
                keep[i] = False
    return np.array([coef[0], coef[1] / 1000.0, coef[2] / 1000.0])
