"""Reference colours of everything the camera sees (docs/course.md, "The robot").

The renderer draws with these colours and the perception identifies with them, so a user
who measures their own camera's colours replaces one object and both sides agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field

RGB = tuple[int, int, int]

#: The course's colours. Marker colours are reused by obstacles on purpose.
GREEN: RGB = (71, 180, 134)
RED: RGB = (226, 90, 77)
ORANGE: RGB = (255, 189, 124)
BLUE: RGB = (49, 159, 229)
BLACK: RGB = (43, 44, 45)


def _default_obstacles() -> dict[str, RGB]:
    return {"red": RED, "green": GREEN, "orange": ORANGE, "blue": BLUE, "black": BLACK}


def _default_markers() -> dict[str, tuple[RGB, RGB]]:
    return {"A": (GREEN, RED), "B": (ORANGE, BLUE)}


@dataclass(frozen=True)
class Palette:
    """Colours of the background, the robot bodies (``body`` in the flat drawing,
    ``plate`` in the course's), the dark rings round the course's markers, the markers and
    the obstacles (RGB, 0-255).

    ``markers[team]`` is ``(front, rear)``; ``obstacles`` maps a colour name to its RGB.
    """

    background: RGB = (201, 213, 211)
    body: RGB = (150, 150, 150)
    plate: RGB = (186, 196, 197)
    ring: RGB = (46, 46, 48)
    laser: RGB = GREEN
    markers: dict[str, tuple[RGB, RGB]] = field(default_factory=_default_markers)
    obstacles: dict[str, RGB] = field(default_factory=_default_obstacles)

    def __post_init__(self) -> None:
        for name, rgb in [
            ("background", self.background),
            ("body", self.body),
            ("plate", self.plate),
            ("ring", self.ring),
            ("laser", self.laser),
        ]:
            _check_rgb(name, rgb)
        for team, pair in self.markers.items():
            if len(pair) != 2:
                raise ValueError(f"palette.markers[{team!r}] must be (front, rear), got {pair!r}")
            for part, rgb in zip(("front", "rear"), pair, strict=True):
                _check_rgb(f"markers[{team!r}].{part}", rgb)
        for name, rgb in self.obstacles.items():
            _check_rgb(f"obstacles[{name!r}]", rgb)

    def obstacle(self, name: str) -> RGB:
        """The RGB of the obstacle colour ``name``; a clear error lists the known names."""
        try:
            return self.obstacles[name]
        except KeyError:
            raise ValueError(
                f"unknown obstacle colour {name!r}; known: {sorted(self.obstacles)}"
            ) from None


def _check_rgb(name: str, rgb: object) -> None:
    ok = (
        isinstance(rgb, tuple | list)
        and len(rgb) == 3
        and all(isinstance(c, int) and 0 <= c <= 255 for c in rgb)
    )
    if not ok:
        raise ValueError(f"palette.{name} must be three integers in 0..255, got {rgb!r}")
