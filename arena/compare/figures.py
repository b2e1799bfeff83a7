"""Figures drawn over the camera frame: planned paths (``arena plan``)."""

from __future__ import annotations

import cv2
import numpy as np

from planners import Plan, Problem
from vision import Scene

#: distinct RGB colours for overlaid paths
PATH_COLOURS = [
    (214, 39, 40),
    (31, 119, 180),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (23, 190, 207),
    (227, 119, 194),
    (140, 86, 75),
]
_SHIFT = 4


def _pt(x: float, y: float) -> tuple[int, int]:
    return int(round((x - 0.5) * 16)), int(round((y - 0.5) * 16))


def draw_plans(
    frame: np.ndarray, problem: Problem, plans: list[Plan], optimum: float | None = None
) -> np.ndarray:
    """The frame with the inflated obstacles, the C-space bounds, each plan's path and a
    legend of lengths (and their ratio to ``optimum``)."""
    img = frame.copy()
    r = problem.robot_radius
    for x, y, rad in problem.obstacles:
        cv2.circle(img, _pt(x, y), int(round((rad + r) * 16)), (90, 90, 90), 1, cv2.LINE_AA, _SHIFT)
    xmin, ymin, xmax, ymax = problem.cspace_bounds
    cv2.rectangle(img, _pt(xmin, ymin), _pt(xmax, ymax), (120, 120, 120), 1, cv2.LINE_AA, _SHIFT)
    for k, plan in enumerate(plans):
        colour = PATH_COLOURS[k % len(PATH_COLOURS)]
        if len(plan.path) >= 2:
            pts = np.array([_pt(p[0], p[1]) for p in plan.path], dtype=np.int32)
            cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA, _SHIFT)
        if plan.solved:
            text = f"{plan.planner}: {plan.length:.1f} px"
            if optimum:
                text += f" ({plan.length / optimum:.3f} x opt)"
        else:
            text = f"{plan.planner}: {plan.status} ({plan.reason[:40]})"
        cv2.putText(
            img, text, (8, 18 + 18 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA
        )
    for p, colour in ((problem.start, (0, 0, 0)), (problem.goal, (255, 255, 255))):
        cv2.drawMarker(img, (int(p[0]), int(p[1])), colour, cv2.MARKER_CROSS, 14, 2, cv2.LINE_AA)
    return img


_KIND_COLOURS = {
    "own_front": (0, 200, 0),
    "own_rear": (200, 0, 0),
    "enemy_front": (255, 140, 0),
    "enemy_rear": (0, 90, 255),
    "obstacle": (255, 255, 255),
}


def draw_scene(frame: np.ndarray, scene: Scene) -> np.ndarray:
    """The frame with each object's fitted circle, label and kind, and both poses."""
    img = frame.copy()
    for o in scene.objects:
        colour = _KIND_COLOURS.get(o.kind, (255, 255, 255))
        cv2.circle(img, _pt(*o.centroid), int(round(o.radius * 16)), colour, 1, cv2.LINE_AA, _SHIFT)
        cv2.putText(
            img,
            f"{o.label}:{o.kind}",
            (int(o.centroid[0]) + 4, int(o.centroid[1])),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
    for pose, colour in ((scene.self_pose, (0, 160, 0)), (scene.enemy_pose, (200, 60, 0))):
        if pose is not None:
            tip = (pose[0] + 50 * np.cos(pose[2]), pose[1] + 50 * np.sin(pose[2]))
            cv2.arrowedLine(
                img, _pt(pose[0], pose[1]), _pt(*tip), colour, 2, cv2.LINE_AA, _SHIFT, 0.25
            )
    return img


def match_frames(result, spec_name: str = "") -> list[np.ndarray]:
    """The recorded frames of a match with overlays: each side's latest planned path, the
    hider's hiding point, the clock and, on the last frame, the outcome."""
    if not result.frames:
        raise ValueError("the match was played without record=True: no frames to draw")
    step = max(1, (len(result.times) - 1) // max(len(result.frames) - 1, 1))
    out = []
    colours = {"attacker": (214, 39, 40), "hider": (31, 119, 180)}
    for k, frame in enumerate(result.frames):
        last = k == len(result.frames) - 1
        t = result.time if last else result.times[min(k * step, len(result.times) - 1)]
        img = frame.copy()
        for role, colour in colours.items():
            latest = [p for (when, who, p) in result.paths if who == role and when <= t]
            if latest and len(latest[-1]) >= 2:
                pts = np.array([_pt(x, y) for x, y in latest[-1]], dtype=np.int32)
                cv2.polylines(img, [pts], False, colour, 1, cv2.LINE_AA, _SHIFT)
        hides = [p for (when, p) in result.hide_points if when <= t]
        if hides:
            cv2.drawMarker(
                img,
                (int(hides[-1][0]), int(hides[-1][1])),
                colours["hider"],
                cv2.MARKER_TILTED_CROSS,
                12,
                2,
                cv2.LINE_AA,
            )
        label = f"{spec_name}  t = {t:5.2f} s"
        if last:
            label += f"   {result.outcome.upper()} ({result.winner} wins)"
        cv2.putText(img, label, (8, 470), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
        out.append(img)
    return out


def save_gif(frames: list[np.ndarray], path: str, fps: float = 10.0) -> None:
    """Write RGB frames as an animated GIF (Pillow)."""
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write")
    images = [Image.fromarray(f) for f in frames]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        loop=0,
        duration=int(1000 / fps),
        optimize=False,
    )
