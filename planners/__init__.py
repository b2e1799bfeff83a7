"""Path planners behind one interface, with collision checking on disc obstacles.

A leaf package: it imports none of ``vision``, ``control`` or ``arena``.
"""
