"""The report's statistics: pure functions from stored rows to tables (lists of dicts).

Each takes the rows of one table (:meth:`~arena.compare.store.Store.rows`) and returns
plain values; the report's figures and text are drawn from these, and the tests check them
on rows with known answers. The statistics themselves are :mod:`arena.compare.stats`.

The rules, as the report states them:

- **Planners** are ranked by success (valid exact paths over feasible problems), then the
  median length over the exact optimum, then the median planning time. Two neighbours are
  *apart* when a paired test on the problems both met, on the criterion that orders them
  (McNemar's exact test of success; Wilcoxon's signed-rank test of length, or of time),
  rejects at 5 % after Holm's correction over the ranking; planners not apart share a rank.
- **Teams** in matches are ranked by the Kaplan-Meier median time to the hit (attackers:
  sooner first; hiders: later first), then by the hit rate; neighbours are apart when a
  sign test on the matches they played against the same opponent, family and seed
  (who lasted longer) rejects at 5 % after Holm.
"""

from __future__ import annotations

import math
from collections import defaultdict
from itertools import combinations

import numpy as np

from arena_planners.arena.compare import stats
from arena_planners.arena.compare.rows import STAGES


def _median(values) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else math.nan


def _with_interval(key: str, values) -> dict:
    """``{key: median, key_lo: ..., key_hi: ...}``: the median of the finite values and its
    distribution-free 95 % interval."""
    m, lo, hi = stats.median_and_interval(values)
    return {key: m, f"{key}_lo": lo, f"{key}_hi": hi}


def _nan_last(x: float) -> float:
    return math.inf if x is None or math.isnan(x) else x


# --- planning -----------------------------------------------------------------------------


def _valid(r) -> bool:
    """A planning row that counts as a success: a valid exact path on a feasible problem."""
    return bool(r["ok"] and r["feasible"] and r["solved"] and not r["cuts_obstacle"])


def planning_summary(rows: list) -> dict:
    """Per experiment, family and planner: counts, rates and medians with their intervals
    (what the per-family tables show). ``machine_dependent``: planned by the clock, or a
    plan the clock stopped."""
    out: dict = defaultdict(lambda: defaultdict(dict))
    groups: dict = defaultdict(list)
    for r in rows:
        groups[(r["experiment"], r["family"], r["planner"])].append(r)
    for (exp, fam, planner), rs in groups.items():
        feasible = [r for r in rs if r["feasible"]]
        solved = [r for r in feasible if _valid(r)]
        lo, hi = stats.rate_interval(len(solved), len(feasible))
        ratio, ratio_lo, ratio_hi = stats.median_and_interval([r["length_ratio"] for r in solved])
        clock = sum(bool(r.get("clock_bound")) for r in rs)
        out[exp][fam][planner] = {
            "trials": len(rs),
            "feasible": len(feasible),
            "solved": len(solved),
            "failed_trials": sum(not r["ok"] for r in rs),
            "success": len(solved) / len(feasible) if feasible else math.nan,
            "success_lo": lo,
            "success_hi": hi,
            **_with_interval("time_ms", [1e3 * r["time"] for r in rs if r["time"] is not None]),
            "ratio": ratio,
            "ratio_lo": ratio_lo,
            "ratio_hi": ratio_hi,
            **_with_interval(
                "raw_ratio",
                [r.get("raw_length_ratio") for r in solved if r.get("raw_length_ratio")],
            ),
            **_with_interval(
                "checks", [r["collision_checks"] for r in rs if r["collision_checks"]]
            ),
            "cuts": sum(r["cuts_obstacle"] or 0 for r in rs),
            "clock_bound": clock,
            "machine_dependent": clock > 0 or not all(r.get("budget") for r in rs),
        }
    return out


def problems(rows: list) -> dict:
    """Per experiment, the feasible problems ``(family, seed)`` and each planner's row on
    them: ``{experiment: {(family, seed): {planner: row}}}``."""
    out: dict = defaultdict(lambda: defaultdict(dict))
    for r in rows:
        if r["feasible"]:
            out[r["experiment"]][(r["family"], r["seed"])][r["planner"]] = r
    return out


#: decimals a length ratio is compared to: paths as long as the optimum but for floating
#: point (a polyline on a disc's edge, within the collision check's slack) tie with it
SCORE_DECIMALS = 6


def _score(r) -> float:
    """A planner's score on one problem, lower better: its length over the optimum (to
    :data:`SCORE_DECIMALS`), or ``inf`` when it failed."""
    if r is None or not _valid(r):
        return math.inf
    return round(float(r["length_ratio"]), SCORE_DECIMALS)


def _time(r) -> float:
    return float(r["time"]) if r is not None and r["time"] is not None else math.nan


def planning_ranking(rows: list) -> list[dict]:
    """The planners of each experiment over all its feasible problems, best first by the
    module's rule, with intervals, the test that parts each from the next and its rank."""
    table: list[dict] = []
    for exp, probs in problems(rows).items():
        planners = sorted({p for rs in probs.values() for p in rs})
        entries = []
        for p in planners:
            mine = [rs.get(p) for rs in probs.values()]
            solved = [r for r in mine if r is not None and _valid(r)]
            lo, hi = stats.rate_interval(len(solved), len(mine))
            ratio, r_lo, r_hi = stats.median_and_interval([r["length_ratio"] for r in solved])
            t, t_lo, t_hi = stats.median_and_interval([1e3 * _time(r) for r in mine if r])
            clock = sum(bool(r.get("clock_bound")) for r in mine if r)
            budgeted = all(r.get("budget") for r in mine if r)
            entries.append(
                {
                    "experiment": exp, "planner": p, "problems": len(mine),
                    "solved": len(solved), "success": len(solved) / len(mine),
                    "success_lo": lo, "success_hi": hi, "ratio": ratio, "ratio_lo": r_lo,
                    "ratio_hi": r_hi, "time_ms": t, "time_lo": t_lo, "time_hi": t_hi,
                    "clock_bound": clock, "machine_dependent": clock > 0 or not budgeted,
                }
            )  # fmt: skip
        entries.sort(key=lambda e: (-e["success"], _nan_last(e["ratio"]), _nan_last(e["time_ms"])))
        neighbours = zip(entries, entries[1:], strict=False)
        _part(entries, [_planning_test(a, b, probs) for a, b in neighbours])
        table += entries
    return table


def _planning_test(a: dict, b: dict, probs: dict) -> tuple[str, float]:
    """The paired test on the criterion that orders ``a`` before ``b``: ``(what, p)``."""
    pairs = [(rs.get(a["planner"]), rs.get(b["planner"])) for rs in probs.values()]
    if a["solved"] != b["solved"]:
        wins = sum(_valid(x) and not _valid(y) for x, y in pairs if x and y)
        losses = sum(_valid(y) and not _valid(x) for x, y in pairs if x and y)
        return "success", stats.sign_test(wins, losses)  # McNemar's exact test
    both = [(x, y) for x, y in pairs if x and y and _valid(x) and _valid(y)]
    if not (math.isnan(a["ratio"]) or a["ratio"] == b["ratio"]):
        return "length", stats.signed_rank(
            [x["length_ratio"] for x, _ in both], [y["length_ratio"] for _, y in both]
        )
    timed = [(x, y) for x, y in pairs if x and y]
    return "time", stats.signed_rank([_time(x) for x, _ in timed], [_time(y) for _, y in timed])


def _part(entries: list[dict], tests: list[tuple[str, float]]) -> None:
    """Set each entry's ``decided_by``, ``p`` (Holm-adjusted) and ``apart`` from the next
    one, and ``rank``: one more than the last where the one before is apart, else the same."""
    adjusted = stats.holm([p for _, p in tests]) if tests else []
    for e, (what, _), p in zip(entries, tests, adjusted, strict=False):
        e.update(decided_by=what, p=p, apart=p <= stats.ALPHA)
    if entries:
        entries[-1].update(decided_by=None, p=math.nan, apart=False)
    rank = 1
    for i, e in enumerate(entries):
        if i and entries[i - 1]["apart"]:
            rank = i + 1
        e["rank"] = rank


def paired_with_best(rows: list, seed: int = 0, ranked: list[dict] | None = None) -> list[dict]:
    """Every planner against its experiment's best (the first of
    :func:`planning_ranking`) on the same problems: the median of its length over the
    best's (both solved) with its interval, wins / ties / losses by score, McNemar's exact
    p of success, Wilcoxon's p of length and of time, its probability of improving on the
    best, and whether it is apart from the best (the ranking's test on the criterion that
    orders them, Holm-corrected over the experiment's planners). ``ranked``: the rows'
    :func:`planning_ranking`, when the caller has it."""
    ranked = planning_ranking(rows) if ranked is None else ranked
    probs = problems(rows)
    out = []
    for exp in dict.fromkeys(e["experiment"] for e in ranked):
        order = [e["planner"] for e in ranked if e["experiment"] == exp]
        best = order[0]
        for p in order[1:]:
            pairs = [(rs.get(p), rs.get(best)) for rs in probs[exp].values()]
            pairs = [(x, y) for x, y in pairs if x and y]
            sx, sy = (
                np.array([_score(x) for x, _ in pairs]),
                np.array([_score(y) for _, y in pairs]),
            )
            both = [(x, y) for x, y in pairs if _valid(x) and _valid(y)]
            ratio, lo, hi = stats.median_and_interval([x["length"] / y["length"] for x, y in both])
            wins = sum(_valid(x) and not _valid(y) for x, y in pairs)
            losses = sum(_valid(y) and not _valid(x) for x, y in pairs)
            pi, pi_lo, pi_hi = stats.probability_of_improvement(sx, sy, seed=seed)
            mine = next(e for e in ranked if (e["experiment"], e["planner"]) == (exp, p))
            first = next(e for e in ranked if (e["experiment"], e["planner"]) == (exp, best))
            what, p_apart = _planning_test(first, mine, probs[exp])
            out.append(
                {
                    "experiment": exp, "planner": p, "best": best, "problems": len(pairs),
                    "wins": int(np.sum(sx < sy)), "ties": int(np.sum(sx == sy)),
                    "losses": int(np.sum(sx > sy)), "ratio": ratio, "ratio_lo": lo,
                    "ratio_hi": hi, "p_success": stats.sign_test(wins, losses),
                    "p_length": stats.signed_rank(
                        [x["length_ratio"] for x, _ in both], [y["length_ratio"] for _, y in both]
                    ),
                    "p_time": stats.signed_rank(
                        [_time(x) for x, _ in pairs], [_time(y) for _, y in pairs]
                    ),
                    "improvement": pi, "improvement_lo": pi_lo, "improvement_hi": pi_hi,
                    "decided_by": what, "p": p_apart,
                }
            )  # fmt: skip
    for exp in {c["experiment"] for c in out}:
        mine = [c for c in out if c["experiment"] == exp]
        for c, p in zip(mine, stats.holm([c["p"] for c in mine]), strict=True):
            c.update(p_holm=p, apart=p <= stats.ALPHA)
    return out


def planning_friedman(rows: list) -> dict[str, tuple[list[str], stats.Friedman]]:
    """Per experiment, its planners and the Friedman test of their ranks on the problems
    every one of them met (score: length over the optimum, a failure last)."""
    out = {}
    for exp, probs in problems(rows).items():
        planners = sorted({p for rs in probs.values() for p in rs})
        complete = [rs for rs in probs.values() if all(p in rs for p in planners)]
        if len(planners) < 2 or not complete:
            continue
        scores = np.array([[_score(rs[p]) for p in planners] for rs in complete])
        out[exp] = (planners, stats.friedman(scores))
    return out


def improvement_matrix(
    rows: list, ranked: list[dict] | None = None
) -> dict[str, tuple[list[str], np.ndarray]]:
    """Per experiment, its planners (in ranking order) and the probability that the row's
    planner beats the column's on a problem drawn at random from those both met.
    ``ranked``: the rows' :func:`planning_ranking`, when the caller has it."""
    ranked = planning_ranking(rows) if ranked is None else ranked
    probs = problems(rows)
    out = {}
    for exp in dict.fromkeys(e["experiment"] for e in ranked):
        order = [e["planner"] for e in ranked if e["experiment"] == exp]
        m = np.full((len(order), len(order)), math.nan)
        for i, a in enumerate(order):
            for j, b in enumerate(order):
                if i != j:
                    pairs = [(rs[a], rs[b]) for rs in probs[exp].values() if a in rs and b in rs]
                    if pairs:
                        m[i, j] = np.mean(
                            stats.wins([_score(x) for x, _ in pairs], [_score(y) for _, y in pairs])
                        )
        out[exp] = (order, m)
    return out


# --- matches --------------------------------------------------------------------------------


def _duration(r) -> tuple[float, bool]:
    """How long the hider lasted in one match, and whether it was hit then (``False``:
    censored, the match ended without a hit)."""
    if r["hit"]:
        return float(r["time"] if r["time_to_hit"] is None else r["time_to_hit"]), True
    return float(r["time"]), False


def match_summary(rows: list) -> list[dict]:
    """Per pairing: the hit rate, the hider's Kaplan-Meier median time to the hit with its
    interval, the hider's own scores and the counts and costs of the matches."""
    groups: dict = defaultdict(list)
    for r in rows:
        groups[(r["experiment"], r["attacker"], r["hider"])].append(r)
    out = []
    for (exp, a, h), rs in sorted(groups.items()):
        ok = [r for r in rs if r["ok"]]
        k = sum(r["hit"] for r in ok)
        lo, hi = stats.rate_interval(k, len(ok))
        alive = sum(r["winner"] == "hider" for r in ok)
        alive_lo, alive_hi = stats.rate_interval(alive, len(ok))
        timed = [r for r in ok if r["time"] is not None]
        km = stats.survival(*zip(*map(_duration, timed), strict=True)) if timed else None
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
                # Kaplan-Meier: the median time to the hit, a match without one censored
                "km_median": km.median if km else math.nan,
                "km_lo": km.median_low if km else math.nan,
                "km_hi": km.median_high if km else math.nan,
                "survival_curve": km,
                # the hider's scores: the matches it won (no hit by the time limit, or the
                # attacker out of the image first) and how long each lasted
                "survived": alive,
                "survival": alive / len(ok) if ok else math.nan,
                "survival_lo": alive_lo,
                "survival_hi": alive_hi,
                **_with_interval("time_survived", [r["time"] for r in ok if r["time"] is not None]),
                "recoveries": sum(r["recoveries"] or 0 for r in ok),
                "planned_manoeuvres": sum(r["planned_manoeuvres"] or 0 for r in ok),
                **_with_interval(
                    "mpc_median_ms", [r["mpc_median_ms"] for r in ok if r["mpc_median_ms"]]
                ),
                "collisions": sum(r["collisions"] or 0 for r in ok),
                "out_of_bounds": sum(r["out_of_bounds"] or 0 for r in ok),
                **_with_interval(
                    "ms_per_tick", [sum(r[f"ms_{s}"] or 0 for s in STAGES) for r in ok]
                ),
            }
        )
    return out


_OTHER = {"attacker": "hider", "hider": "attacker"}


def _played(rows: list, side: str) -> dict:
    """``{(experiment, team): {(opponent, family, seed): row}}`` over the matches played."""
    out: dict = defaultdict(dict)
    for r in rows:
        if r["ok"] and r["time"] is not None:
            key = (r[_OTHER[side]], r.get("family"), r.get("seed"))
            out[(r["experiment"], r[side])][key] = r
    return out


def _longer(x, y) -> int:
    """+1 when the hider of match ``x`` lasted longer than that of ``y``, -1 when shorter,
    0 when they tie or censoring hides which (both unhit, or one unhit before the other's
    hit)."""
    (tx, ex), (ty, ey) = _duration(x), _duration(y)
    if ex and ey:
        return (tx > ty) - (tx < ty)
    if ex and not ey:
        return -1 if ty > tx else 0
    if ey and not ex:
        return 1 if tx > ty else 0
    return 0


def _compare_teams(side: str, a: dict, b: dict) -> dict:
    """Team ``a`` against ``b`` (their matches by opponent, family and seed): wins, ties
    and losses on the same starts (for an attacker, the sooner hit wins), the sign test's
    p, and the log-rank test of their times to the hit."""
    shared = sorted(set(a) & set(b), key=str)
    sign = 1 if side == "hider" else -1
    verdicts = [sign * _longer(a[k], b[k]) for k in shared]
    wins, losses = verdicts.count(1), verdicts.count(-1)
    da, ea = zip(*map(_duration, a.values()), strict=True) if a else ((), ())
    db, eb = zip(*map(_duration, b.values()), strict=True) if b else ((), ())
    chi2, p_lr = stats.logrank(da, ea, db, eb)
    return {
        "paired": len(shared), "wins": wins, "ties": len(shared) - wins - losses,
        "losses": losses, "p": stats.sign_test(wins, losses), "logrank": chi2,
        "p_logrank": p_lr,
    }  # fmt: skip


def match_ranking(rows: list, side: str) -> list[dict]:
    """The teams of one ``side`` (``"attacker"`` or ``"hider"``) of each experiment over
    all their opponents, best first by the module's rule: the Kaplan-Meier median time to
    the hit with its interval, the hit rate (for a hider, the survival rate) with its
    Wilson interval, and ``apart`` / ``rank`` from the paired sign test with the next."""
    played = _played(rows, side)
    table: dict[str, list[dict]] = defaultdict(list)
    for (exp, team), matches in played.items():
        rs = list(matches.values())
        k = sum(r["hit"] for r in rs) if side == "attacker" else sum(
            r["winner"] == "hider" for r in rs
        )  # fmt: skip
        lo, hi = stats.rate_interval(k, len(rs))
        km = stats.survival(*zip(*map(_duration, rs), strict=True))
        table[exp].append(
            {
                "experiment": exp, "team": team, "matches": len(rs), "wins": k,
                "rate": k / len(rs), "lo": lo, "hi": hi, "time": km.median,
                "time_lo": km.median_low, "time_hi": km.median_high,
            }
        )  # fmt: skip
    out = []
    for exp in sorted(table):
        entries = table[exp]
        if side == "attacker":  # sooner hits first, then more of them
            entries.sort(key=lambda t: (_nan_last(t["time"]), -t["rate"]))
        else:  # hit later first, then surviving more often
            entries.sort(key=lambda t: (-_nan_last(t["time"]), -t["rate"]))
        tests = []
        for a, b in zip(entries, entries[1:], strict=False):
            c = _compare_teams(side, played[(exp, a["team"])], played[(exp, b["team"])])
            a["against_next"] = c
            tests.append(("time to hit", c["p"]))
        _part(entries, tests)
        out += entries
    return out


def team_pairs(rows: list, side: str) -> list[dict]:
    """Every pair of teams of one side in each experiment, on the matches they played
    against the same opponent, family and seed: wins / ties / losses, the sign test's p
    (Holm-adjusted over the experiment's pairs), the log-rank test, and the verdict."""
    played = _played(rows, side)
    teams: dict[str, list[str]] = defaultdict(list)
    for exp, team in sorted(played):
        teams[exp].append(team)
    out = []
    for exp, names in teams.items():
        pairs = [
            {"experiment": exp, "side": side, "a": a, "b": b,
             **_compare_teams(side, played[(exp, a)], played[(exp, b)])}
            for a, b in combinations(names, 2)
        ]  # fmt: skip
        for pair, p in zip(pairs, stats.holm([q["p"] for q in pairs]), strict=True):
            pair["p_holm"] = p
            pair["apart"] = p <= stats.ALPHA
            if not pair["apart"]:
                pair["verdict"] = "cannot tell apart"
            else:
                better = pair["a"] if pair["wins"] > pair["losses"] else pair["b"]
                pair["verdict"] = f"{better} better"
        out += pairs
    return out
