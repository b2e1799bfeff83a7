"""Every compiled kernel against its plain twin, on random inputs (and on real frames where
a kernel reads one).

The twins (``vision.reference``, ``arena.game.render.*_reference``,
``arena.agents.tactics.line_free_reference``) say what each kernel computes in array operations;
a kernel that drifted from its meaning fails here.
"""

import math

import cv2
import numpy as np
import pytest

from arena_planners.arena import World, render
from arena_planners.arena.agents.sight import _line_free, line_free_reference
from arena_planners.arena.game import render as render_mod
from arena_planners.arena.game.scenarios import generate
from arena_planners.core.geometry import disc_free_mask
from arena_planners.vision import (
    components,
    discs,
    grid,
    illumination,
    linalg,
    morphology,
    noise,
    occluded,
    perception,
    scene,
    tracker,
)
from arena_planners.vision import reference as ref
from arena_planners.vision.palette import Palette

RNG = np.random.default_rng(11)
PALETTE = Palette()
CLASSES = perception._classes(PALETTE, "A")
RGB = CLASSES.rgb64


def frames():
    """Camera frames of every family, plain and with noise and lighting."""
    out = []
    for family, seed in (("course", 0), ("cluttered", 1), ("trap", 2), ("corridor", 3)):
        world = World(generate(family, seed))
        out.append(render(world, seed=seed, style="flat"))
        out.append(render(world, noise=6, lighting=0.3, seed=seed, style="flat"))
        out.append(render(world, style="course", seed=seed))
    return out


FRAMES = frames()


def random_frame(h=60, w=80):
    return RNG.integers(0, 256, (h, w, 3), dtype=np.uint8)


def random_coef():
    return np.array([RNG.uniform(0.8, 1.2), RNG.uniform(-4e-4, 4e-4), RNG.uniform(-4e-4, 4e-4)])


def test_linear_algebra():
    for _ in range(200):
        m, v = RNG.normal(size=(3, 3)), RNG.normal(size=3)
        assert linalg.det3(m) == pytest.approx(ref.det3(m), rel=1e-9, abs=1e-12)
        x, ok = linalg.solve3(m, v)
        y, ok_ref = ref.solve3(m, v)
        assert ok == ok_ref and np.allclose(x, y, rtol=1e-7, atol=1e-9)
    singular = np.array([[1.0, 2, 3], [2, 4, 6], [0, 1, 1]])
    assert not linalg.solve3(singular, np.ones(3))[1] and not ref.solve3(singular, np.ones(3))[1]


def test_nearest_colour_and_norms():
    norm2 = grid.squared_norms(RGB)
    assert np.allclose(norm2, ref.squared_norms(RGB))
    pixels = RNG.uniform(0, 255, (500, 3))
    got = [grid.nearest(*p, RGB, norm2) for p in pixels]
    assert got == ref.nearest(pixels, RGB).tolist()


def test_detection_samples():
    for frame in [random_frame(), *FRAMES[:2]]:
        coef = random_coef()
        got = grid._sample(frame, 4, coef, CLASSES.chroma_threshold, CLASSES.dark_threshold)
        want = ref.sample(frame, 4, coef, CLASSES.chroma_threshold, CLASSES.dark_threshold)
        assert np.array_equal(got, want)


def test_labelling_is_opencvs():
    for density in (0.2, 0.45, 0.6):
        mask = (RNG.random((40, 57)) < density).astype(np.uint8)
        count, labels, stats = grid._label(mask)
        count_cv, labels_cv, stats_cv = ref.label(mask)
        assert count == count_cv and count > 2
        # the same partition (OpenCV numbers regions in its own scan order: map ours to its)
        pairs = set(zip(labels.ravel().tolist(), labels_cv.ravel().tolist(), strict=True))
        to_cv = dict(pairs)
        assert len(pairs) == len(to_cv) == len(set(to_cv.values())) == count
        assert to_cv[0] == 0
        order = [to_cv[k] for k in range(count)]
        assert np.array_equal(stats[1:], stats_cv[order][1:])
        assert stats[0, 4] == stats_cv[0, 4]  # the background's area
        # ours in raster order of each region's first cell, as the grid's docs say
        firsts = [int(np.flatnonzero(labels.ravel() == k)[0]) for k in range(1, count)]
        assert firsts == sorted(firsts)


def test_runs_and_their_components_are_the_labelling():
    widths = [1, 63, 64, 65, 127, 128, 129, 200]  # runs across the packed words' edges
    for i in range(60):
        h, w = int(RNG.integers(1, 50)), widths[i % len(widths)]
        mask = (RNG.random((h, w)) < RNG.uniform(0.2, 0.8)).astype(np.uint8)
        if i % 5 == 0:
            mask[:, :] = 1  # one run a row, ending at the width
        row, start, end = components.runs(morphology.pack(mask))
        back = np.zeros_like(mask)
        for y, a, b in zip(row, start, end, strict=True):
            assert b > a and (a == 0 or not mask[y, a - 1]) and (b == w or not mask[y, b])
            back[y, a:b] = 1
        assert np.array_equal(back, mask)
        assert list(zip(row, start, strict=True)) == sorted(zip(row, start, strict=True))
        count, label, stats, order, first = components.components(row, start, end)
        want_count, want_labels, want_stats = grid._label(mask)  # raster order, as OpenCV's
        assert count == want_count
        assert np.array_equal(stats[1:], want_stats[1:])
        assert np.array_equal(label, want_labels[row, start])
        for j in range(1, count):  # each component's runs, in raster order
            mine = order[first[j] : first[j + 1]]
            assert (label[mine] == j).all() and (np.diff(mine) > 0).all()
        assert first[count] == len(row)


def test_union_find_roots():
    parent = np.arange(50, dtype=np.int32)
    for k in range(1, 50):  # a random forest, every node pointing at a smaller one or itself
        if RNG.random() < 0.7:
            parent[k] = RNG.integers(0, k)
    want = [ref.find(parent.copy(), k) for k in range(50)]
    got = [grid._find(parent, k) for k in range(50)]  # path halving rewrites parent
    assert got == want


def test_tally_per_region_and_class():
    frame = FRAMES[1]
    coef = illumination.fit_gain(frame, PALETTE.background)
    g = grid.Grid(frame, coef, RGB, CLASSES.chroma_threshold, CLASSES.dark_threshold, 4)
    n, mean, box, cells = grid._tally(frame, coef, RGB, g.labels, g.regions, 4)
    n_ref, mean_ref, box_ref, cells_ref = ref.tally(frame, coef, RGB, g.labels, g.regions, 4)
    assert np.array_equal(cells, cells_ref) and (cells >= 0).sum() == n.sum()
    assert n.sum() > 100 and np.array_equal(n, n_ref)
    assert np.allclose(mean, mean_ref, equal_nan=True)
    assert np.array_equal(box, box_ref)


def test_illumination_fit():
    for frame in FRAMES:
        got = illumination._fit_plane(frame, 8, sum(PALETTE.background) / 3.0, 24.0)
        want = ref.fit_plane(frame, 8, sum(PALETTE.background) / 3.0, 24.0)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12)
    assert np.array_equal(
        illumination._fit_plane(np.zeros((40, 40, 3), np.uint8), 4, 200.0, 24.0), [1.0, 0, 0]
    )


def test_noise_estimate():
    for frame in [*FRAMES, random_frame()]:
        assert math.isclose(noise._noise(frame, 8), ref.noise(frame, 8), rel_tol=1e-9)
    assert noise._noise(np.full((40, 40, 3), 255, np.uint8), 4) == 0.0  # all clipped


def test_free_mask():
    obstacles = np.column_stack(
        [RNG.uniform(-20, 660, 6), RNG.uniform(-20, 500, 6), RNG.uniform(0, 60, 6)]
    )
    assert np.array_equal(scene.free_mask(640, 480, obstacles), ref.free_mask(640, 480, obstacles))
    assert np.array_equal(ref.free_mask(640, 480, obstacles), disc_free_mask(640, 480, obstacles))


def test_classify_and_owner():
    frame = FRAMES[3]
    coef = random_coef()
    cells = (RNG.random((frame.shape[0] // 4, frame.shape[1] // 4)) < 0.5).astype(np.uint8)
    even, cls, counts = perception._classify(frame, 100, 50, 300, 200, coef, RGB, cells, 4)
    # the classes' counts, as np.bincount counts them (the unseen ones not)
    assert np.array_equal(counts, np.bincount(cls.ravel(), minlength=256)[: len(RGB)])
    even_ref, cls_ref = ref.classify(frame, 100, 50, 300, 200, coef, RGB, cells, 4)
    assert np.allclose(even, even_ref) and np.array_equal(cls, cls_ref)
    ys, xs = np.mgrid[50:200, 100:300]
    outside = cells[ys // 4, xs // 4] == 0
    assert (cls[outside] == perception.UNSEEN).all() and (cls[~outside] < len(RGB)).all()
    assert np.allclose(even[outside], RGB[0])  # outside the cells: the background's colour
    comp = RNG.integers(0, 4, (30, 40)).astype(np.int32)
    for regions in (2, 6, 20):  # a blob over one region, a few, many
        labels = RNG.integers(0, regions, (20, 25)).astype(np.int32)
        for j in (1, 2, 3):
            row, start, end = components.runs(morphology.pack(comp == j))
            mine = np.arange(len(row))
            # the window at 16, 12 in the frame, 4 px cells
            columns, rows = np.minimum((np.arange(40) + 16) // 4, 24), (np.arange(30) + 12) // 4
            got = occluded._owner(row, start, end, mine, labels, regions, columns, rows)
            assert got == ref.owner(comp, j, 0, 0, 40, 30, labels, 16, 12, 4.0)
    tie = np.zeros((20, 25), np.int32)
    tie[:, :12], tie[:, 12:] = 5, 3  # as many pixels in each: the lower-numbered region
    row, start, end = components.runs(morphology.pack(np.ones((8, 96), np.uint8)))
    columns, rows = np.arange(96) // 4, np.arange(8) // 4
    assert occluded._owner(row, start, end, np.arange(8), tie, 6, columns, rows) == 3


def test_dark_fallback_matches_its_twin():
    # random dark cells and markers over random regions: a region falls back exactly when
    # one of its dark cells is beyond the wheel reach of all its markers
    ring = CLASSES.ring_class
    fell = kept = 0
    for _ in range(40):
        gh, gw = 60, 80
        labels = RNG.integers(0, 5, (gh, gw)).astype(np.int32)
        cell_class = np.where(RNG.random((gh, gw)) < 0.02, ring, 2).astype(np.int64)
        cell_class[labels == 0] = -1
        n = int(RNG.integers(0, 12))
        discs_ = np.zeros((n, 9))
        discs_[:, 0] = RNG.integers(1, 5, n)
        discs_[:, 2], discs_[:, 3] = RNG.uniform(0, 320, n), RNG.uniform(0, 240, n)
        discs_[:, 5] = RNG.random(n) < 0.7
        fallback = RNG.random(5) < 0.2
        got = perception._dark_fallback(cell_class, labels, ring, discs_, fallback, 4)
        want = ref.dark_fallback(cell_class, labels, ring, discs_, fallback, 4)
        assert np.array_equal(got, want)
        assert np.all(got[fallback])  # a fallback stays one
        fell, kept = fell + (got & ~fallback).sum(), kept + (~got).sum()
    assert fell > 10 and kept > 10


def test_dedupe_matches_its_twin():
    # chains of circles in two groups, some split in two (near-concentric), some covered
    # by their neighbours: the kernel keeps exactly the twin's circles, in its order
    dropped = 0
    for _ in range(60):
        n = int(RNG.integers(1, 14))
        x = RNG.uniform(0, 120, n)
        circles = np.column_stack([x, RNG.normal(40, 6, n), RNG.uniform(6, 20, n)])
        twins = RNG.random(n) < 0.3  # a copy nearly concentric, a little smaller
        copies = circles[twins] + [1.0, -1.0, -2.0]
        circles = np.vstack([circles, copies])
        circles = np.column_stack([circles, RNG.integers(0, 2, len(circles))])
        got = perception._kept(circles, perception._PROBE)
        want = ref.dedupe(circles, perception._PROBE)
        assert np.array_equal(got, want)
        dropped += len(circles) - len(got)
    assert dropped > 30


def test_merge_close():
    for _ in range(100):
        k = int(RNG.integers(1, 8))
        circles = np.column_stack(
            [RNG.uniform(0, 60, k), RNG.uniform(0, 60, k), RNG.uniform(5, 20, k)]
        )
        got, want = discs._merge_close(circles), ref.merge_close(circles)
        assert got.shape == want.shape and np.allclose(got, want)


def test_edge_fit_recovers_a_circle():
    cx, cy, r = 30.3, 27.8, 16.4
    ys, xs = np.mgrid[0:60, 0:60] + 0.5
    alpha = np.clip(r + 0.5 - np.hypot(xs - cx, ys - cy), 0, 1)
    alpha[:, 36:] = 0.0  # a hidden side
    edge = (alpha > 0.02) & (alpha < 0.98)
    ex, ey, ea = xs[edge], ys[edge], alpha[edge]
    seeds = np.array([[cx + 2.5, cy - 2.0, r - 2.0]])
    bands = np.array([6.0, 4.0, 2.5, 1.5])
    got = discs._fit_points(ex, ey, ea, seeds, bands)
    want = ref.fit_points(ex, ey, ea, seeds, bands)
    assert np.allclose(got, want, atol=1e-6)
    assert np.allclose(got[0], [cx, cy, r], atol=0.05)  # and it is the circle drawn


def _edge_points(discs_drawn, hidden=None, size=80):
    """The partial-coverage pixels of the union of ``discs_drawn`` (anti-aliased), less the
    pixels ``hidden`` says are covered by something else."""
    ys, xs = np.mgrid[0:size, 0:size] + 0.5
    alpha = np.zeros((size, size))
    for cx, cy, r in discs_drawn:
        alpha = np.maximum(alpha, np.clip(r + 0.5 - np.hypot(xs - cx, ys - cy), 0, 1))
    edge = (alpha > 0.02) & (alpha < 0.98)
    if hidden is not None:
        edge &= ~hidden(xs, ys)
    return xs[edge], ys[edge], alpha[edge]


BANDS = np.array([6.0, 4.0, 2.5, 1.5, 1.5, 1.5])


def test_a_disc_seen_in_two_lobes_is_one_circle():
    # a disc whose middle two other-coloured neighbours cover (the corner of a trap wall):
    # the distance transform seeds a small circle in each lobe, and the edge fit may settle
    # there; one circle explains more of the edge
    cx, cy, r = 40.2, 39.7, 18.0

    def hidden(xs, ys):
        return (np.hypot(xs - 40, ys - 12) < 16) | (np.hypot(xs - 40, ys - 68) < 16)

    ex, ey, ea = _edge_points([(cx, cy, r)], hidden)
    lobes = np.array([[33.0, 40.0, 12.0], [47.0, 40.0, 12.0]])
    got = discs._join_split(ex, ey, ea, lobes, BANDS)
    assert got.shape == (1, 3) and np.allclose(got[0], [cx, cy, r], atol=0.1)
    want = ref.join_split(ex, ey, ea, lobes, BANDS)
    assert np.allclose(got, want, atol=1e-6)


def test_two_overlapping_discs_stay_two():
    truth = np.array([[26.0, 40.0, 18.0], [52.0, 41.0, 18.0]])  # a chain, 26 px apart
    ex, ey, ea = _edge_points(truth)
    got = discs._join_split(ex, ey, ea, discs._fit_points(ex, ey, ea, truth + 1.5, BANDS), BANDS)
    assert got.shape == (2, 3)
    assert np.allclose(got[np.argsort(got[:, 0])], truth, atol=0.1)


@pytest.mark.parametrize(
    "kernel, twin, least, spread",
    [
        (
            lambda ex, ey, ea, start: discs._join_split(ex, ey, ea, start, BANDS),
            lambda ex, ey, ea, start: ref.join_split(ex, ey, ea, start, BANDS),
            2,
            2.0,
        ),
        # seeds far enough off that the fit runs its bands again
        (occluded._regrown, ref.regrown, 1, 3.0),
    ],
    ids=["join_split", "regrown"],
)
def test_edge_fits_match_their_twins(kernel, twin, least, spread):
    for _ in range(30):
        k = int(RNG.integers(least, 5))
        truth = np.column_stack(
            [RNG.uniform(20, 60, k), RNG.uniform(20, 60, k), RNG.uniform(8, 18, k)]
        )
        ex, ey, ea = _edge_points(truth)
        start = truth + RNG.normal(0, spread, truth.shape)
        got, want = kernel(ex, ey, ea, start), twin(ex, ey, ea, start)
        assert got.shape == want.shape and np.allclose(got, want, atol=1e-6)


def test_coverage_map():
    for _ in range(20):
        h, w = 24, 30
        even = RNG.uniform(0, 255, (h, w, 3)).astype(np.float32)
        cls = RNG.integers(0, len(RGB), (h, w)).astype(np.uint8)
        blob = (RNG.random((h, w)) < 0.3).astype(np.uint8)
        support = np.maximum(blob, (RNG.random((h, w)) < 0.3).astype(np.uint8))
        ring = np.maximum(support, (RNG.random((h, w)) < 0.5).astype(np.uint8))
        c = int(RNG.integers(2, CLASSES.plate_class))  # an object colour
        args = (even, cls, blob, support, ring, c, RGB, 60.0, 0.5, CLASSES.surfaces, 7, 11)
        m, alpha, valid, stats = discs.coverage_map(*args)
        m_ref, alpha_ref, valid_ref, stats_ref = ref.coverage_map(*args)
        assert m == m_ref and np.array_equal(valid, valid_ref)
        assert np.allclose(alpha, alpha_ref, atol=1e-5)
        assert np.allclose(stats, stats_ref, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_one_rows_coverage_sums():
    for _ in range(50):
        pixels = RNG.integers(0, 256, (40, 3), dtype=np.uint8)
        under, colour = RGB[1], RGB[int(RNG.integers(2, len(RGB)))]
        use = np.array([1.0, 1.0, float(RNG.random() < 0.7)])
        args = (pixels, 5, 35, 20.3, 1.05, 2e-4, under, colour - under, use, 60.0)
        got = np.array(discs._row(*args), dtype=float)
        want = np.array(ref.row(*args), dtype=float)
        # single precision and a second-order inverse gain in the kernel
        assert np.allclose(got, want, rtol=1e-3, atol=0.02 * 40)


def fitted_seeds(frame):
    """Perception's markers on ``frame``, as the tracker's seeds ``(x, y, r, class)``."""
    found = perception.perceive(frame, "A")
    names = CLASSES.names
    return np.array(
        [(*o.centroid, o.radius, names.index(o.colour)) for o in found.objects], dtype=float
    )


@pytest.mark.parametrize("k", range(len(FRAMES)))
def test_whole_discs_and_refits_on_real_frames(k):
    frame = FRAMES[k]
    coef = illumination.fit_gain(frame, PALETTE.background)
    g = grid.Grid(frame, coef, RGB, CLASSES.chroma_threshold, CLASSES.dark_threshold, 4)
    args = (frame, coef, RGB, g.count, g.mean, g.box, 4, 10.0, 0.5, CLASSES.surfaces, 60.0)
    got, fallback = discs.whole_discs(*args)
    want, fallback_ref = ref.whole_discs(*args)
    assert np.array_equal(fallback, fallback_ref)
    # (on the course's look a robot's region goes to the general path: its rings)
    assert got.shape == want.shape and len(got) >= (0 if k % 3 == 2 else 3)
    assert np.allclose(got, want, atol=0.02)  # px, for positions and radii
    seeds = fitted_seeds(frame)
    for under in (-1, 1):
        rows = discs.refit_discs(frame, coef, RGB, seeds, 60.0, 0.5, CLASSES.surfaces, under)
        rows_ref = ref.refit_discs(frame, coef, RGB, seeds, 60.0, 0.5, CLASSES.surfaces, under)
        assert rows.shape == (len(seeds), len(discs.FIT_FIELDS))
        assert np.allclose(rows, rows_ref, rtol=1e-3, atol=0.05, equal_nan=True)


def test_a_disc_in_its_own_light_is_whole():
    # a blue disc on a background 5 % darker than the palette's, as the course's shaded
    # background is, and a noisy camera: the light fitted to the background makes the disc
    # 5 % too bright, and noise pushes a tenth of it past the mix test. Measured in its own
    # light (its deep inside's colour) it is whole, and the right size.
    h, w, (cx, cy, r) = 120, 160, (80.3, 60.7, 16.5)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    alpha = np.clip(r + 0.5 - np.hypot(xs - cx, ys - cy), 0, 1)[..., None]
    blue = RGB[CLASSES.names.index("blue")]
    clean = 0.95 * RGB[0] * (1 - alpha) + blue * alpha
    frame = np.clip(clean + np.random.default_rng(3).normal(0, 8, clean.shape), 0, 255)
    frame = frame.round().astype(np.uint8)
    coef = illumination.fit_gain(frame, PALETTE.background)
    assert coef[0] + coef[1] * cx + coef[2] * cy == pytest.approx(0.95, abs=0.01)
    c = CLASSES.names.index("blue")
    seeds = np.array([[cx + 0.4, cy - 0.3, r + 0.5, c]])
    row = discs.refit_discs(frame, coef, RGB, seeds, 30.0, 0.5, CLASSES.surfaces, 0)[0]
    assert row[discs.FIT_HIDDEN] <= discs.WHOLE_HIDDEN * row[discs.FIT_SUPPORT]
    assert math.hypot(row[0] - cx, row[1] - cy) < 0.05
    assert math.sqrt(row[discs.FIT_AREA] / math.pi) == pytest.approx(r, abs=0.1)
    # in the fitted light alone, the same fine pass leaves it partly unexplained
    use, under = np.ones(3), RGB[0]
    plain = discs._moments(frame, coef, row[0], row[1], r + 1.5, 1, under, blue - under, use, 30.0)
    assert plain[3] - plain[4] > 2 * discs.WHOLE_HIDDEN * plain[3]
    want = ref.refit_discs(frame, coef, RGB, seeds, 30.0, 0.5, CLASSES.surfaces, 0)[0]
    assert np.allclose(row, want, rtol=1e-4, atol=1e-3)


def test_refitted_markers_are_checked_whole_again():
    rows = np.zeros((4, len(discs.FIT_FIELDS)))
    seeds = np.column_stack([RNG.uniform(50, 500, 4), RNG.uniform(50, 400, 4), np.full(4, 16.0)])
    rows[:, :2] = seeds[:, :2] + 0.5
    rows[:, discs.FIT_AREA] = math.pi * 16.2**2
    rows[:, discs.FIT_ROUND], rows[:, discs.FIT_SUPPORT], rows[:, discs.FIT_MARKER] = 1.0, 900, 1
    for change in (None, "cut", "hidden", "round", "far", "grown", "not a marker"):
        r = rows.copy()
        if change == "cut":
            r[2, discs.FIT_CUT] = 1
        elif change == "hidden":
            r[1, discs.FIT_HIDDEN] = 900 * discs.WHOLE_HIDDEN + 1  # just over the share
        elif change == "round":
            r[0, discs.FIT_ROUND] = discs.WHOLE_ROUNDNESS + 0.01
        elif change == "far":
            r[3, 0] += 30
        elif change == "grown":
            r[3, discs.FIT_AREA] = math.pi * 18.0**2
        elif change == "not a marker":
            r[0, discs.FIT_MARKER] = 0
        s = seeds.copy()
        want = ref.markers_whole_again(r, s, 12.0)
        assert tracker._markers_whole_again(r, s, 12.0) == want == (change is None)
        assert np.allclose(s[:, :2], r[:, :2]) == want  # whole again: the seeds move


def test_what_lies_under_a_disc():
    for body, plate, ground, dark in RNG.integers(0, 40, (300, 4)):
        for surfaces in (CLASSES.surfaces, np.array([9, -1])):
            for c in (2, CLASSES.ring_class):
                got = discs.what_is_under(body, plate, ground, dark, 0.6, surfaces, c)
                counts = {"body": body, "plate": plate, "ground": ground, "dark": dark}
                assert tuple(got) == ref.what_is_under(counts, 0.6, surfaces, c)


def test_whole_disc_predicate():
    for cut, hidden, support, roundness in RNG.uniform(0, 1, (300, 4)) * [1.5, 20, 1000, 1.1]:
        cut = cut > 1
        assert discs.is_whole_disc(cut, hidden, support, roundness) == ref.is_whole_disc(
            cut, hidden, support, roundness
        )


def test_disc_blending():
    for _ in range(30):
        img = random_frame(50, 60)
        twin = img.copy()
        cx, cy, r = RNG.uniform(-5, 65), RNG.uniform(-5, 55), RNG.uniform(0.3, 25)
        colour = tuple(int(v) for v in RNG.integers(0, 256, 3))
        render_mod._blend_disc(img, cx, cy, r, *colour)
        render_mod.blend_disc_reference(twin, cx, cy, r, *colour)
        assert np.abs(img.astype(int) - twin).max() <= 1  # float32 rounding at x.5
        assert np.mean(img != twin) < 0.002


def test_robot_geometry():
    for _ in range(200):
        x, y, th = RNG.uniform(-50, 700), RNG.uniform(-50, 530), RNG.uniform(-4, 4)
        front, rear, front_lat, rear_lat = RNG.uniform([-2, 76, -2, -2], [3, 82, 2, 2])
        ahead = RNG.choice([0.0, -42.0])
        args = (x, y, th, 70.0, 42.0, ahead, front, rear, front_lat, rear_lat, 17.0, 640, 480, 3)
        fixed, centres, box = render_mod._robot_geometry(*args)
        fixed_ref, centres_ref, box_ref = render_mod.robot_geometry_reference(*args)
        assert np.array_equal(fixed, fixed_ref)
        assert np.allclose(np.array(centres), np.array(centres_ref))
        assert tuple(box) == box_ref


def test_line_of_sight_walk():
    free = disc_free_mask(640, 480, np.array([[320.0, 240.0, 40.0], [150.0, 100.0, 25.0]]))
    for _ in range(300):
        ax, ay, bx, by = RNG.uniform(-10, 650, 4) * [1, 0.75, 1, 0.75]
        margin = float(RNG.choice([0.0, 3.0, 8.0]))
        got = _line_free(free, ax, ay, bx, by, margin)
        assert got == line_free_reference(free, ax, ay, bx, by, margin)


def _by_rows(a: np.ndarray) -> np.ndarray:
    """``a``'s rows in lexicographic order (the kernel and its twin list circles in
    different orders)."""
    return a[np.lexsort(a.T[::-1])]


def test_blobs_grouped_by_cells_are_opencvs_over_the_whole_mask():
    # region_circles labels each colour's mask group by group (cells that no blob spans),
    # the twin over the whole box with OpenCV: the same circles, on random class maps
    # whose discs touch, nearly touch, overlap and are cut by the box
    ring = CLASSES.ring_class
    found = 0
    for _ in range(25):
        h, w = RNG.integers(60, 200, 2)
        ys, xs = np.mgrid[0:h, 0:w] + 0.5
        cls = np.zeros((h, w), np.uint8)
        for _ in range(int(RNG.integers(2, 9))):
            cx, cy, r = RNG.uniform(-10, w + 10), RNG.uniform(-10, h + 10), RNG.uniform(3, 25)
            cls[(xs - cx) ** 2 + (ys - cy) ** 2 < r * r] = RNG.choice([2, 3, ring])
        even = RGB[cls].astype(np.float32) + RNG.normal(0, 4, (h, w, 3)).astype(np.float32)
        cls[RNG.random((h, w)) < 0.01] = perception.UNSEEN
        labels = np.ones((h // 4 + 3, w // 4 + 3), np.int32)
        colours = np.array([2, 3, ring], np.int64)
        args = (
            even, cls, colours, ring, CLASSES.has_role, labels, 1, 8, 4, 4.0, RGB, 30.0,
            perception._RING_BODY, CLASSES.surfaces, (w + 8, h + 4), 4.0,
        )  # fmt: skip
        got, want = occluded.region_circles(*args), ref.region_circles(*args)
        assert got.shape == want.shape  # (the twin fits in numpy: equal to rounding)
        assert np.allclose(_by_rows(got), _by_rows(want), rtol=0, atol=1e-9)
        found += len(got)
    assert found > 50


def test_morphology_is_opencvs():
    ellipse = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    square = np.ones((3, 3), np.uint8)
    # widths within a packed word, at its edges and over several (the carries between words)
    widths = [1, 2, 5, 31, 63, 64, 65, 127, 128, 129, 200]
    for i in range(150):
        h = int(RNG.integers(1, 60))
        w = widths[i % len(widths)] if i < 2 * len(widths) else int(RNG.integers(1, 260))
        mask = (RNG.random((h, w)) < RNG.uniform(0.2, 0.95)).astype(np.uint8)
        for k in (3, 5, 9):
            assert np.array_equal(morphology.dilate(mask, k), ref.dilate(mask, k))
            assert np.array_equal(morphology.erode(mask, k), ref.erode(mask, k))
        assert np.array_equal(
            morphology.close3(mask), cv2.morphologyEx(mask, cv2.MORPH_CLOSE, square)
        )
        assert np.array_equal(
            morphology.open_disc5(mask), cv2.morphologyEx(mask, cv2.MORPH_OPEN, ellipse)
        )
        assert np.array_equal(morphology.unpack(morphology.pack(mask), w), mask)
        values = RNG.integers(0, 3, (h, w)).astype(np.uint8)
        assert np.array_equal(morphology.pack_equal(values, 2), morphology.pack(values == 2))
        dist = morphology.distance(mask)
        assert np.array_equal(dist, ref.distance(mask))  # bit for bit, float32
        assert np.array_equal(morphology.dilate_max5(dist), ref.dilate_max5(dist))


def test_lowest_set_bit():
    for i in range(64):
        above = [int(RNG.integers(0, 2**63)) << 1 for _ in range(3)]  # random higher bits
        for high in [0, *above]:
            assert morphology.lowest_bit(np.uint64((high | 1) << i & (2**64 - 1))) == i
    assert morphology.lowest_bit(np.uint64(2**64 - 1)) == 0
    for _ in range(50):
        v = int(RNG.integers(0, 2**63)) << 1 | int(RNG.integers(0, 2))
        assert morphology.popcount(np.uint64(v)) == bin(v).count("1")
    assert morphology.popcount(np.uint64(0)) == 0
    assert morphology.popcount(np.uint64(2**64 - 1)) == 64


def test_chamfer_distance_closed_forms():
    mask = np.ones((41, 41), np.uint8)
    mask[20, 20] = 0
    dist = morphology.distance(mask)
    assert dist[20, 20] == 0 and dist[20, 27] == pytest.approx(7.0)  # 7 straight steps
    assert dist[23, 23] == pytest.approx(3 * 1.4, rel=1e-6)  # 3 diagonal steps
    assert dist[21, 22] == pytest.approx(2.1969, rel=1e-6)  # one knight's move
    # within 2 % of the Euclidean distance everywhere (Borgefors' bound for 5x5)
    ys, xs = np.mgrid[0:41, 0:41]
    true = np.hypot(xs - 20, ys - 20)
    assert np.all(np.abs(dist - true) <= 0.02 * true + 1e-6)
    assert np.all(morphology.distance(np.ones((3, 4), np.uint8)) == np.finfo(np.float32).max)


def test_seeds_and_edge_points_match_their_twins():
    for i in range(60):  # windows of one, two and three packed words
        size = int(RNG.integers(30, 70)) if i % 4 else int(RNG.integers(120, 150))
        ys, xs = np.mgrid[0:size, 0:size] + 0.5
        alpha = np.zeros((size, size))
        for _ in range(int(RNG.integers(1, 4))):
            cx, cy, r = RNG.uniform(10, size - 10, 2).tolist() + [RNG.uniform(5, 18)]
            alpha = np.maximum(alpha, np.clip(r + 0.5 - np.hypot(xs - cx, ys - cy), 0, 1))
        alpha = (alpha + RNG.normal(0, 0.03, alpha.shape)).clip(0, 1).astype(np.float32)
        valid = RNG.random((size, size)) > 0.05
        blob = (alpha > 0.5).view(np.uint8)
        assert np.array_equal(occluded._seeds(blob, 4.0), ref.seeds(blob, 4.0))
        got, want = occluded._edge_points(alpha, valid, 7, 11), ref.edge_points(alpha, valid, 7, 11)
        assert len(got[0]) > 20 and all(
            np.array_equal(g, v) for g, v in zip(got, want, strict=True)
        )


@pytest.mark.parametrize("k", [6, 7, 8, 9, 10, 11])  # trap and corridor, every style
def test_occluded_discs_match_their_twin_on_real_frames(k, monkeypatch):
    # the general path's compiled kernel, on the regions perception hands it, against the
    # plain twin that labels with OpenCV over the whole box and fits blob by blob in numpy
    # (the same sums in another order: equal to rounding)
    calls = []

    def spy(*args):
        out = occluded.region_circles(*args)
        calls.append((args, out))
        return out

    monkeypatch.setattr(perception, "region_circles", spy)
    perception.perceive(FRAMES[k], "A")
    assert calls and sum(len(out) for _, out in calls) >= 2
    for args, out in calls:
        want = ref.region_circles(*args)
        assert out.shape == want.shape
        assert np.allclose(_by_rows(out), _by_rows(want), rtol=0, atol=1e-9)


def test_the_reference_keeps_its_own_copy_of_the_methods_figures():
    # independent of the module it checks: no import of it, the same figures
    import ast
    import importlib

    tree = ast.parse(open(ref.__file__).read())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
    }
    assert not {m for m in imported if m.startswith("arena_planners.vision")}, imported
    assert "numba" not in imported
    for module, names in ref.COPIED.items():
        theirs = importlib.import_module(f"arena_planners.vision.{module}")
        for name in names:
            want, got = getattr(theirs, name), getattr(ref, name)
            assert np.array_equal(np.asarray(got), np.asarray(want)), f"{module}.{name}"
