"""The small shared leaf: plane geometry and the by-name registry.

Every package may import ``core``; ``core`` imports nothing of the project (numpy only), so
the dependency rule between ``planners``, ``vision``, ``control`` and ``arena`` stands.
"""

from arena_planners.core.registry import Registry

__all__ = ["Registry"]
