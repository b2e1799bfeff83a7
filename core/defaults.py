"""The course's figures that every package defaults to, each named once."""

#: px: the course camera's image, width x height
IMAGE_SIZE: tuple[int, int] = (640, 480)
#: the whole image as a rectangle ``(x0, y0, x1, y1)``: a planning problem's default bounds
IMAGE_RECT: tuple[float, float, float, float] = (0.0, 0.0, 640.0, 480.0)
#: px: the disc a planner inflates the obstacles by when a team or an experiment says
#: nothing else (the course robot's half-width and a margin; its circumscribed disc about
#: the axle is 120 px, which leaves little room)
ROBOT_RADIUS: float = 45.0
