"""3x3 linear systems for the compiled kernels (numba's ``np.linalg`` needs SciPy's LAPACK,
which this package does not otherwise need)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def det3(m):  # pragma: no cover - compiled
    """The determinant of a 3x3 matrix."""
    return _det(m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@njit(cache=True, nogil=True)
def solve3(m, v):  # pragma: no cover - compiled
    """``x`` with ``m x = v`` by Cramer's rule, and whether ``m`` was regular."""
    x0, x1, x2, regular = solve3s(
        m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2],
        v[0], v[1], v[2],
    )  # fmt: skip
    return np.array([x0, x1, x2]), regular


@njit(cache=True, nogil=True)
def solve3s(a, b, c, d, e, f, g, h, i, u, v, w):  # pragma: no cover - compiled
    """:func:`solve3` on scalars, for inner loops (no arrays made): the matrix by rows
    ``a b c / d e f / g h i``, the right side ``u v w``; ``x0, x1, x2, regular``."""
    det = _det(a, b, c, d, e, f, g, h, i)
    if abs(det) < 1e-12:
        return 0.0, 0.0, 0.0, False
    return (
        _det(u, b, c, v, e, f, w, h, i) / det,
        _det(a, u, c, d, v, f, g, w, i) / det,
        _det(a, b, u, d, e, v, g, h, w) / det,
        True,
    )


@njit(cache=True, nogil=True)
def _det(a, b, c, d, e, f, g, h, i):  # pragma: no cover - compiled
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
