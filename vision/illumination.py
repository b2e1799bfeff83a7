"""The scene's illumination, as a smooth gain field fitted to the background.

The camera's lighting varies smoothly across the arena (a gradient, vignetting). Fitting a
plane ``g(x, y) = a + b x + c y`` to the brightness of background samples, relative to the
palette's background, lets every colour comparison be made as if under even light.
"""

from __future__ import annotations

import numpy as np


def fit_gain(
    small: np.ndarray, scale: float, background: tuple[int, int, int], chroma_max: float = 40.0
) -> np.ndarray:
    """Plane coefficients ``(a, b, c)`` of the gain, from a downscaled frame ``small``
    (``scale`` full-resolution px per small px).

    Samples: low-chroma pixels (background and grey bodies) on a sparse grid; bodies are
    darker than the background, so robust passes drop the samples far from the fit.
    """
    h, w = small.shape[:2]
    step = max(1, min(h, w) // 30)  # about a thousand samples
    sub = small[::step, ::step]
    ny, nx = sub.shape[:2]
    r, g, b = (sub[..., k].astype(np.float32).ravel() for k in range(3))
    chroma = np.maximum(np.maximum(r, g), b) - np.minimum(np.minimum(r, g), b)
    gain = (r + g + b) / (3.0 * float(np.mean(background)))
    cx = np.tile((np.arange(nx, dtype=np.float32) * step + 0.5) * scale / 1000.0, ny)
    cy = np.repeat((np.arange(ny, dtype=np.float32) * step + 0.5) * scale / 1000.0, nx)
    keep = (chroma < chroma_max) & (gain > 0.4)
    coef = (1.0, 0.0, 0.0)
    for _ in range(3):
        n = int(keep.sum())
        if n < 10:
            return np.array([1.0, 0.0, 0.0])
        x, y, z = cx[keep], cy[keep], gain[keep]
        # the normal equations of z ~ a + b x + c y, solved by Cramer's rule (a 3x3 system:
        # numpy's solver costs more than the sums here)
        sx, sy, sz = float(x.sum()), float(y.sum()), float(z.sum())
        sxx, syy, sxy = float(x @ x), float(y @ y), float(x @ y)
        sxz, syz = float(x @ z), float(y @ z)
        m = ((n, sx, sy), (sx, sxx, sxy), (sy, sxy, syy))
        det = _det3(m)
        if abs(det) < 1e-12:
            return np.array([sz / n, 0.0, 0.0])
        rhs = (sz, sxz, syz)
        coef = tuple(_det3(_column(m, k, rhs)) / det for k in range(3))
        model = coef[0] + coef[1] * cx + coef[2] * cy
        keep &= np.abs(gain / model - 1.0) < 0.1
    return np.array([coef[0], coef[1] / 1000.0, coef[2] / 1000.0])


def _det3(m) -> float:
    (a, b, c), (d, e, f), (g, h, i) = m
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _column(m, k: int, v) -> tuple:
    return tuple(tuple(v[r] if j == k else m[r][j] for j in range(3)) for r in range(3))


def gain_at(coef: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The gain at points ``(x, y)`` (full-resolution pixel coordinates)."""
    return coef[0] + coef[1] * x + coef[2] * y
