"""The report's figures, drawn with matplotlib from the rows and their summaries
(:mod:`arena.compare.summaries`), each written as a PNG into the report's ``figures/``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arena_planners.arena.compare.paths import output_path
from arena_planners.arena.compare.plots import anytime_figure, time_quality_figure


def planning_figures(rows: list[dict], summary: dict, folder: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    figs: dict[str, Path] = {}
    for exp, fams in summary.items():
        planners = sorted({p for f in fams.values() for p in f})
        for metric, label, log in (
            ("time", "planning time (ms)", True),
            ("length_ratio", "length / exact optimum", False),
        ):
            fig, axes = plt.subplots(1, len(fams), figsize=(4.2 * len(fams), 4.2), squeeze=False)
            for ax, fam in zip(axes[0], sorted(fams), strict=True):
                data = []
                for p in planners:
                    v = [
                        r[metric] * (1e3 if metric == "time" else 1)
                        for r in rows
                        if r["experiment"] == exp
                        and r["family"] == fam
                        and r["planner"] == p
                        and r[metric] is not None
                        and (metric == "time" or r["solved"])
                    ]
                    data.append(v or [math.nan])
                ax.boxplot(data, orientation="horizontal", tick_labels=planners)
                ax.set_title(fam)
                ax.set_xlabel(label)
                if log:
                    ax.set_xscale("log")
                ax.grid(alpha=0.3)
            figs[f"{exp}-{metric}"] = _save(fig, output_path(folder, f"{exp}-{metric}", ".png"))
        fig, ax = plt.subplots(figsize=(8, 0.35 * len(planners) + 1.5))
        width = 0.8 / max(len(fams), 1)
        for i, fam in enumerate(sorted(fams)):
            vals = [fams[fam].get(p, {}).get("success", math.nan) for p in planners]
            ax.barh(np.arange(len(planners)) + i * width, vals, height=width, label=fam)
        ax.set_yticks(np.arange(len(planners)) + 0.4 - width / 2, planners)
        ax.set_xlabel("success rate (valid exact paths / feasible problems)")
        ax.set_xlim(0, 1.05)
        ax.legend(fontsize=8)
        figs[f"{exp}-success"] = _save(fig, output_path(folder, f"{exp}-success", ".png"))
        for key, draw in (("anytime", anytime_figure), ("quality", time_quality_figure)):
            fig = draw(rows, exp)
            if fig is not None:
                figs[f"{exp}-{key}"] = _save(fig, output_path(folder, f"{exp}-{key}", ".png"))
        drawn = _map(rows, exp, folder)
        if drawn is not None:
            figs[f"{exp}-map"] = drawn
    return figs


def match_figure(rows: list[dict], ms: list[dict], folder: Path) -> Path:
    """Per pairing (``ms``: :func:`match_summary` of ``rows``): the hit rate with its 95 %
    Wilson interval, the times to hit, and the collisions per match."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    labels = [f"{m['attacker']} v {m['hider']}" for m in ms]
    y = np.arange(len(ms))
    fig, axes = plt.subplots(1, 3, figsize=(13, 0.4 * len(ms) + 1.8), sharey=True)
    rate = np.array([m["rate"] for m in ms], float)
    lo = np.clip(rate - np.array([m["lo"] for m in ms], float), 0, None)  # never below 0
    hi = np.clip(np.array([m["hi"] for m in ms], float) - rate, 0, None)
    axes[0].errorbar(np.nan_to_num(rate), y, xerr=np.nan_to_num([lo, hi]), fmt="o", capsize=3)
    axes[0].set_xlim(-0.02, 1.02)
    axes[0].set_xlabel("hit rate (95 % Wilson interval)")
    times = []
    for m in ms:
        t = [
            r["time_to_hit"]
            for r in rows
            if r["ok"]
            and r["hit"]
            and r["time_to_hit"] is not None
            and (r["experiment"], r["attacker"], r["hider"])
            == (m["experiment"], m["attacker"], m["hider"])
        ]
        times.append(t or [math.nan])
    axes[1].boxplot(times, orientation="horizontal", positions=y)
    axes[1].set_xlabel("time to hit (s)")
    per_match = [m["collisions"] / max(m["played"], 1) for m in ms]
    axes[2].barh(y, per_match)
    axes[2].set_xlabel("collisions per match")
    axes[0].set_yticks(y, labels)
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, output_path(folder, "matches", ".png"))


def _save(fig, path: Path) -> Path:
    """Write a figure as PNG and free it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _map(rows: list[dict], exp: str, folder: Path) -> Path | None:
    """The path map (:func:`arena.compare.figures.path_map`) as a PNG in ``folder``."""
    from arena_planners.arena.compare.figures import path_map
    from arena_planners.arena.game.render import save_png

    img = path_map(rows, exp)
    if img is None:  # every trial of the experiment failed: nothing to draw
        return None
    path = output_path(folder, f"{exp}-map", ".png")
    save_png(img, str(path))
    return path
