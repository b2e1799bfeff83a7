"""Kinematics, controllers and path following for a differential-drive robot.

    >>> import control
    >>> pi = control.make("pi")
    >>> left, right = pi.command(pose=(100, 100, 0.0), target=(300, 120), dt=1 / 30)

A leaf package: it imports none of ``planners``, ``vision`` or ``arena``.
"""

from control.base import CONTROLLERS, Controller, available, make, parameters, register
from control.kinematics import DiffDrive, body_twist, integrate, integrate_twist, wrap_angle
from control.laser import aim_laser
from control.mpc import MPC
from control.path_follower import PathFollower
from control.pi import PIController
from control.two_way_follower import TwoWayFollower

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
