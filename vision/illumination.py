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
    px = small[::step, ::step].astype(np.float32)
    ny, nx = px.shape[:2]
    px = px.reshape(-1, 3)
    chroma = px.max(axis=1) - px.min(axis=1)
    gain = px.mean(axis=1) / float(np.mean(background))
    cx = np.tile((np.arange(nx, dtype=np.float32) * step + 0.5) * scale, ny)
    cy = np.repeat((np.arange(ny, dtype=np.float32) * step + 0.5) * scale, nx)
    design = np.column_stack([np.ones_like(cx), cx / 1000.0, cy / 1000.0])  # well scaled
    keep = (chroma < chroma_max) & (gain > 0.4)
    coef = np.array([1.0, 0.0, 0.0])
    for _ in range(3):
        if keep.sum() < 10:
            return np.array([1.0, 0.0, 0.0])
        a = design[keep]
        sol = np.linalg.solve(a.T @ a + 1e-9 * np.eye(3), a.T @ gain[keep])
        model = design @ sol
        keep &= np.abs(gain / model - 1.0) < 0.1
        coef = np.array([sol[0], sol[1] / 1000.0, sol[2] / 1000.0])
    return coef


def gain_at(coef: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The gain at points ``(x, y)`` (full-resolution pixel coordinates)."""
    return coef[0] + coef[1] * x + coef[2] * y
