"""Figures drawn over the camera frame: planned paths (``arena plan`` and the report's path
map), what vision found, match animations."""

from __future__ import annotations

import cv2
import numpy as np

from arena_planners.planners import Plan, Problem
from arena_planners.vision import Scene

_HEX = "d62728 1f77b4 2ca02c 9467bd ff7f0e 17becf e377c2 8c564b bcbd22 000080 800040 006e50"
#: distinct RGB colours for overlaid paths
PATH_COLOURS = [tuple(int(h[i : i + 2], 16) for i in (0, 2, 4)) for h in _HEX.split()]
_LEGEND_WIDTH = 300  # px of white beside a map for its legend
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


def path_map(rows: list[dict], experiment: str) -> np.ndarray | None:
    """The report's path map: per scenario family, the problem where planners differ most
    (the one whose optimum bends most round the obstacles), drawn over its camera frame with
    the obstacles inflated by the robot radius, the exact optimum (a wide white band edged
    in black, under the paths) and every planner's path, and a legend beside the frame; the
    families stacked. ``None`` when no trial of ``experiment`` finished."""
    from arena_planners.arena.game.families import label, scenario
    from arena_planners.arena.game.render import render
    from arena_planners.arena.game.world import World
    from arena_planners.planners import make

    groups: dict = {}
    for r in rows:
        if r["experiment"] == experiment and r["ok"]:
            groups.setdefault((r["family"], r["seed"]), []).append(r)
    if not groups:
        return None

    def bends(rs: list[dict]) -> tuple:
        r0 = rs[0]
        sg = _json(r0["start_goal"])
        solved = sum(1 for r in rs if r["length_ratio"])
        if not sg or not r0["optimum"]:
            return (False, 0.0)
        return (solved >= 0.75 * len(rs), r0["optimum"] / max(np.hypot(*np.subtract(*sg)), 1e-9))

    panels = []
    for family in sorted({f for f, _ in groups}):
        seed, rs = max(
            ((s, rs) for (f, s), rs in groups.items() if f == family), key=lambda x: bends(x[1])
        )
        r0 = rs[0]
        sg, radius = _json(r0["start_goal"]), r0["robot_radius"] or 0.0
        obstacles = np.array(_json(r0["obstacles"]) or [], dtype=float).reshape(-1, 3)
        img = render(World(scenario(family, seed)), seed=0).copy()
        for x, y, rad in obstacles:
            cv2.circle(img, _pt(x, y), int(round((rad + radius) * 16)), (90, 90, 90), 1,
                       cv2.LINE_AA, _SHIFT)  # fmt: skip
        legend = np.full((img.shape[0], _LEGEND_WIDTH, 3), 255, np.uint8)
        lines = [(f"{label(family)}, seed {seed}", (0, 0, 0))]
        if sg:
            problem = Problem(start=sg[0], goal=sg[1], obstacles=obstacles, robot_radius=radius)
            best = make("tangent").plan(problem)
            if best.solved:
                pts = np.array([_pt(p[0], p[1]) for p in best.path], dtype=np.int32)
                # a wide band under the planners' paths: one that runs along the optimum
                # still shows it on either side
                cv2.polylines(img, [pts], False, (0, 0, 0), 9, cv2.LINE_AA, _SHIFT)
                cv2.polylines(img, [pts], False, (255, 255, 255), 6, cv2.LINE_AA, _SHIFT)
                lines.append((f"optimum {best.length:.1f} px (white)", (0, 0, 0)))
        for k, r in enumerate(sorted(rs, key=lambda r: r["planner"])):
            colour = PATH_COLOURS[k % len(PATH_COLOURS)]
            path = np.array(_json(r["path"]) or [], dtype=float).reshape(-1, 2)
            if len(path) >= 2:
                pts = np.array([_pt(p[0], p[1]) for p in path], dtype=np.int32)
                cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA, _SHIFT)
            ratio = f"{r['length_ratio']:.3f} x opt" if r["length_ratio"] else r["status"]
            lines.append((f"{r['planner']}: {ratio}", colour))
        if sg:
            for p, colour in ((sg[0], (0, 0, 0)), (sg[1], (255, 255, 255))):
                cv2.drawMarker(img, (int(p[0]), int(p[1])), colour, cv2.MARKER_CROSS, 14, 2)
        for k, (text, colour) in enumerate(lines):
            cv2.putText(legend, text, (10, 24 + 20 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        colour, 1, cv2.LINE_AA)  # fmt: skip
        panels.append(np.hstack([img, legend]))
        panels.append(np.full((6, panels[-1].shape[1], 3), 255, np.uint8))
    return np.vstack(panels[:-1])


def _json(value):
    import json

    return json.loads(value) if isinstance(value, str) else value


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
