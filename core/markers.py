"""Where a robot's markers sit on it, and the robot's pose from where they are seen.

A robot carries two coloured markers. Its pose point is the axle (what it turns about),
which need not lie on the line through the markers: a sprite may place each marker a
little ahead of or behind where it is meant to be, and to one side, which turns the
marker line from the heading by a small angle. With ``f = (ahead, right)`` the front
marker's offset from the axle in the robot's frame and ``r`` the rear marker's, the robot
at ``(x, y, theta)`` shows them at ``p + R(theta) f`` and ``p + R(theta) r`` (image
coordinates, y down, so "right" is a quarter turn clockwise on screen from the heading).
Seen markers ``F`` and ``B`` give the heading back as the direction of ``F - B`` less the
layout's turn, and the axle as the mean of ``F - R(theta) f`` and ``B - R(theta) r``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from arena_planners.core.defaults import COURSE_MARKERS


@dataclass(frozen=True)
class MarkerLayout:
    """A robot's marker layout, px from the axle: the front marker ``front`` ahead and
    ``front_lateral`` to the robot's right, the rear marker ``rear`` behind and
    ``rear_lateral`` to its right (negative: the other way)."""

    front: float = 0.0
    rear: float = 80.0
    front_lateral: float = 0.0
    rear_lateral: float = 0.0

    def __post_init__(self) -> None:
        for name in ("front", "rear", "front_lateral", "rear_lateral"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"MarkerLayout.{name} must be a finite number, got {value!r}")
        if not self.front + self.rear > 0:
            raise ValueError(
                "a marker layout's front marker must lie ahead of its rear one (front + rear "
                f"> 0), got front {self.front!r}, rear {self.rear!r}"
            )

    @classmethod
    def course(cls, team: str) -> MarkerLayout:
        """The layout of the course's robot of ``team`` (``A`` or ``B``), as its sprite has it."""
        if team not in COURSE_MARKERS:
            raise ValueError(f"the course has robots {sorted(COURSE_MARKERS)}, not {team!r}")
        front, front_lateral, rear, rear_lateral = COURSE_MARKERS[team]
        return cls(front, rear, front_lateral, rear_lateral)

    @classmethod
    def of(cls, spec) -> MarkerLayout:
        """The layout of ``spec``: a :class:`MarkerLayout`, a ``(front, rear)`` pair of
        distances along the body axis, or any object with ``marker_front``,
        ``marker_rear`` (and optionally ``marker_front_lateral``, ``marker_rear_lateral``)
        attributes, such as the arena's ``RobotSpec``."""
        if isinstance(spec, MarkerLayout):
            return spec
        if isinstance(spec, tuple | list):
            if len(spec) != 2:
                raise ValueError(f"marker offsets must be (front, rear), got {spec!r}")
            return cls(float(spec[0]), float(spec[1]))
        try:
            front, rear = spec.marker_front, spec.marker_rear
        except AttributeError:
            raise ValueError(
                "a robot's markers must be given as a MarkerLayout, a (front, rear) pair or an "
                f"object with marker_front and marker_rear (a RobotSpec), got {spec!r}"
            ) from None
        return cls(
            front,
            rear,
            getattr(spec, "marker_front_lateral", 0.0),
            getattr(spec, "marker_rear_lateral", 0.0),
        )

    @property
    def span(self) -> float:
        """Distance between the two markers' centres."""
        return math.hypot(self.front + self.rear, self.front_lateral - self.rear_lateral)

    @property
    def heading_offset(self) -> float:
        """How far the marker line (rear to front) is turned from the heading, rad
        (positive: towards the robot's right)."""
        return math.atan2(self.front_lateral - self.rear_lateral, self.front + self.rear)

    def points(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """Centres of the front and rear markers of a robot at ``pose``."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(th), math.sin(th)
        return (
            np.array([x + self.front * c - self.front_lateral * s,
                      y + self.front * s + self.front_lateral * c]),
            np.array([x - self.rear * c - self.rear_lateral * s,
                      y - self.rear * s + self.rear_lateral * c]),
        )  # fmt: skip

    def pose(self, front, rear) -> np.ndarray:
        """The pose ``(x, y, theta)`` of the robot whose markers are seen at ``front`` and
        ``rear``."""
        fx, fy, rx, ry = float(front[0]), float(front[1]), float(rear[0]), float(rear[1])
        th = math.atan2(fy - ry, fx - rx) - self.heading_offset
        th = math.atan2(math.sin(th), math.cos(th))
        c, s = math.cos(th), math.sin(th)
        # each marker less its offset turned to the heading; the mean of the two
        ax = fx - (self.front * c - self.front_lateral * s)
        ay = fy - (self.front * s + self.front_lateral * c)
        bx = rx - (-self.rear * c - self.rear_lateral * s)
        by = ry - (-self.rear * s + self.rear_lateral * c)
        return np.array([(ax + bx) / 2, (ay + by) / 2, th])


def layouts(specs, teams) -> dict[str, MarkerLayout]:
    """Each of ``teams``' marker layout: ``specs`` maps a team to its robot (anything
    :meth:`MarkerLayout.of` reads) or is one robot for all teams; ``None``: the course's."""
    if specs is None:
        return {t: MarkerLayout.course(t) if t in COURSE_MARKERS else MarkerLayout() for t in teams}
    if isinstance(specs, Mapping):
        missing = [t for t in teams if t not in specs]
        if missing:
            raise ValueError(
                f"specs must give every team's robot; missing {missing} (given {sorted(specs)})"
            )
        return {t: MarkerLayout.of(specs[t]) for t in teams}
    one = MarkerLayout.of(specs)
    return dict.fromkeys(teams, one)
