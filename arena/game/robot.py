"""The robot's figures and the command it takes each tick (docs/course.md, "The robot")."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from arena_planners.core.defaults import COURSE_MARKERS
from arena_planners.core.geometry import rectangle_corners
from arena_planners.core.markers import MarkerLayout

TEAMS = ("A", "B")


# The course's servos: pulse widths 1000..2000 us, neutral 1500.
PW_MIN, PW_NEUTRAL, PW_MAX = 1000.0, 1500.0, 2000.0


@dataclass(frozen=True)
class RobotSpec:
    """Geometry and limits of one robot, in px, px/s, rad and rad/s.

    The defaults are the course's robot. The pose point is the axle centre, which the robot
    turns about; it lies at the front marker. The footprint (for collisions and hits) is a
    ``length`` x ``width`` rectangle whose centre lies ``axle_offset`` ahead of the axle
    (negative: behind it; the course's robot reaches from 28 px ahead of its axle to 112 px
    behind it). Markers of radius ``marker_radius`` sit ``marker_front`` ahead of and
    ``marker_rear`` behind the axle, ``marker_front_lateral`` and ``marker_rear_lateral``
    to its right (a sprite's markers are seldom exactly on its centre line), each in a
    dark ring of outer radius ``ring_radius`` (0: no ring); vision turns the markers it sees
    into the axle's pose with this layout (:attr:`markers`).

    :meth:`course` is the course's robot of team ``A`` or ``B`` (the two sprites' markers
    sit differently), :meth:`from_sprite` one measured from a sprite image, :meth:`centred`
    a robot centred on its axle, for comparison.
    """

    wheel_base: float = 121.0
    max_wheel_speed: float = 100.0
    marker_front: float = 0.0
    marker_rear: float = 80.0
    marker_front_lateral: float = 0.0
    marker_rear_lateral: float = 0.0
    marker_radius: float = 16.5
    ring_radius: float = 28.0
    length: float = 140.0
    width: float = 84.0
    axle_offset: float = -42.0
    laser_offset: float = 31.0
    servo_limit: float = math.pi / 2
    servo_slew_rate: float = 3.5
    shots: int = 1
    beam_duration: float = 1.0

    def __post_init__(self) -> None:
        positive = [
            "wheel_base",
            "max_wheel_speed",
            "marker_radius",
            "length",
            "width",
            "servo_limit",
            "servo_slew_rate",
            "beam_duration",
        ]
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"RobotSpec.{name} must be a positive number, got {value!r}")
        finite = [
            "marker_front",
            "marker_rear",
            "marker_front_lateral",
            "marker_rear_lateral",
            "laser_offset",
            "axle_offset",
            "ring_radius",
        ]
        for name in finite:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"RobotSpec.{name} must be a finite number, got {value!r}")
        if not self.marker_front + self.marker_rear > 0:
            raise ValueError(
                "RobotSpec: the front marker must lie ahead of the rear one (marker_front + "
                f"marker_rear > 0), got {self.marker_front!r} and {self.marker_rear!r}"
            )
        if not isinstance(self.shots, int) or self.shots < 0:
            raise ValueError(f"RobotSpec.shots must be an integer >= 0, got {self.shots!r}")
        if self.ring_radius < 0 or (self.ring_radius and self.ring_radius <= self.marker_radius):
            raise ValueError(
                "RobotSpec.ring_radius must be 0 (no ring) or larger than marker_radius, got "
                f"{self.ring_radius!r}"
            )
        if abs(self.laser_offset) > self.circumscribed_radius:
            raise ValueError(
                "RobotSpec.laser_offset must lie on the robot (within its circumscribed "
                f"radius, {self.circumscribed_radius:.1f} px), got {self.laser_offset!r}"
            )

    @classmethod
    def course(cls, team: str, **changes) -> RobotSpec:
        """The course's robot of ``team`` (``A`` or ``B``): the same body, each team's
        markers where its sprite has them (:data:`~core.defaults.COURSE_MARKERS`)."""
        if team not in COURSE_MARKERS:
            raise ValueError(f"the course has robots {sorted(COURSE_MARKERS)}, not {team!r}")
        front, front_lateral, rear, rear_lateral = COURSE_MARKERS[team]
        figures = dict(
            marker_front=front,
            marker_front_lateral=front_lateral,
            marker_rear=rear,
            marker_rear_lateral=rear_lateral,
        )
        return cls(**{**figures, **changes})

    @classmethod
    def from_sprite(cls, path, **changes) -> RobotSpec:
        """A robot whose markers are where a course-style sprite image at ``path`` draws
        them (:func:`~arena.game.sprite_figures.sprite_figures`: the marker discs' centres
        and radii, the dark rings' radius, from the image's centre and its picture-top,
        which faces forward); ``changes`` set the other figures."""
        from arena_planners.arena.game.sprite_figures import sprite_figures

        figures = sprite_figures(path)
        if figures["ring_radius"] and figures["ring_radius"] <= figures["marker_radius"]:
            figures["ring_radius"] = 0.0
        return cls(**{**figures, **changes})

    @classmethod
    def centred(cls, **changes) -> RobotSpec:
        """A robot centred on its axle: a 138 x 82 footprint about it, markers 40 px ahead
        and behind, no rings (the arena's first drawing of the robot)."""
        figures = dict(
            marker_front=40.0,
            marker_rear=40.0,
            marker_radius=15.0,
            ring_radius=0.0,
            length=138.0,
            width=82.0,
            axle_offset=0.0,
        )
        return cls(**{**figures, **changes})

    @cached_property
    def markers(self) -> MarkerLayout:
        """Where the markers sit, as vision takes it."""
        return MarkerLayout(
            self.marker_front, self.marker_rear, self.marker_front_lateral, self.marker_rear_lateral
        )

    @property
    def marker_heading_offset(self) -> float:
        """How far the line from the rear to the front marker is turned from the heading,
        rad (positive: towards the robot's right; the course's robots: 0.016 and 0.006)."""
        return self.markers.heading_offset

    @cached_property
    def circumscribed_radius(self) -> float:
        """Radius of the smallest disc about the axle that holds the footprint: what the
        robot sweeps turning in place (about 119.6 px for the course's robot)."""
        return math.hypot(abs(self.axle_offset) + self.length / 2, self.width / 2)

    @cached_property
    def footprint_dims(self) -> tuple[float, float, float]:
        """``(length, width, axle_offset)``: the footprint, as the collision code takes it."""
        return self.length, self.width, self.axle_offset

    def footprint_centre(self, pose) -> tuple[float, float]:
        """Where the footprint's centre is when the axle is at ``pose``."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        return x + self.axle_offset * math.cos(th), y + self.axle_offset * math.sin(th)

    def corners(self, pose: np.ndarray) -> np.ndarray:
        """The footprint's four corners ``(4, 2)`` at ``pose``, counter-clockwise in the image."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        hl, hw = self.length / 2, self.width / 2
        return np.array(rectangle_corners(x, y, th, hl, hw, self.axle_offset))

    def covering_discs(self, pose, pieces: int = 3, margin: float = 0.0) -> np.ndarray:
        """``(pieces, 3)`` discs ``x, y, r`` whose union holds the footprint at ``pose``
        grown by ``margin`` px: one per equal slice of its length, each through its slice's
        corners. The other robot as the obstacle discs a planner or a guard knows."""
        cx, cy = self.footprint_centre(pose)
        th = float(pose[2])
        c, s = math.cos(th), math.sin(th)
        piece = self.length / pieces
        r = math.hypot(piece / 2, self.width / 2) + margin
        rows = []
        for k in range(pieces):  # (plain floats: asked twice a tick, numpy costs more)
            along = (k + 0.5) * piece - self.length / 2
            rows.append((cx + along * c, cy + along * s, r))
        return np.array(rows, dtype=float).reshape(pieces, 3)

    def marker_points(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres of the front and rear markers at ``pose``."""
        return self.markers.points(pose)

    def laser_point(self, pose: np.ndarray) -> np.ndarray:
        """Where the laser sits at ``pose``."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        return np.array(
            [x + self.laser_offset * math.cos(th), y + self.laser_offset * math.sin(th)]
        )


def course_robots() -> dict[str, RobotSpec]:
    """The course's two robots, by team: what a world and a match play with by default."""
    return {team: RobotSpec.course(team) for team in TEAMS}


@dataclass(frozen=True)
class Command:
    """One tick's input to a robot.

    ``left``/``right`` are wheel ground speeds in px/s (the world saturates them to the
    robot's ``max_wheel_speed``); ``laser_angle`` is the servo's target relative to the body
    axis (saturated to the servo limit, reached at the slew rate); ``fire`` triggers the
    laser on its rising edge.
    """

    left: float = 0.0
    right: float = 0.0
    laser_angle: float = 0.0
    fire: bool = False

    def __post_init__(self) -> None:
        for name in ("left", "right", "laser_angle"):
            value = getattr(self, name)
            if type(value) is float and math.isfinite(value):
                continue  # the common case, checked first: a command is built every tick
            if not (
                isinstance(value, int | float | np.floating | np.integer) and math.isfinite(value)
            ):
                raise ValueError(f"Command.{name} must be a finite number, got {value!r}")

    @classmethod
    def from_pulse_widths(
        cls,
        pw_l: float,
        pw_r: float,
        pw_laser: float,
        laser: bool | int,
        v_max: float = 100.0,
        servo_limit: float = math.pi / 2,
    ) -> Command:
        """Map the course's servo pulse widths (us) to a command.

        ``v = (pw - 1500) / 500 * v_max``; the left wheel's servo is mounted mirrored, so
        ``pw_l = 1000`` and ``pw_r = 2000`` drive straight ahead at full speed. The laser servo
        maps 1000..2000 us to ``-servo_limit..+servo_limit``. Pulses beyond 1000..2000 us
        saturate, as a servo does.
        """
        for name, pw in (("pw_l", pw_l), ("pw_r", pw_r), ("pw_laser", pw_laser)):
            if not math.isfinite(pw):
                raise ValueError(f"{name} must be a finite pulse width in us, got {pw!r}")
        half = (PW_MAX - PW_MIN) / 2

        def unit(pw: float) -> float:
            return (min(max(pw, PW_MIN), PW_MAX) - PW_NEUTRAL) / half

        return cls(
            left=-unit(pw_l) * v_max,
            right=unit(pw_r) * v_max,
            laser_angle=unit(pw_laser) * servo_limit,
            fire=bool(laser),
        )
