"""The report's statistics: pure functions from stored rows to summaries and rankings.

Each takes the rows of one table (:meth:`~arena.compare.store.Store.rows`) and returns
plain values; the report's figures and its text are drawn from these, and the tests check
them on rows with known answers.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from arena_planners.arena.compare import metrics
from arena_planners.arena.compare.rows import STAGES


def _median(values) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else math.nan


def planning_summary(rows: list[dict]) -> dict:
    """Per experiment, family and planner: counts and medians (what the tables show)."""
    out: dict = defaultdict(lambda: defaultdict(dict))
    groups: dict = defaultdict(list)
    for r in rows:
        groups[(r["experiment"], r["family"], r["planner"])].append(r)
    for (exp, fam, planner), rs in groups.items():
        feasible = [r for r in rs if r["feasible"]]
        solved = [r for r in feasible if r["solved"] and not r["cuts_obstacle"]]
        out[exp][fam][planner] = {
            "trials": len(rs),
            "feasible": len(feasible),
            "failed_trials": sum(not r["ok"] for r in rs),
            "success": len(solved) / len(feasible) if feasible else math.nan,
            "time_ms": _median([1e3 * r["time"] for r in rs if r["time"] is not None]),
            "ratio": _median([r["length_ratio"] for r in solved]),
            "raw_ratio": _median(
                [r.get("raw_length_ratio") for r in solved if r.get("raw_length_ratio")]
            ),
            "checks": _median([r["collision_checks"] for r in rs if r["collision_checks"]]),
            "cuts": sum(r["cuts_obstacle"] or 0 for r in rs),
        }
    return out


def ranking(summary: dict) -> list[tuple[str, float, float, float]]:
    """Planners over all families: mean success, median length ratio, median time; best
    first (success, then length, then time)."""
    per: dict = defaultdict(lambda: {"success": [], "ratio": [], "time": []})
    for fams in summary.values():
        for planners in fams.values():
            for p, s in planners.items():
                if not math.isnan(s["success"]):
                    per[p]["success"].append(s["success"])
                per[p]["ratio"].append(s["ratio"])
                per[p]["time"].append(s["time_ms"])
    table = [
        (
            p,
            float(np.mean(v["success"])) if v["success"] else math.nan,
            _median(v["ratio"]),
            _median(v["time"]),
        )
        for p, v in per.items()
    ]
    return sorted(
        table,
        key=lambda t: (
            -(t[1] if not math.isnan(t[1]) else -1),
            t[2] if not math.isnan(t[2]) else math.inf,
            t[3],
        ),
    )


def match_ranking(rows: list[dict], side: str) -> list[dict]:
    """The teams of one ``side`` (``"attacker"`` or ``"hider"``) of each experiment, over
    all their opponents, best first: the attackers by hit rate, then the sooner median time
    to hit; the hiders by survival rate, then the longer median time survived. Each with
    its 95 % Wilson interval, the median's distribution-free interval
    (:func:`metrics.median_interval`), and whether its rate's interval and the next one's
    are disjoint (the ranking between them is not down to chance)."""
    groups: dict = defaultdict(list)
    for r in rows:
        if r["ok"]:
            groups[(r["experiment"], r[side])].append(r)
    table = []
    for (exp, team), rs in groups.items():
        if side == "attacker":
            k = sum(r["hit"] for r in rs)
            times = [r["time_to_hit"] for r in rs if r["hit"]]
        else:
            k = sum(r["winner"] == "hider" for r in rs)
            times = [r["time"] for r in rs if r["time"] is not None]
        lo, hi = metrics.wilson(k, len(rs))
        t_lo, t_hi = metrics.median_interval(times)
        table.append(
            {
                "experiment": exp, "team": team, "matches": len(rs), "wins": k,
                "rate": k / len(rs), "lo": lo, "hi": hi, "time": _median(times),
                "time_lo": t_lo, "time_hi": t_hi,
            }
        )  # fmt: skip
    sign = 1.0 if side == "attacker" else -1.0  # sooner hits, longer survival first
    table.sort(key=lambda t: (t["experiment"], -t["rate"], _nan_last(sign * t["time"])))
    for a, b in zip(table, table[1:], strict=False):
        a["apart"] = a["experiment"] == b["experiment"] and (a["lo"] > b["hi"] or b["lo"] > a["hi"])
    if table:
        table[-1]["apart"] = False
    return table


def _nan_last(x: float) -> float:
    return math.inf if x is None or math.isnan(x) else x


def match_summary(rows: list[dict]) -> list[dict]:
    groups: dict = defaultdict(list)
    for r in rows:
        groups[(r["experiment"], r["attacker"], r["hider"])].append(r)
    out = []
    for (exp, a, h), rs in sorted(groups.items()):
        ok = [r for r in rs if r["ok"]]
        k = sum(r["hit"] for r in ok)
        lo, hi = metrics.wilson(k, len(ok))
        alive = sum(r["winner"] == "hider" for r in ok)
        alive_lo, alive_hi = metrics.wilson(alive, len(ok))
        out.append(
            {
                "experiment": exp,
                "attacker": a,
                "hider": h,
                "matches": len(rs),
                # the matches that ran to an outcome (the rest failed as trials)
                "played": len(ok),
                "failed_trials": len(rs) - len(ok),
                "hits": k,
                "rate": k / len(ok) if ok else math.nan,
                "lo": lo,
                "hi": hi,
                "time_to_hit": _median([r["time_to_hit"] for r in ok if r["hit"]]),
                # the hider's scores: the matches it won (no hit by the time limit, or the
                # attacker out of the image first) and how long each lasted
                "survived": alive,
                "survival": alive / len(ok) if ok else math.nan,
                "survival_lo": alive_lo,
                "survival_hi": alive_hi,
                "time_survived": _median([r["time"] for r in ok if r["time"] is not None]),
                "recoveries": sum(r["recoveries"] or 0 for r in ok),
                "planned_manoeuvres": sum(r["planned_manoeuvres"] or 0 for r in ok),
                "mpc_median_ms": _median([r["mpc_median_ms"] for r in ok if r["mpc_median_ms"]]),
                "collisions": sum(r["collisions"] or 0 for r in ok),
                "out_of_bounds": sum(r["out_of_bounds"] or 0 for r in ok),
                "ms_per_tick": _median([sum(r[f"ms_{s}"] or 0 for s in STAGES) for r in ok]),
            }
        )
    return out
