"""Camera frame -> objects, poses, obstacle circles and free-space queries.

    >>> from arena_planners import vision
    >>> scene = vision.perceive(frame, team="A")        # frame: (H, W, 3) uint8 RGB
    >>> scene.self_pose, scene.enemy_pose, scene.obstacles, scene.is_free(100, 100)
    >>> tracker = vision.Tracker(team="A")                # over a video: faster
    >>> scene = tracker.track(frame)

A leaf package: it imports none of ``planners``, ``control`` or ``arena``.
"""

import sys

from arena_planners.core import kernel_cache as _kernel_cache
from arena_planners.core.markers import MarkerLayout
from arena_planners.vision.palette import Palette
from arena_planners.vision.perception import perceive
from arena_planners.vision.scene import KINDS, Scene, SceneObject
from arena_planners.vision.tracker import Tracker

# numba's cache does not see a change in a kernel's callees in other files: drop this
# package's cached kernels whenever any of its sources changed
_kernel_cache.refresh(sys.modules[__name__])

__all__ = ["KINDS", "MarkerLayout", "Palette", "Scene", "SceneObject", "Tracker", "perceive"]
