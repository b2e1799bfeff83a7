"""Kinematics, controllers and path following for a differential-drive robot.

    >>> from arena_planners import control
    >>> pi = control.make("pi")
    >>> left, right = pi.command(pose=(100, 100, 0.0), target=(300, 120), dt=1 / 30)

A leaf package: it imports none of ``planners``, ``vision`` or ``arena``.
"""

from arena_planners.control.base import (
    CONTROLLERS,
    Controller,
    available,
    make,
    parameters,
    register,
)
from arena_planners.control.kinematics import (
    DiffDrive,
    body_twist,
    integrate,
    integrate_twist,
    wrap_angle,
)
from arena_planners.control.laser import aim_laser
from arena_planners.control.mpc import MPC
from arena_planners.control.path_follower import PathFollower
from arena_planners.control.pi import PIController
from arena_planners.control.two_way_follower import TwoWayFollower

register("pi", PIController)
register("mpc", MPC)

__all__ = [
    "CONTROLLERS",
    "MPC",
    "Controller",
    "DiffDrive",
    "PIController",
    "PathFollower",
    "TwoWayFollower",
    "aim_laser",
    "available",
    "body_twist",
    "integrate",
    "integrate_twist",
    "make",
    "parameters",
    "register",
    "wrap_angle",
]
