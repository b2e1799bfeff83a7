"""3x3 linear systems for the compiled kernels (numba's ``np.linalg`` needs SciPy's LAPACK,
which this package does not otherwise need)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def det3(m):  # pragma: no cover - compiled
    """The determinant of a 3x3 matrix."""
    return (
        m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
        - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
        + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0])
    )


@njit(cache=True, nogil=True)
def solve3(m, v):  # pragma: no cover - compiled
    """``x`` with ``m x = v`` by Cramer's rule, and whether ``m`` was regular."""
    x = np.zeros(3)
    det = det3(m)
    if abs(det) < 1e-12:
        return x, False
    for k in range(3):
        mk = m.copy()
        mk[:, k] = v
        x[k] = det3(mk) / det
    return x, True
