"""The course report's controller (section 4): PI on distance, P on heading.

Errors (eq. 4.3-4.5): ``e_p = |ref - p|``, ``e_theta = theta_ref - theta`` with
``theta_ref = atan2(y_ref - y, x_ref - x)``, wrapped to (-pi, pi]. Commands (eq. 4.6-4.7):
``v = kp e_p + ki integral(e_p) dt``, ``w = k_theta e_theta``; wheel speeds from the inverse
kinematics (eq. 4.1-4.2), saturated with the curvature kept.

What this adds, each switchable, so that the robot reaches targets fast without swinging
wide into obstacles:

- ``heading_gate``: ``v`` is scaled by ``(cos e_theta - cos g) / (1 - cos g)``, clipped at
  0, for a gate angle ``g``: a robot facing more than ``g`` away from the target turns in
  place first instead of driving a wide arc (the report's law drives off at full speed
  whatever the heading; ``heading_gate=False`` restores it);
- anti-windup: the integral grows only while the wheels are not saturated, is clamped to
  ``integral_limit``, and is reset whenever the target changes;
- an optional final heading: a target ``(x, y, theta)`` is reached, then turned to;
- ``reverse_within``: a target this near and behind the robot is reached backwards (the
  errors measured from the robot's rear, ``v`` negated): a small step back costs no turn
  (the course's robot turns about its front axle, so a turn swings its tail 120 px wide).

The report writes the same ``k_p`` in eq. 4.6 and 4.7; here they are two gains, since one is
in 1/s (px/s per px) and the other in 1/s (rad/s per rad) only by accident of units.

Default gains come from the step-response sweep in ``benchmarks/control/run.py``: from
standstill to targets 200 px away in 8 directions, the fastest pair (time to within 3 px)
that shows no overshoot and a path at most 1 % longer than the straight line after turning.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners.control.base import Controller, as_target
from arena_planners.control.kinematics import DiffDrive, wrap_angle


class PIController(Controller):
    """Parameters
    ----------
    kp: distance gain, 1/s (eq. 4.6).
    ki: distance integral gain, 1/s^2 (eq. 4.6).
    k_theta: heading gain, 1/s (eq. 4.7).
    tolerance: a target closer than this is reached, px.
    heading_tolerance: the final heading is reached within this, rad.
    heading_gate: slow down while not facing the target (see the module docstring).
    gate_angle: heading error beyond which the robot turns in place, rad.
    integral_limit: clamp of the integral of ``e_p``, px s.
    reverse_within: a target behind the robot and nearer than this is driven to backwards,
        px (0: never).
    wheel_base, max_wheel_speed: the drive's geometry and limit (px, px/s).
    """

    name = "pi"

    def __init__(
        self,
        kp: float = 4.0,
        ki: float = 0.2,
        k_theta: float = 10.0,
        tolerance: float = 1.5,
        heading_tolerance: float = 0.02,
        heading_gate: bool = True,
        gate_angle: float = math.pi / 6,
        integral_limit: float = 50.0,
        reverse_within: float = 0.0,
        wheel_base: float = 121.0,
        max_wheel_speed: float = 100.0,
    ):
        for name, value in (
            ("kp", kp),
            ("k_theta", k_theta),
            ("tolerance", tolerance),
            ("heading_tolerance", heading_tolerance),
        ):
            if not value > 0:
                raise ValueError(f"pi: {name} must be > 0, got {value!r}")
        if ki < 0 or integral_limit < 0:
            raise ValueError("pi: ki and integral_limit must be >= 0")
        self.kp, self.ki, self.k_theta = float(kp), float(ki), float(k_theta)
        self.tolerance, self.heading_tolerance = float(tolerance), float(heading_tolerance)
        if not 0 < gate_angle <= math.pi / 2:
            raise ValueError(f"pi: gate_angle must be in (0, pi/2], got {gate_angle!r}")
        self.heading_gate, self.gate_angle = heading_gate, float(gate_angle)
        self.integral_limit = float(integral_limit)
        if not reverse_within >= 0:
            raise ValueError(f"pi: reverse_within must be >= 0 px, got {reverse_within!r}")
        self.reverse_within = float(reverse_within)
        self.drive = DiffDrive(wheel_base, max_wheel_speed)
        self.wheel_base, self.max_wheel_speed = wheel_base, max_wheel_speed
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0
        self._target: tuple[float, ...] | None = None
        self.reached = False

    def command(self, pose: np.ndarray, target, dt: float) -> tuple[float, float]:
        t = as_target(target)
        if t.ndim != 1:
            raise ValueError("pi: target must be one point (use control.PathFollower for paths)")
        key = tuple(t.tolist())
        if key != self._target:  # a new target: forget the old integral
            self._target, self._integral, self.reached = key, 0.0, False
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        dx, dy = t[0] - x, t[1] - y
        e_p = math.hypot(dx, dy)  # eq. 4.3
        if e_p < self.tolerance or self.reached:
            self._integral = 0.0
            if len(t) == 3:  # turn to the final heading in place
                e_h = wrap_angle(t[2] - theta)
                if abs(e_h) > self.heading_tolerance:
                    return self.drive.inverse(0.0, self.k_theta * e_h)
            self.reached = e_p < 3 * self.tolerance  # hold unless pushed away
            return 0.0, 0.0
        e_theta = wrap_angle(math.atan2(dy, dx) - theta)  # eq. 4.4, 4.5
        backwards = e_p < self.reverse_within and abs(e_theta) > math.pi / 2
        if backwards:  # the same law, seen from the robot's rear
            e_theta = wrap_angle(e_theta + math.pi)
        v = self.kp * e_p + self.ki * self._integral  # eq. 4.6
        w = self.k_theta * e_theta  # eq. 4.7
        if self.heading_gate:
            c = math.cos(self.gate_angle)
            v *= max((math.cos(e_theta) - c) / (1.0 - c), 0.0)
        left, right = self.drive.inverse(-v if backwards else v, w)
        saturated = max(abs(left), abs(right)) >= self.drive.max_wheel_speed * (1 - 1e-9)
        if not saturated:  # anti-windup: integrate only while the wheels have headroom
            self._integral = min(self._integral + e_p * dt, self.integral_limit)
        return left, right
