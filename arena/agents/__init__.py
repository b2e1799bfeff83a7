"""The agents: what a robot does in a match, as one room.

A team's spec (:mod:`.team`), its tactics (:mod:`.tactics`, one module per tactic), its way
to a goal (:mod:`.navigation`), the safety layers that keep its footprint clear
(:mod:`.safety`, over :mod:`.recovery` and :mod:`.manoeuvre`), the hiding geometry
(:mod:`.hiding`, :mod:`.hide_point`) and the running state of one team in a match
(:mod:`.agent`). This package's own import is light; its modules are imported by name.
"""
