"""Two of the report's plots, as Planner Arena shows planners: anytime curves (the best cost
over time, over the exact optimum, median over the problems) and time against quality
(median planning time against median length over the optimum, with their spreads), so that
fast-and-good stands out.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

#: points of the anytime curves' time axis
_GRID = 60


def _series(row: dict) -> list:
    value = row.get("progress")
    return json.loads(value) if isinstance(value, str) else (value or [])


def best_so_far(series: list, grid: np.ndarray) -> np.ndarray:
    """A progress series ``[[t, cost or None], ...]`` as the best cost at each ``grid``
    time (``nan`` before the first solution)."""
    out = np.full(len(grid), np.nan)
    best, k = math.inf, 0
    for i, t in enumerate(grid):
        while k < len(series) and series[k][0] <= t:
            if series[k][1] is not None:
                best = min(best, series[k][1])
            k += 1
        out[i] = best if math.isfinite(best) else np.nan
    return out


def anytime_curves(series: list[tuple[list, float]], grid: np.ndarray) -> dict[str, np.ndarray]:
    """Trials' progress series (each with its optimum) on ``grid``: each trial's best cost
    so far over the optimum (``inf`` until its first solution, so never rising), and over
    the trials at each time the fraction solved, the median and the quartiles (each a cost
    some trial had: ``inf`` while fewer than that share have solved)."""
    curves = np.array([best_so_far(s, grid) / opt for s, opt in series])
    curves = np.where(np.isnan(curves), np.inf, curves)
    q = np.quantile(curves, [0.25, 0.5, 0.75], axis=0, method="inverted_cdf")
    return {
        "solved": np.mean(np.isfinite(curves), axis=0),
        "low": q[0],
        "median": q[1],
        "high": q[2],
    }


def anytime_figure(rows: list[dict], experiment: str, colours: dict | None = None):
    """Per family, each anytime planner's median best cost over the exact optimum against
    time, its interquartile range shaded, and below it the fraction of trials solved;
    ``None`` when no row of ``experiment`` has a progress series."""
    import matplotlib.pyplot as plt

    runs: dict = defaultdict(list)
    for r in rows:
        series = _series(r)
        if r["experiment"] == experiment and r["ok"] and series and r["optimum"]:
            runs[(r["family"], r["planner"])].append((series, r["optimum"]))
    if not runs:
        return None
    families = sorted({f for f, _ in runs})
    end = max(s[-1][0] for group in runs.values() for s, _ in group)
    grid = np.linspace(0.0, end, _GRID)
    colours = colours or {}
    fig, axes = plt.subplots(
        2, len(families), figsize=(4.2 * len(families) + 2.2, 5.6), squeeze=False,
        sharey="row", sharex=True, height_ratios=[2, 1], layout="constrained",
    )  # fmt: skip
    drawn = {}
    for col, family in enumerate(families):
        top, bottom = axes[0, col], axes[1, col]
        for (fam, planner), group in sorted(runs.items()):
            if fam != family:
                continue
            c = anytime_curves(group, grid)
            style = {**colours.get(planner, {}), "markevery": _GRID // 6}
            finite = lambda v: np.where(np.isfinite(v), v, np.nan)  # noqa: E731
            drawn[planner] = top.plot(1e3 * grid, finite(c["median"]), **style)[0]
            top.fill_between(
                1e3 * grid, finite(c["low"]), finite(c["high"]), alpha=0.15,
                color=style.get("color"), linewidth=0,
            )  # fmt: skip
            bottom.plot(1e3 * grid, c["solved"], **style)
        top.set_title(Path(family).name)
        bottom.set_xlabel("time (ms)")
        bottom.set_ylim(-0.03, 1.03)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("best cost / optimum\n(median, IQR shaded)")
    axes[1, 0].set_ylabel("fraction solved")
    fig.legend(drawn.values(), drawn.keys(), loc="outside right upper", fontsize=7)
    return fig


def time_quality_figure(rows: list[dict], experiment: str, colours: dict | None = None):
    """Every planner's median planning time against its median length over the optimum,
    with the interquartile ranges as error bars (solved trials); ``None`` when none."""
    import matplotlib.pyplot as plt

    groups: dict = defaultdict(list)
    for r in rows:
        if r["experiment"] == experiment and r["ok"] and r["solved"] and r["length_ratio"]:
            groups[r["planner"]].append((1e3 * r["time"], r["length_ratio"]))
    if not groups:
        return None
    colours = colours or {}
    fig, ax = plt.subplots(figsize=(8.5, 5), layout="constrained")
    for planner, values in sorted(groups.items()):
        t, q = np.array(values).T
        tq, qq = np.percentile(t, [25, 50, 75]), np.percentile(q, [25, 50, 75])
        ax.errorbar(
            tq[1], qq[1], xerr=[[tq[1] - tq[0]], [tq[2] - tq[1]]],
            yerr=[[qq[1] - qq[0]], [qq[2] - qq[1]]], capsize=3, label=planner,
            linestyle="none", **colours.get(planner, {"marker": "o"}),
        )  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("planning time (ms, median and interquartile range)")
    ax.set_ylabel("length / exact optimum (median and IQR)")
    ax.grid(alpha=0.3)
    fig.legend(loc="outside right upper", fontsize=7)
    return fig
