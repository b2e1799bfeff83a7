"""Camera frame -> objects, poses, obstacle circles and free-space queries.

A leaf package: it imports none of ``planners``, ``control`` or ``arena``.
"""

from vision.palette import Palette

__all__ = ["Palette"]
