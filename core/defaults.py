"""The course's figures that every package defaults to, each named once."""

#: px: the course camera's image, width x height
IMAGE_SIZE: tuple[int, int] = (640, 480)
#: the whole image as a rectangle ``(x0, y0, x1, y1)``: a planning problem's default bounds
IMAGE_RECT: tuple[float, float, float, float] = (0.0, 0.0, 640.0, 480.0)
#: px: the disc a planner inflates the obstacles by when a team or an experiment says
#: nothing else (the course robot's half-width and a margin; its circumscribed disc about
#: the axle is 120 px, which leaves little room)
ROBOT_RADIUS: float = 45.0
#: px: where each course robot's two markers sit on its sprite, measured from the axle:
#: ``(front ahead, front to the right, rear behind, rear to the right)``, as
#: ``RobotSpec.from_sprite`` measures them on the course's ``robot_A.bmp`` and
#: ``robot_B.bmp``. The course draws the two teams' sprites a little differently (team A's
#: front marker about 1.1 px behind the axle, team B's 2.0 px ahead and 0.5 px to the right;
#: their marker lines turned 0.016 and 0.006 rad from the heading), so each has its own.
COURSE_MARKERS: dict[str, tuple[float, float, float, float]] = {
    "A": (-1.09, 0.05, 81.43, -1.20),
    "B": (1.98, 0.52, 77.25, 0.03),
}
