"""``tangent``: the exact shortest path for a disc robot among disc obstacles in a box.

Inflate every obstacle by the robot's radius and shrink the box by it; the robot is then a
point. A shortest path is taut: straight segments tangent to the inflated discs, joined by
arcs along them. So the graph whose nodes are the start, the goal and every tangent point
(start/goal-to-disc tangents, and the outer and inner bitangents of every pair of discs),
whose edges are the collision-free tangent segments and the free arcs between neighbouring
tangent points on each disc, holds the shortest path; Dijkstra finds it. The box needs no
nodes of its own: seen from inside it is concave, so a taut path never bends along it; it
only rules out segments and arcs that leave it.

``length`` is exact (arcs counted as arcs). ``path`` discretizes each arc by a polygon
*circumscribing* it (its chords are tangent to the circle), so the returned waypoints are
collision-free under exact segment checks, and at most ``arc_step`` radians apart.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from arena_planners.core.geometry import tangent_angles, wrap_angle
from arena_planners.planners.base import Planner, failed_plan
from arena_planners.planners.collision import TOL, CollisionChecker
from arena_planners.planners.problem import Plan, Problem

TWO_PI = 2 * math.pi


@dataclass
class _Graph:
    points: list[tuple[float, float]]  # node positions
    angle_of: list[float]
    # node -> [(node, length, arc)]; arc is None for a segment, else (disc, signed sweep)
    edges: dict[int, list[tuple[int, float, tuple[int, float] | None]]]


def _forbidden_arcs(
    discs: np.ndarray, bounds: tuple[float, float, float, float]
) -> list[list[tuple[float, float]]]:
    """For each circle, the open angle intervals ``(centre, half_width)`` of its boundary
    that lie inside another disc or outside the box."""
    xmin, ymin, xmax, ymax = bounds
    out = []
    for i, (cx, cy, r) in enumerate(discs):
        forb: list[tuple[float, float]] = []
        for j, (ox, oy, rj) in enumerate(discs):
            if i == j:
                continue
            d = math.hypot(ox - cx, oy - cy)
            if d >= r + rj or d + rj <= r:
                continue  # apart, or j inside i: no part of circle i is inside j
            if d + r <= rj:
                forb.append((0.0, math.pi))  # circle i wholly inside disc j
                continue
            cos_h = (r * r + d * d - rj * rj) / (2 * r * d)
            forb.append((math.atan2(oy - cy, ox - cx), math.acos(max(-1.0, min(1.0, cos_h)))))
        for psi, limit in (
            (0.0, xmax - cx),
            (math.pi, cx - xmin),
            (math.pi / 2, ymax - cy),
            (-math.pi / 2, cy - ymin),
        ):
            m = limit / r
            if m < 1.0:
                forb.append((psi, math.pi if m <= -1.0 else math.acos(m)))
        out.append(forb)
    return out


def _arc_free(a0: float, sweep: float, forbidden: list[tuple[float, float]]) -> bool:
    """Whether the ccw arc from ``a0`` over ``sweep`` misses every forbidden interval."""
    eps = 1e-9
    for psi, h in forbidden:
        if h >= math.pi - eps:
            return False
        f0 = (psi - h - a0) % TWO_PI
        if f0 < sweep - eps or f0 + 2 * h > TWO_PI + eps:
            return False
    return True


def _point_tangents(p: tuple[float, float], discs: np.ndarray) -> list[tuple[int, float]]:
    """(disc, angle) of the tangent points from point ``p`` to each disc."""
    out = []
    for i, (cx, cy, r) in enumerate(discs):
        if math.hypot(p[0] - cx, p[1] - cy) <= r * (1 + 1e-12) + TOL:
            # on the boundary: the point is its own tangent point
            out.append((i, math.atan2(p[1] - cy, p[0] - cx)))
        else:
            phi, g = tangent_angles(p[0], p[1], cx, cy, r)
            out += [(i, phi + g), (i, phi - g)]
    return out


def _bitangents(discs: np.ndarray, i: int) -> list[tuple[int, float, int, float]]:
    """(disc i, angle on i, disc j, angle on j) of every outer and inner bitangent from
    disc ``i`` to the discs after it."""
    out = []
    ci, ri = discs[i, :2], discs[i, 2]
    for j in range(i + 1, len(discs)):
        cj, rj = discs[j, :2], discs[j, 2]
        d = float(np.hypot(*(cj - ci)))
        beta = math.atan2(cj[1] - ci[1], cj[0] - ci[0])
        if d > abs(ri - rj):
            g = math.acos((ri - rj) / d)
            out += [(i, beta + g, j, beta + g), (i, beta - g, j, beta - g)]
        if d > ri + rj:
            g = math.acos((ri + rj) / d)
            out += [(i, beta + g, j, beta + g + math.pi), (i, beta - g, j, beta - g + math.pi)]
    return out


#: segments checked at once between two looks at the clock
_CHUNK = 4096


class TangentGraph(Planner):
    """The exact shortest path (see the module docstring); deterministic, no parameters to
    tune but ``arc_step``, the largest angle between waypoints along an arc (rad)."""

    name = "tangent"

    def __init__(self, arc_step: float = math.radians(5.0)):
        super().__init__("analytic")
        if not 0 < arc_step <= math.pi / 2:
            raise ValueError(f"tangent: arc_step must be in (0, pi/2], got {arc_step}")
        self.arc_step = float(arc_step)

    def _plan(self, problem: Problem) -> Plan:
        checker = self.checker(problem)
        discs = problem.obstacles.copy()
        discs[:, 2] += problem.robot_radius
        start = (float(problem.start[0]), float(problem.start[1]))
        goal = (float(problem.goal[0]), float(problem.goal[1]))
        deadline = time.perf_counter() + problem.time_limit
        graph = self._build([start, goal], discs, checker, deadline)
        if graph is None:
            return failed_plan(
                "timeout",
                f"the tangent graph was not built within the time limit "
                f"({problem.time_limit:g} s for {len(discs)} discs)",
                {},
                collision_checks=checker.checks,
            )
        stats = {
            "nodes": len(graph.points),
            "edges": sum(len(v) for v in graph.edges.values()) // 2,
        }
        checks = checker.checks
        found = _dijkstra(graph, 0, 1)
        if found is None:
            return failed_plan(
                "failed",
                "no path: the goal is not reachable for robot radius "
                f"{problem.robot_radius:g} (the problem is infeasible)",
                stats,
                collision_checks=checks,
            )
        length, steps = found
        path = self._discretize(graph, steps, discs)
        stats["waypoints"] = len(path)
        return Plan(
            solved=True,
            path=path,
            length=length,  # the arcs' own length, not the chords'
            time=0.0,
            status="exact",
            stats=stats,
            collision_checks=checks,
        )

    def reachable(self, problem: Problem, points) -> list[bool]:
        """Which of ``points`` (``(x, y)`` each) the robot can reach from ``problem``'s
        start: each is free and in the start's part of the free space. One graph holds the
        start and every point (each reaches the start through it exactly when its own
        problem's graph joins them: both say whether they share a component of the free
        space), so asking about many points costs about one plan, not one each."""
        checker = self.checker(problem)
        discs = problem.obstacles.copy()
        discs[:, 2] += problem.robot_radius
        xmin, ymin, xmax, ymax = problem.cspace_bounds
        ends, where = [(float(problem.start[0]), float(problem.start[1]))], []
        for x, y in ((float(p[0]), float(p[1])) for p in points):
            inside = xmin <= x <= xmax and ymin <= y <= ymax
            clear = all(math.hypot(x - cx, y - cy) - r >= -1e-9 for cx, cy, r in discs.tolist())
            where.append(len(ends) if inside and clear else -1)
            if inside and clear:
                ends.append((x, y))
        if len(ends) == 1:
            return [False] * len(where)
        graph = self._build(ends, discs, checker, math.inf)
        seen, todo = {0}, [0]
        while todo:
            for v, _, _ in graph.edges[todo.pop()]:
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        return [k >= 0 and k in seen for k in where]

    def _build(
        self, ends: list, discs: np.ndarray, checker: CollisionChecker, deadline: float
    ) -> _Graph | None:
        """The graph of the start ``ends[0]`` and the goals ``ends[1:]`` (one for a plan,
        nodes 0 and 1), or ``None`` when its segments are not all checked by
        ``deadline``."""
        points, angle_of = list(ends), [0.0] * len(ends)
        on_disc: list[list[int]] = [[] for _ in discs]

        def node(i: int, a: float) -> int:
            a = wrap_angle(a)
            cx, cy, r = discs[i]
            points.append((cx + r * math.cos(a), cy + r * math.sin(a)))
            angle_of.append(a)
            on_disc[i].append(len(points) - 1)
            return len(points) - 1

        segments: list[tuple[int, int]] = [(0, k) for k in range(1, len(ends))]
        for k, p in enumerate(ends):
            segments += [(k, node(i, a)) for i, a in _point_tangents(p, discs)]
        step = 0.0  # s: the last step's time; none begins that would end past the deadline
        for i in range(len(discs)):  # n^2 / 2 pairs: a deadline between discs
            t = time.perf_counter()
            if t + step > deadline:
                return None
            segments += [(node(i, ai), node(j, aj)) for i, ai, j, aj in _bitangents(discs, i)]
            step = time.perf_counter() - t

        edges: dict[int, list] = {k: [] for k in range(len(points))}
        pts = np.array(points)
        a_idx = np.array([s[0] for s in segments])
        b_idx = np.array([s[1] for s in segments])
        free = np.empty(len(segments), bool)
        step = 0.0
        for k in range(0, len(segments), _CHUNK):  # the bulk of the work: a deadline between
            t = time.perf_counter()
            if t + step > deadline:
                return None
            part = slice(k, k + _CHUNK)
            free[part] = checker.segments_free(pts[a_idx[part]], pts[b_idx[part]])
            step = time.perf_counter() - t
        for (u, v), ok in zip(segments, free, strict=True):
            if ok:
                w = math.dist(points[u], points[v])
                edges[u].append((v, w, None))
                edges[v].append((u, w, None))

        forbidden = _forbidden_arcs(discs, checker.cspace_bounds)
        for i, ids in enumerate(on_disc):
            if len(ids) < 2:
                continue
            ids = sorted(ids, key=lambda n: angle_of[n])
            for u, v in zip(ids, ids[1:] + ids[:1], strict=True):
                sweep = (angle_of[v] - angle_of[u]) % TWO_PI
                if _arc_free(angle_of[u], sweep, forbidden[i]):
                    w = discs[i, 2] * sweep
                    edges[u].append((v, w, (i, sweep)))
                    edges[v].append((u, w, (i, -sweep)))
        return _Graph(points, angle_of, edges)

    def _discretize(
        self, graph: _Graph, steps: list[tuple[int, tuple[int, float] | None]], discs: np.ndarray
    ) -> np.ndarray:
        """Waypoints of the path: segments as they are, arcs as circumscribed polygons."""
        out = [graph.points[steps[0][0]]]
        for (u, _), (v, arc) in zip(steps, steps[1:], strict=False):
            if arc is not None:
                i, sweep = arc
                cx, cy, r = discs[i]
                k = max(1, math.ceil(abs(sweep) / self.arc_step))
                step = sweep / k
                rr = r / math.cos(step / 2)  # chords tangent to the circle: never inside it
                a0 = graph.angle_of[u]
                for m in range(k):
                    a = a0 + (m + 0.5) * step
                    out.append((cx + rr * math.cos(a), cy + rr * math.sin(a)))
            out.append(graph.points[v])
        return np.array(out)


def _dijkstra(
    graph: _Graph, source: int, target: int
) -> tuple[float, list[tuple[int, tuple[int, float] | None]]] | None:
    """Shortest path as ``(length, [(node, arc taken to reach it), ...])``."""
    dist = {source: 0.0}
    prev: dict[int, tuple[int, tuple[int, float] | None]] = {}
    heap = [(0.0, source)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == target:
            steps = [(u, prev[u][1] if u in prev else None)]
            while steps[-1][0] != source:
                p = prev[steps[-1][0]][0]
                steps.append((p, prev[p][1] if p in prev else None))
            return d, steps[::-1]
        done.add(u)
        for v, w, arc in graph.edges[u]:
            nd = d + w
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                prev[v] = (u, arc)
                heapq.heappush(heap, (nd, v))
    return None
