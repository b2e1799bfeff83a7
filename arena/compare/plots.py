"""Two of the report's plots, as Planner Arena shows planners: anytime curves (the best cost
over time, over the exact optimum, median over the problems) and time against quality
(median planning time against median length over the optimum, with their spreads), so that
fast-and-good stands out.
"""

from __future__ import annotations

import json
import math
import warnings
from collections import defaultdict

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


def anytime_figure(rows: list[dict], experiment: str):
    """Per family, each anytime planner's median best cost over the exact optimum against
    time (drawn where at least half its problems have a solution); ``None`` when no row of
    ``experiment`` has a progress series."""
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
    fig, axes = plt.subplots(
        1, len(families), figsize=(4.2 * len(families), 3.6), squeeze=False, sharey=True
    )
    for ax, family in zip(axes[0], families, strict=True):
        for (fam, planner), group in sorted(runs.items()):
            if fam != family:
                continue
            curves = np.array([best_so_far(s, grid) / opt for s, opt in group])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # times none has solved
                solved = np.mean(np.isfinite(curves), axis=0)
                median = np.where(solved >= 0.5, np.nanmedian(curves, axis=0), np.nan)
            ax.plot(1e3 * grid, median, label=planner)
        ax.set_title(family)
        ax.set_xlabel("time (ms)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("best cost / exact optimum (median)")
    axes[0, -1].legend(fontsize=7, loc="upper right")
    return fig


def time_quality_figure(rows: list[dict], experiment: str):
    """Every planner's median planning time against its median length over the optimum,
    with the interquartile ranges as error bars (solved trials); ``None`` when none."""
    import matplotlib.pyplot as plt

    groups: dict = defaultdict(list)
    for r in rows:
        if r["experiment"] == experiment and r["ok"] and r["solved"] and r["length_ratio"]:
            groups[r["planner"]].append((1e3 * r["time"], r["length_ratio"]))
    if not groups:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for planner, values in sorted(groups.items()):
        t, q = np.array(values).T
        tq, qq = np.percentile(t, [25, 50, 75]), np.percentile(q, [25, 50, 75])
        ax.errorbar(
            tq[1], qq[1], xerr=[[tq[1] - tq[0]], [tq[2] - tq[1]]],
            yerr=[[qq[1] - qq[0]], [qq[2] - qq[1]]], fmt="o", capsize=3, label=planner,
        )  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("planning time (ms, median and interquartile range)")
    ax.set_ylabel("length / exact optimum (median and IQR)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, bbox_to_anchor=(1.02, 1), loc="upper left")
    return fig
