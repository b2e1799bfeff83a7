"""Kinematics, controllers and path following for a differential-drive robot.

A leaf package: it imports none of ``planners``, ``vision`` or ``arena``.
"""

from control.kinematics import body_twist, integrate, integrate_twist, wrap_angle

__all__ = ["body_twist", "integrate", "integrate_twist", "wrap_angle"]
