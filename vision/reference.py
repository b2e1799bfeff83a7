"""Plain twins of vision's compiled kernels: what each computes, written for reading.

Every numba kernel in ``vision`` does its work in explicit loops, for speed. Each has a twin
here, in numpy (or OpenCV, where it does the same job), named after it; the test suite
feeds both the same random inputs and compares them. Read these to see *what* a kernel
computes; read the kernel to see how it does it fast. The twins are slow: nothing in the
library calls them.
"""

from __future__ import annotations

import itertools
import math

import cv2
import numpy as np

from arena_planners.core.geometry import disc_free_mask

# The method's figures, the reference's own copy (tests/test_kernels.py holds each equal to
# the compiled module's, so that the two describe one method without sharing code).

# vision.discs
_DEEP = 2.5
_FINE_MARGIN = 1.5
_GROUND_MAX = 0.1
_JOIN_NEAR = 0.75
_JOIN_SHARE = 0.97
_MERGE = 0.8
_OWN_COLOUR = 60.0
_RELIGHT_MIN = 0.005
_RING_POINTS = 64
_RING_COS = np.cos(2.0 * np.pi * np.arange(_RING_POINTS) / _RING_POINTS)
_RING_SIN = np.sin(2.0 * np.pi * np.arange(_RING_POINTS) / _RING_POINTS)
_SATURATED = 250.0
_SETTLED = 1e-6
WHOLE_HIDDEN, WHOLE_ROUNDNESS = 0.02, 1.06
# the layouts of the kernels' result rows, which the twins return alike
FIT_FIELDS = (
    "x", "y", "area", "roundness", "hidden", "support", "marker", "cut", "red", "green", "blue",
)  # fmt: skip
COVERAGE_FIELDS = (
    "x", "y", "area", "roundness", "hidden", "support",
    "left", "top", "right", "bottom", "red", "green", "blue",
)  # fmt: skip
COV_LEFT, COV_RED = 6, 10
DISC_FIELDS = ("region", "colour", "x", "y", "r", "marker", "red", "green", "blue")

# vision.occluded
BANDS = np.array([6.0, 4.0, 2.5, 1.5, 1.5, 1.5])
CIRCLE_FIELDS = ("x", "y", "r", "marker", "red", "green", "blue")
REGROW = 0.05
RING_REACH = 34.0
SEED_APART = 0.7
WINDOW_MARGIN = 6

# vision.perception
_WHEEL_REACH = 56.0

#: each copied figure and the module that holds it there
COPIED = {
    "discs": (
        "_DEEP", "_FINE_MARGIN", "_GROUND_MAX", "_JOIN_NEAR", "_JOIN_SHARE", "_MERGE",
        "_OWN_COLOUR", "_RELIGHT_MIN", "_RING_COS", "_RING_SIN", "_SATURATED", "_SETTLED",
        "WHOLE_HIDDEN", "WHOLE_ROUNDNESS", "FIT_FIELDS", "COVERAGE_FIELDS", "COV_LEFT",
        "COV_RED", "DISC_FIELDS",
    ),
    "occluded": ("BANDS", "CIRCLE_FIELDS", "REGROW", "RING_REACH", "SEED_APART", "WINDOW_MARGIN"),
    "perception": ("_WHEEL_REACH",),
}  # fmt: skip

# --- vision.linalg -------------------------------------------------------------------------


def det3(m: np.ndarray) -> float:
    """:func:`vision.linalg.det3`."""
    return float(np.linalg.det(m))


def solve3(m: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, bool]:
    """:func:`vision.linalg.solve3`: ``x`` with ``m x = v``, and whether ``m`` is regular."""
    if abs(np.linalg.det(m)) < 1e-12:
        return np.zeros(3), False
    return np.linalg.solve(m, v), True


# --- vision.grid ---------------------------------------------------------------------------


def gain(coef: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The illumination gain at pixel centres ``(x + 1/2, y + 1/2)`` (at least 0.05)."""
    return np.maximum(coef[0] + coef[1] * (x + 0.5) + coef[2] * (y + 0.5), 0.05)


def nearest(pixels: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """:func:`vision.grid.nearest` for every pixel ``(..., 3)``: the nearest palette row."""
    d = ((pixels[..., None, :] - rgb) ** 2).sum(axis=-1)
    return np.argmin(d, axis=-1)


def squared_norms(rgb: np.ndarray) -> np.ndarray:
    """:func:`vision.grid.squared_norms`."""
    return (np.asarray(rgb, dtype=float) ** 2).sum(axis=1)


def sample(frame, step, coef, chroma_min, dark_max) -> np.ndarray:
    """:func:`vision.grid._sample`: at each cell's centre pixel, strongly coloured or dark
    for the light there."""
    h, w = frame.shape[:2]
    ys = np.arange(h // step) * step + step // 2
    xs = np.arange(w // step) * step + step // 2
    px = frame[np.ix_(ys, xs)].astype(np.int32)
    g = gain(coef, xs[None, :], ys[:, None])
    hi, lo = px.max(axis=2), px.min(axis=2)
    return ((hi - lo > chroma_min * g) | (hi < dark_max * g)).astype(np.uint8)


def label(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """:func:`vision.grid._label`: OpenCV's 8-connected components and their stats (the
    kernel's row 0, the background, is the whole grid's box, OpenCV's the zeros' box)."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return count, labels, stats[:, :5]


def find(parent: np.ndarray, k: int) -> int:
    """:func:`vision.grid._find`: the root of ``k`` (without the kernel's path halving)."""
    while parent[k] != k:
        k = parent[k]
    return int(k)


def tally(frame, coef, rgb, labels, count, step):
    """:func:`vision.grid._tally`: each labelled cell's class; per region and class the
    labelled cells' count, mean centre and box."""
    classes = len(rgb)
    ys, xs = np.nonzero(labels)
    py, px = ys * step + step // 2, xs * step + step // 2
    g = gain(coef, px, py)[:, None]
    c = nearest(frame[py, px] / g, rgb)
    k = labels[ys, xs]
    n = np.zeros((count, classes), np.int64)
    np.add.at(n, (k, c), 1)
    mean = np.full((count, classes, 2), np.nan)
    box = np.empty((count, classes, 4))
    box[..., :2], box[..., 2:] = np.inf, -np.inf
    for kk, cc in set(zip(k.tolist(), c.tolist(), strict=True)):
        sel = (k == kk) & (c == cc)
        cx, cy = px[sel] + 0.5, py[sel] + 0.5
        mean[kk, cc] = cx.mean(), cy.mean()
        box[kk, cc] = cx.min(), cy.min(), cx.max(), cy.max()
    cell_class = np.full(labels.shape, -1, np.int64)
    cell_class[ys, xs] = c
    return n, mean, box, cell_class


# --- vision.illumination -------------------------------------------------------------------


def fit_plane(frame, step, background, chroma_max) -> np.ndarray:
    """:func:`vision.illumination._fit_plane`: the light ``z ~ a + b x + c y`` by least
    squares over grey samples, in three passes that drop samples 10 % off the fit."""
    h, w = frame.shape[:2]
    ys, xs = np.mgrid[step // 2 : h : step, step // 2 : w : step]
    px = frame[ys, xs].astype(np.int64)
    z = px.sum(axis=2) / (3.0 * background)
    keep = (px.max(axis=2) - px.min(axis=2) < chroma_max) & (z > 0.4)
    x, y, z = (xs[keep] + 0.5) / 1000.0, (ys[keep] + 0.5) / 1000.0, z[keep]
    use = np.ones(len(z), dtype=bool)
    coef = np.array([1.0, 0.0, 0.0])
    for _ in range(3):
        if use.sum() < 10:
            return np.array([1.0, 0.0, 0.0])
        a = np.column_stack([np.ones(use.sum()), x[use], y[use]])
        coef, regular = solve3(a.T @ a, a.T @ z[use])
        if not regular:
            return np.array([z[use].mean(), 0.0, 0.0])
        use &= np.abs(z / (coef[0] + coef[1] * x + coef[2] * y) - 1.0) < 0.1
    return np.array([coef[0], coef[1] / 1000.0, coef[2] / 1000.0])


# --- vision.noise -------------------------------------------------------------------------


def noise(frame, step) -> float:
    """:func:`vision.noise._noise`: the trimmed mean square of horizontal neighbours'
    differences (unclipped pairs), about the robust median's scale."""
    h, w = frame.shape[:2]
    ys, xs = np.mgrid[step // 2 : h : step, step // 2 : w - 1 : step]
    a, b = frame[ys, xs].astype(float), frame[ys, xs + 1].astype(float)
    ok = np.all((a < 250) & (a > 5) & (b < 250) & (b > 5), axis=2)
    d = np.abs(b - a)[ok].ravel()
    if len(d) < 30:
        return 0.0
    mad = 0.6744897501960817 * math.sqrt(2.0)
    d = d[d <= 3.5 * math.sqrt(2.0) * np.median(d) / mad + 1.0]
    return math.sqrt(np.mean(d * d) / 2.0)


# --- vision.scene --------------------------------------------------------------------------


def free_mask(w: int, h: int, obstacles: np.ndarray) -> np.ndarray:
    """:func:`vision.scene.free_mask`: the shared geometry's mask."""
    return disc_free_mask(w, h, obstacles)


# --- vision.perception ---------------------------------------------------------------------


def classify(frame, x0, y0, x1, y1, coef, rgb, cells, step) -> tuple[np.ndarray, np.ndarray]:
    """:func:`vision.perception._classify`: the box under even light, and its classes; a
    pixel whose grid cell is not in ``cells`` is unseen (class 255, the background's
    colour)."""
    ys, xs = np.mgrid[y0:y1, x0:x1]
    even = frame[y0:y1, x0:x1] / gain(coef, xs, ys)[..., None]
    cls = nearest(even, rgb).astype(np.uint8)
    gh, gw = cells.shape
    out = ~cells[np.minimum(ys // step, gh - 1), np.minimum(xs // step, gw - 1)].astype(bool)
    even[out], cls[out] = rgb[0], 255
    return even.astype(np.float32), cls


def dark_fallback(cell_class, labels, ring, discs, fallback, step) -> np.ndarray:
    """:func:`vision.perception._dark_fallback`: a region falls back to the general path
    when one of its dark cells is not within the wheel reach (56 px) of its markers."""
    out = fallback.copy()
    rows, cols = np.nonzero(cell_class == ring)
    region = labels[rows, cols]
    xs, ys = cols * step + step // 2 + 0.5, rows * step + step // 2 + 0.5
    for k in np.unique(region).tolist():
        if out[k]:
            continue
        mine = region == k
        near = np.full(mine.sum(), np.inf)
        for _, _, mx, my, *_ in discs[(discs[:, 0] == k) & (discs[:, 5] != 0)].tolist():
            near = np.minimum(near, np.hypot(xs[mine] - mx, ys[mine] - my))
        out[k] = not np.all(near < _WHEEL_REACH)
    return out


def dedupe(circles: np.ndarray, probe: np.ndarray) -> np.ndarray:
    """:func:`vision.perception._kept`: largest first, a circle is dropped when it is
    within 0.6 of a kept one's radius of its centre, or when more than 90 % of ``probe``
    (points in the unit disc, scaled to it) lies in the kept ones of its group (last
    column) that overlap it."""
    kept: list[int] = []
    for i in np.argsort(-circles[:, 2], kind="stable").tolist():
        x, y, r, g = circles[i]
        same = [
            k
            for k in kept
            if circles[k, 3] == g
            and math.hypot(x - circles[k, 0], y - circles[k, 1]) < r + circles[k, 2]
        ]
        if any(
            math.hypot(x - circles[k, 0], y - circles[k, 1]) < 0.6 * circles[k, 2] for k in same
        ):
            continue
        if same:
            pts = np.array([x, y]) + r * probe
            gaps = np.hypot(pts[:, None, 0] - circles[same, 0], pts[:, None, 1] - circles[same, 1])
            if (gaps < circles[same, 2]).any(axis=1).mean() > 0.9:
                continue
        kept.append(i)
    return np.array(kept, dtype=np.int64)


def owner(comp, j, bx0, by0, bw, bh, labels, x0, y0, scale) -> int:
    """:func:`vision.occluded._owner`: the grid region most of blob ``j`` falls in."""
    ys, xs = np.nonzero(comp[by0 : by0 + bh, bx0 : bx0 + bw] == j)
    gh, gw = labels.shape
    ly = np.minimum(((ys + by0 + y0) / scale).astype(int), gh - 1)
    lx = np.minimum(((xs + bx0 + x0) / scale).astype(int), gw - 1)
    votes = np.bincount(labels[ly, lx], minlength=labels.max() + 1)
    votes[0] = 0
    return int(np.argmax(votes)) if votes.max() > 0 else 0


# --- vision.discs --------------------------------------------------------------------------


def what_is_under(counts: dict[str, int], ring_body: float, surfaces, c: int) -> tuple[bool, int]:
    """:func:`vision.discs.what_is_under`, from a dict of the surround's class counts
    (``body``, ``plate``, ``ground``, ``dark``): a marker if robot or ring make up more
    than ``ring_body`` of it and background at most ``_GROUND_MAX``; under it the ring,
    else the plate or the body."""
    robot = counts["body"] + counts["plate"] + counts["dark"]
    total = max(robot + counts["ground"], 1)
    if robot <= ring_body * total or counts["ground"] > _GROUND_MAX * total:
        return False, 0
    plate_class, ring_class = int(surfaces[0]), int(surfaces[1])
    if counts["dark"] > counts["body"] + counts["plate"] and ring_class >= 0:
        return (True, ring_class) if c != ring_class else (False, 0)
    return True, plate_class if counts["plate"] > counts["body"] and plate_class >= 0 else 1


def _counts(q: np.ndarray, surfaces) -> dict[str, int]:
    return {
        "body": int(np.sum(q == 1)),
        "plate": int(np.sum(q == surfaces[0])),
        "ground": int(np.sum(q == 0)),
        "dark": int(np.sum(q == surfaces[1])),
    }


def is_whole_disc(cut, hidden, support, roundness) -> bool:
    """:func:`vision.discs.is_whole_disc`."""
    return (not cut) and hidden <= WHOLE_HIDDEN * support and roundness < WHOLE_ROUNDNESS


def merge_close(circles: np.ndarray) -> np.ndarray:
    """:func:`vision.discs._merge_close`: largest first, a circle within ``_MERGE`` (0.8)
    of the larger radius of a kept one merges into it (centres averaged, the larger radius
    kept)."""
    kept: list[list[float]] = []
    for x, y, r in sorted(circles.tolist(), key=lambda c: -c[2]):
        for k in kept:
            if math.hypot(x - k[0], y - k[1]) < _MERGE * max(r, k[2]):
                k[0], k[1], k[2] = (k[0] + x) / 2, (k[1] + y) / 2, max(k[2], r)
                break
        else:
            kept.append([x, y, r])
    return np.array(kept).reshape(-1, 3)


def fit_points(ex, ey, ea, circles, bands) -> np.ndarray:
    """:func:`vision.discs._fit_points`: in each pass, every edge point goes to the circle
    whose rim is nearest; each circle with at least 8 points within ``band`` of its rim is
    refitted to them (moved ``alpha - 1/2`` px out along the radius) by Kasa's least
    squares ``x^2 + y^2 + D x + E y + F = 0``; then near circles merge. A pass repeating
    the band before it is skipped once no circle moved by ``_SETTLED`` px in that one."""
    out = np.array(circles, dtype=float)
    settled = False
    for b, band in enumerate(bands):
        if len(out) == 0 or len(ex) < 8 or (settled and band == bands[b - 1]):
            break
        rims = np.abs(np.hypot(ex[:, None] - out[:, 0], ey[:, None] - out[:, 1]) - out[:, 2])
        owner_, rim = np.argmin(rims, axis=1), rims.min(axis=1)
        new = out.copy()
        for k in range(len(out)):
            sel = (owner_ == k) & (rim < band)
            if sel.sum() < 8:
                continue
            x, y, a = ex[sel], ey[sel], ea[sel]
            d = np.maximum(np.hypot(x - out[k, 0], y - out[k, 1]), 1e-9)
            qx = x + (a - 0.5) * (x - out[k, 0]) / d
            qy = y + (a - 0.5) * (y - out[k, 1]) / d
            mx, my = qx.mean(), qy.mean()
            qx, qy = qx - mx, qy - my
            m = np.column_stack([qx, qy, np.ones_like(qx)])
            sol, regular = solve3(m.T @ m, m.T @ -(qx * qx + qy * qy))
            if not regular:
                continue
            cx, cy = -sol[0] / 2, -sol[1] / 2
            rr = cx * cx + cy * cy - sol[2]
            if rr > 0:
                new[k] = cx + mx, cy + my, math.sqrt(rr)
        moved = np.abs(new - out).max() if len(out) else 0.0
        merged = merge_close(new)
        settled = len(merged) == len(out) and moved < _SETTLED
        out = merged
    return out


def explained(ex, ey, ea, circles) -> int:
    """:func:`vision.discs._explained`: edge points (moved ``alpha - 1/2`` px out) within
    1 px of some rim."""
    if len(circles) == 0:
        return 0
    d = np.hypot(ex[:, None] - circles[:, 0], ey[:, None] - circles[:, 1]) + ea[:, None] - 0.5
    return int((np.abs(d - circles[:, 2]) < 1.0).any(axis=1).sum())


def join_split(ex, ey, ea, circles, bands) -> np.ndarray:
    """:func:`vision.discs._join_split`: the first pair (in order) nearer than
    ``_JOIN_NEAR`` of their radii's sum whose joint circle, seeded round both and refitted
    with the rest, explains at least as many edge points replaces them; again until none
    does."""
    out = np.array(circles, dtype=float).reshape(-1, 3)
    while len(out) >= 2:
        base = explained(ex, ey, ea, out)
        for i, j in itertools.combinations(range(len(out)), 2):
            d = math.dist(out[i, :2], out[j, :2])
            if d >= _JOIN_NEAR * (out[i, 2] + out[j, 2]):
                continue
            seed = [*(out[i, :2] + out[j, :2]) / 2, d / 2 + max(out[i, 2], out[j, 2])]
            trial = fit_points(ex, ey, ea, np.vstack([np.delete(out, [i, j], 0), seed]), bands)
            if explained(ex, ey, ea, trial) >= _JOIN_SHARE * base:
                out = trial
                break
        else:
            return out
    return out


def unmix(even: np.ndarray, under: np.ndarray, colour: np.ndarray):
    """Linear unmixing: each pixel's coverage ``a`` in [0, 1] along ``colour - under``, and
    the residual of the mix ``under + a (colour - under)``."""
    axis = colour - under
    q = even - under
    a = np.clip(q @ axis / (axis @ axis), 0.0, 1.0)
    residual = np.linalg.norm(q - a[..., None] * axis, axis=-1)
    return a, residual


def coverage_map(even, cls, blob, support, ring, c, rgb, resid_max, ring_body, surfaces, x0, y0):
    """:func:`vision.discs.coverage_map`, in array operations."""
    h, w = cls.shape
    around = ring.astype(bool) & ~support.astype(bool)
    marker, u = what_is_under(_counts(cls[around], surfaces), ring_body, surfaces, c)
    a, residual = unmix(even.astype(float), rgb[u], rgb[c])
    sup = support.astype(bool)
    valid = sup & (residual < resid_max)
    alpha = np.where(valid, a, 0.0).astype(np.float32)
    ys, xs = np.mgrid[0:h, 0:w]
    px, py = x0 + xs + 0.5, y0 + ys + 0.5
    wt = np.where(valid, a, 0.0)
    stats = np.full(len(COVERAGE_FIELDS), np.nan)
    s0 = wt.sum()
    if s0 > 0:
        cx, cy = (wt * px).sum() / s0, (wt * py).sum() / s0
        second = (wt * (px * px + py * py)).sum() - s0 * (cx * cx + cy * cy)
        stats[:4] = cx, cy, s0, 2 * math.pi * second / (s0 * s0)
    else:
        stats[2:4] = 0.0, math.inf
    stats[4], stats[5] = int(np.sum(sup & ~valid)), int(sup.sum())
    stats[6:10] = sup[:, 0].any(), sup[0, :].any(), sup[:, -1].any(), sup[-1, :].any()
    b = blob.astype(bool)
    stats[10:13] = even[b].astype(float).sum(axis=0) / max(int(b.sum()), 1)
    return marker, alpha, valid, stats


def row(pixels, x0, x1, cx, gain_, slope, under, axis, use, resid_max):
    """:func:`vision.discs._row` (in double precision, and with the exact inverse gain the
    kernel expands to second order): the coverage sums of pixels ``x0..x1`` of one row."""
    x = np.arange(x0, x1)
    dx = x + 0.5 - cx
    even = pixels[x0:x1].astype(float) / (gain_ + slope * dx)[:, None]
    use = np.asarray(use, dtype=float)
    ax = np.asarray(axis, dtype=float) * use
    q = even - under
    a = q @ ax / (ax @ ax)  # unclipped: noise averages out of the moments
    b = np.clip(a, 0.0, 1.0)
    mine = np.linalg.norm((q - b[:, None] * ax) * use, axis=1) < resid_max
    a = np.where(mine, a, 0.0)
    core = a > 0.5
    colour = even[core].sum(axis=0)
    return (a.sum(), (a * dx).sum(), (a * dx * dx).sum(), mine.sum(), core.sum(), *colour)


def whole_disc(frame, coef, rgb, c, cx, cy, r0, resid_max, ring_body, surfaces, under_known):
    """:func:`vision.discs._whole_disc`: what lies under the disc, then its coverage
    moments, coarse then fine; a row of :data:`vision.discs.FIT_FIELDS`."""
    h, w = frame.shape[:2]
    res = np.full(len(FIT_FIELDS), np.nan)
    if under_known < 0:
        px, py = cx + (r0 + 6.0) * _RING_COS, cy + (r0 + 6.0) * _RING_SIN
        x, y = np.floor(px).astype(int), np.floor(py).astype(int)
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        x, y = x[inside], y[inside]
        q = nearest(frame[y, x] / gain(coef, x, y)[:, None], rgb)
        marker, u = what_is_under(_counts(q, surfaces), ring_body, surfaces, c)
    else:
        marker, u = under_known != 0, under_known
    under, axis = rgb[u], rgb[c] - rgb[u]
    top = coef[0] + coef[1] * cx + coef[2] * cy + (abs(coef[1]) + abs(coef[2])) * (r0 + 6.0)
    use = (top * np.maximum(rgb[c], rgb[u]) < _SATURATED).astype(float)
    if np.sum(use * axis * axis) < 40.0**2:
        return res
    m = moments(frame, coef, cx, cy, r0 + 6.0, 3, under, axis, use, resid_max)
    if m is None:
        return res
    cx, cy, r0 = m["x"], m["y"], math.sqrt(m["area"] / math.pi)
    scale = own_light(frame, coef, cx, cy, r0 - _DEEP, rgb[c], use, 3)
    light = coef * scale if abs(scale - 1.0) > _RELIGHT_MIN else coef
    m = moments(frame, light, cx, cy, r0 + _FINE_MARGIN, 1, under, axis, use, resid_max)
    if m is None:
        return res
    if not m["cut"] and m["support"] - m["seen"] > WHOLE_HIDDEN * m["support"]:
        scale = own_light(frame, light, cx, cy, r0 - _DEEP, rgb[c], use)
        if abs(scale - 1.0) > _RELIGHT_MIN:
            relit = moments(
                frame, light * scale, cx, cy, r0 + _FINE_MARGIN, 1, under, axis, use, resid_max
            )  # fmt: skip
            if (
                relit is not None
                and relit["support"] - relit["seen"] <= WHOLE_HIDDEN * relit["support"]
            ):
                m = relit
    res[:] = (
        m["x"], m["y"], m["area"], 2.0 * math.pi * m["second"] / m["area"] ** 2,
        m["support"] - m["seen"], m["support"], marker, m["cut"],
        *(m["colour"] / max(m["core"], 1.0)),
    )  # fmt: skip
    return res


def moments(frame, coef, cx, cy, rs, stride, under, axis, use, resid_max) -> dict | None:
    """:func:`vision.discs._moments`: the coverage moments over the disc of radius ``rs``,
    every ``stride``-th row; ``None`` when it shows no coverage."""
    h, w = frame.shape[:2]
    sums = np.zeros(8)
    s_y = s_y2 = 0.0
    support = 0
    y0, y1 = int(math.floor(cy - rs)), int(math.ceil(cy + rs))
    cut = y0 < 0 or y1 >= h or cx - rs < 0 or cx + rs >= w
    for y in range(max(y0, 0), min(y1 + 1, h), stride):
        dy = y + 0.5 - cy
        if rs * rs - dy * dy <= 0:
            continue
        half = math.sqrt(rs * rs - dy * dy)
        x0 = max(math.ceil(cx - half - 0.5), 0)
        x1 = min(math.floor(cx + half - 0.5) + 1, w)
        if x1 <= x0:
            continue
        g = max(coef[0] + coef[1] * cx + coef[2] * (y + 0.5), 0.05)
        r = np.array(row(frame[y], x0, x1, cx, g, coef[1], under, axis, use, resid_max))
        sums += r
        s_y += r[0] * dy
        s_y2 += r[0] * dy * dy
        support += x1 - x0
    s0, sx, s2 = sums[0], sums[1], sums[2] + s_y2
    if s0 <= 0:
        return None
    mx, my = sx / s0, s_y / s0
    return {
        "x": cx + mx,
        "y": cy + my,
        "area": s0 * stride,
        "second": (s2 - s0 * (mx * mx + my * my)) * stride,
        "support": support * stride,
        "seen": sums[3] * stride,
        "core": sums[4],
        "colour": sums[5:8],
        "cut": cut,
    }


def own_light(frame, coef, cx, cy, rd, colour, use, stride=1) -> float:
    """:func:`vision.discs._own_light`: the least-squares scale of the deep inside's colours
    (under the fitted light, those within 60 grey levels of ``colour``) over ``colour``, in
    the channels ``use``, from every ``stride``-th row from the first the disc reaches; 1
    with fewer than 20 such pixels (a stride's share of them)."""
    h, w = frame.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w]
    deep = (xs + 0.5 - cx) ** 2 + (ys + 0.5 - cy) ** 2 < rd * rd
    deep &= (ys - max(math.floor(cy - rd), 0)) % stride == 0
    even = frame[deep] / gain(coef, xs[deep], ys[deep])[:, None]
    near = ((even - colour) ** 2).sum(axis=1) < _OWN_COLOUR**2
    if near.sum() * stride < 20:
        return 1.0
    return float((even[near] * colour * use).sum() / (near.sum() * (colour * colour * use).sum()))


def refit_discs(frame, coef, rgb, seeds, resid_max, ring_body, surfaces, under) -> np.ndarray:
    """:func:`vision.discs.refit_discs`: :func:`whole_disc` from each seed."""
    return np.array(
        [
            whole_disc(frame, coef, rgb, int(c), x, y, r, resid_max, ring_body, surfaces, under)
            for x, y, r, c in seeds.tolist()
        ]
    ).reshape(-1, len(FIT_FIELDS))


def whole_discs(
    frame, coef, rgb, count, mean, box, step, min_radius, ring_body, surfaces, resid_max
):
    """:func:`vision.discs.whole_discs`: every region's samples of each object colour fitted
    as a whole disc, or the region sent to the general path."""
    rows, fallback = [], np.zeros(len(count), dtype=bool)
    for k in range(1, len(count)):
        mine = []
        for c in range(2, count.shape[1]):
            if c >= surfaces[0]:
                continue
            n = count[k, c] * step * step
            if n < math.pi * min_radius**2:
                continue
            f = whole_disc(
                frame,
                coef,
                rgb,
                c,
                *mean[k, c],
                math.sqrt(n / math.pi),
                resid_max,
                ring_body,
                surfaces,
                -1,
            )
            x, y, area = f[0], f[1], f[2]
            r = math.sqrt(max(area, 0.0) / math.pi)
            b = box[k, c]
            ok = (
                is_whole_disc(f[7], f[4], f[5], f[3])
                and r >= min_radius
                and 0.5 * area < n < 1.6 * area
                and b[0] > x - r - step
                and b[1] > y - r - step
                and b[2] < x + r + step
                and b[3] < y + r + step
            )
            if not ok:
                fallback[k] = True
                break
            mine.append([k, c, x, y, r, f[6], f[8], f[9], f[10]])
        if not fallback[k]:
            rows += mine
    return np.array(rows, dtype=float).reshape(-1, len(DISC_FIELDS)), fallback


# --- vision.tracker ------------------------------------------------------------------------


def markers_whole_again(rows, seeds, reach) -> bool:
    """:func:`vision.tracker._markers_whole_again` (on a copy of ``seeds``: returns the
    moved seeds too)."""
    for f, s in zip(rows.tolist(), seeds.tolist(), strict=True):
        r = math.sqrt(f[2] / math.pi) if f[2] > 0 else 0.0
        if not (
            f[6]
            and is_whole_disc(f[7], f[4], f[5], f[3])
            and abs(r - s[2]) < 1.0
            and math.hypot(f[0] - s[0], f[1] - s[1]) < reach
        ):
            return False
    return True


# --- vision.morphology ---------------------------------------------------------------------


def dilate(mask: np.ndarray, k: int) -> np.ndarray:
    """:func:`vision.morphology.dilate`."""
    return cv2.dilate(mask, np.ones((k, k), np.uint8))


def erode(mask: np.ndarray, k: int) -> np.ndarray:
    """:func:`vision.morphology.erode`."""
    return cv2.erode(mask, np.ones((k, k), np.uint8))


def dilate_max5(img: np.ndarray) -> np.ndarray:
    """:func:`vision.morphology.dilate_max5`."""
    return cv2.dilate(img, np.ones((5, 5), np.uint8))


def distance(mask: np.ndarray) -> np.ndarray:
    """:func:`vision.morphology.distance`: OpenCV's 5x5 chamfer distance transform."""
    return cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5)


# --- vision.occluded -----------------------------------------------------------------------


def region_circles(
    even, cls, colours, ring_class, roles, labels, region, x0, y0, scale,
    rgb, resid, ring_body, surfaces, size, min_radius,
) -> np.ndarray:  # fmt: skip
    """:func:`vision.occluded.region_circles`, with each colour's blobs labelled over the
    whole box by OpenCV and fitted blob by blob (the compiled coverage map and edge fit
    have twins of their own above). Rows in the order of the colours, then OpenCV's."""
    out = [np.empty((0, len(CIRCLE_FIELDS) + 1))]
    for c in colours:
        found = np.vstack(out)
        markers = found[(found[:, 3] != 0) & roles[found[:, -1].astype(int)], :2]
        n, comp, stats = blobs((cls == c).view(np.uint8))
        rows = blob_circles(
            comp, stats, n, even, cls, c, ring_class, labels, region, x0, y0, scale,
            rgb, resid, ring_body, surfaces, size, min_radius, markers,
        )  # fmt: skip
        out.append(np.column_stack([rows, np.full(len(rows), float(c))]))
    return np.vstack(out)


def blobs(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """One colour's ``mask`` closed by a 3x3 square, opened by a 5x5 ellipse and labelled
    (``cv2.connectedComponentsWithStats``' count, labels and stats)."""
    closed = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    opened = cv2.morphologyEx(closed, cv2.MORPH_OPEN, ELLIPSE5)
    n, comp, stats, _ = cv2.connectedComponentsWithStats(opened, connectivity=8)
    return n, comp, stats


ELLIPSE5 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))


def blob_circles(
    comp, stats, n, even, cls, c, ring_class, labels, region, x0, y0, scale,
    rgb, resid, ring_body, surfaces, size, min_radius, markers,
) -> np.ndarray:  # fmt: skip
    """The circles of blobs ``1..n-1`` of class ``c`` (``comp``, ``stats``: labelled over
    the whole box), blob by blob, of :func:`region_circles`."""
    h, w = cls.shape
    out = [np.empty((0, len(CIRCLE_FIELDS)))]
    for j in range(1, n):
        bx0, by0, bw, bh, area = stats[j].tolist()
        if area < math.pi * min_radius**2:
            continue
        if owner(comp, j, bx0, by0, bw, bh, labels, x0, y0, scale) != region:
            continue
        wy0, wy1 = max(by0 - WINDOW_MARGIN, 0), min(by0 + bh + WINDOW_MARGIN, h)
        wx0, wx1 = max(bx0 - WINDOW_MARGIN, 0), min(bx0 + bw + WINDOW_MARGIN, w)
        win = np.s_[wy0:wy1, wx0:wx1]
        blob = (comp[win] == j).view(np.uint8)
        ox, oy = x0 + wx0, y0 + wy0
        ys, xs = np.nonzero(blob)
        if c == ring_class and any(
            np.max((xs + ox + 0.5 - mx) ** 2 + (ys + oy + 0.5 - my) ** 2) < RING_REACH**2
            for mx, my in markers
        ):
            continue
        support = dilate(blob, 5)
        marker, alpha, valid, st = coverage_map(
            even[win], cls[win], blob, support, dilate(support, 9), c, rgb, resid,
            ring_body, surfaces, ox, oy,
        )  # fmt: skip
        left, top, right, bottom = st[COV_LEFT : COV_LEFT + 4]
        cut = (
            (ox == 0 and left)
            or (oy == 0 and top)
            or (x0 + wx1 == size[0] and right)
            or (y0 + wy1 == size[1] and bottom)
        )
        cx, cy, s0, roundness, hidden, count = st[:COV_LEFT]
        circles = np.array([[cx, cy, math.sqrt(s0 / math.pi)]])
        if not is_whole_disc(bool(cut), hidden, count, roundness):
            found = seeds(blob, min_radius) + [ox, oy, 0.0]
            circles = found if len(found) else circles
            ex, ey, ea = edge_points(alpha, valid, ox, oy)
            circles = join_split(ex, ey, ea, regrown(ex, ey, ea, circles), BANDS)
        rows = np.empty((len(circles), len(CIRCLE_FIELDS)))
        rows[:, :3], rows[:, 3], rows[:, 4:] = circles, marker, st[COV_RED : COV_RED + 3]
        out.append(rows)
    return np.vstack(out)


def seeds(mask: np.ndarray, min_radius: float) -> np.ndarray:
    """:func:`vision.occluded._seeds`: circles ``(x, y, r)`` at the distance transform's
    peaks (at least as deep as every pixel in their 5x5 square, and ``min_radius``), the
    deepest first, each kept unless within 0.7 of the deeper one's depth of a kept one."""
    dist = distance(mask)
    peak = (dist >= dilate_max5(dist)) & (dist >= min_radius)
    ys, xs = np.nonzero(peak)
    order = np.argsort(-dist[ys, xs], kind="stable")
    chosen: list[tuple[float, float, float]] = []
    for i in order:
        x, y, r = float(xs[i]) + 0.5, float(ys[i]) + 0.5, float(dist[ys[i], xs[i]])
        if all(math.hypot(x - cx, y - cy) > SEED_APART * max(r, cr) for cx, cy, cr in chosen):
            chosen.append((x, y, r))
    return np.array(chosen).reshape(-1, 3)


def regrown(ex, ey, ea, seeds) -> np.ndarray:
    """:func:`vision.occluded._regrown`: the edge fit, run again from where it settled
    while that moves a circle by more than ``REGROW`` px, three runs at most."""
    out = fit_points(ex, ey, ea, seeds, BANDS)
    for _ in range(2):
        again = fit_points(ex, ey, ea, out, BANDS)
        moved = again.shape != out.shape or np.abs(again - out).max(initial=0.0) > REGROW
        out = again
        if not moved:
            break
    return out


def edge_points(alpha, valid, ox, oy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`vision.occluded._edge_points`: partial pixels (coverage 0.02-0.98, not
    hidden) on the boundary of the half-covered mask, with the hidden pixels inside its
    closing counted as covered."""
    half = (alpha > 0.5).astype(np.uint8)
    closed = cv2.morphologyEx(half, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)).astype(bool)
    half |= (~valid & closed).astype(np.uint8)
    band = dilate(half, 3).astype(bool) & ~erode(half, 3).astype(bool)
    edge = valid & band & (alpha > 0.02) & (alpha < 0.98)
    ys, xs = np.nonzero(edge)
    return xs + (ox + 0.5), ys + (oy + 0.5), alpha[edge].astype(float)
