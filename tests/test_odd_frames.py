"""Vision on frames that are not the camera's: all one colour, noise, stripes, scaled or
cropped frames. It answers with finite, bounded values (or nothing), draws its overlay, and
says what makes the frame odd."""

import cv2
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arena_planners import vision
from arena_planners.arena.cli import main
from arena_planners.arena.compare.figures import draw_scene
from arena_planners.arena.game.render import render, save_png
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.world import World

_CAMERA = render(World(generate("course", 1)), seed=0)


def _frame(kind: str, seed: int, colour: tuple, size: int, scale: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "constant":
        return np.full((480, 640, 3), colour, np.uint8)
    if kind == "noise":
        return rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    if kind == "stripes":
        band = ((np.arange(640) // size) % 2 * 255).astype(np.uint8)
        f = np.tile(band[None, :, None], (480, 1, 3))
        f[..., seed % 3] = colour[0]
        return f
    if kind == "tinted noise":
        return (rng.random((480, 640, 1)) * np.array(colour)).astype(np.uint8)
    if kind == "scaled":
        w, h = max(int(640 * scale), 16), max(int(480 * scale), 16)
        return cv2.resize(_CAMERA, (w, h))
    x0, y0 = size * 3, size * 2  # cropped
    return _CAMERA[y0 : 480 - y0 // 2, x0 : 640 - x0 // 2].copy()


def _check(scene, frame) -> None:
    h, w = frame.shape[:2]
    for x, y, r in scene.obstacles:
        assert np.isfinite([x, y, r]).all() and 0 < r <= max(w, h) / 2
        assert -r <= x <= w + r and -r <= y <= h + r
    for o in scene.objects:
        assert np.isfinite([*o.centroid, o.radius]).all()
    for pose in (scene.self_pose, scene.enemy_pose):
        assert pose is None or np.isfinite(pose).all()
    drawn = draw_scene(frame, scene)  # the overlay always draws
    assert drawn.shape == frame.shape


@settings(
    max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    kind=st.sampled_from(["constant", "noise", "stripes", "tinted noise", "scaled", "cropped"]),
    seed=st.integers(0, 2**16),
    colour=st.tuples(*[st.integers(0, 255)] * 3),
    size=st.integers(1, 48),
    scale=st.floats(0.1, 2.0),
)
def test_odd_frames_give_finite_bounded_answers(kind, seed, colour, size, scale):
    frame = _frame(kind, seed, colour, size, scale)
    _check(vision.perceive(frame), frame)


def test_an_all_black_frame_has_no_giant_obstacle_and_says_why():
    black = np.zeros((480, 640, 3), np.uint8)
    scene = vision.perceive(black)
    assert len(scene.obstacles) == 0 and scene.self_pose is None
    assert any("looks like the arena's floor" in w for w in scene.warnings)
    _check(scene, black)


def test_a_frame_at_another_scale_is_warned_about_and_a_camera_frame_is_not():
    assert vision.perceive(_CAMERA).warnings == ()
    half = cv2.resize(_CAMERA, (320, 240))
    (warning,) = vision.perceive(half).warnings
    assert "the frame is 320 x 240; the camera's is 640 x 480" in warning


def test_arena_see_draws_its_overlay_on_a_black_frame(tmp_path, capsys):
    save_png(np.zeros((480, 640, 3), np.uint8), str(tmp_path / "black.png"))
    overlay = tmp_path / "seen.png"
    assert main(["see", str(tmp_path / "black.png"), "--overlay", str(overlay)]) == 0
    out = capsys.readouterr().out
    assert overlay.is_file() and "warning: only 0% of the frame" in out
