"""The report's figures, drawn with matplotlib from the rows and the statistics of
:mod:`arena.compare.summaries`, each written as a PNG into the report's ``figures/``.

Every planner and every team keeps one colour and marker in every figure of a report
(:func:`palette`); legends sit outside the data; a panel with nothing to show is left out
(the report says so in words).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arena_planners.arena.compare.paths import output_path, write_atomic
from arena_planners.arena.compare.plots import anytime_figure, time_quality_figure

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*")


def palette(names) -> dict[str, dict]:
    """A fixed ``{"color", "marker"}`` for each name (sorted), from 20 colours (tab20's
    dark shades, then its light ones) and 10 markers: distinct for up to 20 names, and
    distinct pairs far beyond."""
    import matplotlib

    tab20 = matplotlib.colormaps["tab20"].colors
    colours = list(tab20[0::2]) + list(tab20[1::2])
    return {
        name: {"color": colours[i % len(colours)], "marker": _MARKERS[i % len(_MARKERS)]}
        for i, name in enumerate(sorted(set(names)))
    }


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def planning_figures(rows: list, summary: dict, folder: Path, colours: dict) -> dict[str, Path]:
    """Per planning experiment: success with intervals, time and length distributions per
    family, time against quality, the anytime curves and the path map."""
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    figs: dict[str, Path] = {}
    for exp, fams in summary.items():
        planners = sorted({p for f in fams.values() for p in f})
        n = len(fams)
        y = np.arange(len(planners))
        fig, axes = plt.subplots(
            1, n, figsize=(3.6 * n + 1.5, 0.32 * len(planners) + 1.6), squeeze=False,
            sharey=True, layout="constrained",
        )  # fmt: skip
        for ax, fam in zip(axes[0], sorted(fams), strict=True):
            for i, p in enumerate(planners):
                s = fams[fam].get(p)
                if s is None or math.isnan(s["success"]):
                    continue
                err = [[s["success"] - s["success_lo"]], [s["success_hi"] - s["success"]]]
                ax.barh(i, s["success"], color=colours[p]["color"], height=0.7)
                ax.errorbar(s["success"], i, xerr=err, color="black", capsize=2, lw=0.8)
            ax.set_title(Path(fam).name)  # a file or folder family by its name
            ax.set_xlim(0, 1.05)
            ax.set_xlabel("success (95 % Wilson)")
            ax.grid(alpha=0.3, axis="x")
        axes[0, 0].set_yticks(y, planners)
        axes[0, 0].invert_yaxis()
        figs[f"{exp}-success"] = _save(fig, output_path(folder, f"{exp}-success", ".png"))
        for metric, label, log in (
            ("time", "planning time (ms)", True),
            ("length_ratio", "length / exact optimum", False),
        ):
            fig = _boxes(plt, rows, exp, fams, planners, metric, label, log, colours)
            figs[f"{exp}-{metric}"] = _save(fig, output_path(folder, f"{exp}-{metric}", ".png"))
        for key, draw in (("anytime", anytime_figure), ("quality", time_quality_figure)):
            fig = draw(rows, exp, colours)
            if fig is not None:
                figs[f"{exp}-{key}"] = _save(fig, output_path(folder, f"{exp}-{key}", ".png"))
        drawn = _map(rows, exp, folder)
        if drawn is not None:
            figs[f"{exp}-map"] = drawn
    return figs


def _boxes(plt, rows, exp, fams, planners, metric, label, log, colours):
    """Per family, each planner's distribution of ``metric`` as a box in its colour (only
    the planners with a value there)."""
    fig, axes = plt.subplots(
        1, len(fams), figsize=(3.6 * len(fams) + 1.5, 0.32 * len(planners) + 1.6),
        squeeze=False, sharey=True, layout="constrained",
    )  # fmt: skip
    for ax, fam in zip(axes[0], sorted(fams), strict=True):
        data, where = [], []
        for i, p in enumerate(planners):
            v = [
                r[metric] * (1e3 if metric == "time" else 1)
                for r in rows
                if (r["experiment"], r["family"], r["planner"]) == (exp, fam, p)
                and r[metric] is not None
                and (metric == "time" or r["solved"])
            ]
            if v:
                data.append(v)
                where.append(i)
        if data:
            boxes = ax.boxplot(data, positions=where, orientation="horizontal", patch_artist=True)
            for box, i in zip(boxes["boxes"], where, strict=True):
                box.set_facecolor(colours[planners[i]]["color"])
        ax.set_title(Path(fam).name)  # a file or folder family by its name
        ax.set_xlabel(label)
        if log:
            ax.set_xscale("log")
        ax.grid(alpha=0.3, axis="x")
    axes[0, 0].set_yticks(np.arange(len(planners)), planners)
    axes[0, 0].set_ylim(len(planners) - 0.5, -0.5)
    return fig


def critical_difference_figure(planners: list[str], test, colours: dict, folder: Path, name: str):
    """Demsar's critical-difference diagram: the planners' average ranks on one axis, and a
    bar joining each group whose ranks lie within Nemenyi's critical difference."""
    plt = _pyplot()
    order = sorted(range(len(planners)), key=lambda i: test.ranks[i])
    ranks = [test.ranks[i] for i in order]
    k = len(planners)
    fig, ax = plt.subplots(figsize=(9, 0.28 * k + 1.8), layout="constrained")
    ax.set_xlim(0.5, k + 0.5)
    ax.set_ylim(k + 1, -1.5)
    ax.axhline(0, color="black", lw=1)
    for pos, i in enumerate(order):
        y, style = pos + 1, colours[planners[i]]
        ax.plot([ranks[pos], ranks[pos]], [0, y], color=style["color"], lw=1)
        ax.plot(ranks[pos], 0, marker=style["marker"], color=style["color"])
        ax.plot([ranks[pos], k + 0.5], [y, y], color=style["color"], lw=0.6)
        ax.text(k + 0.55, y, f"{planners[i]} ({ranks[pos]:.2f})", va="center", fontsize=8)
    cd = test.critical_difference
    groups: list[tuple[int, int]] = []
    for a in range(k):  # the longest run from each rank within cd of it, if not inside one
        b = a
        while b + 1 < k and ranks[b + 1] - ranks[a] <= cd:
            b += 1
        if b > a and (not groups or b > groups[-1][1]):
            groups.append((a, b))
    for level, (a, b) in enumerate(groups):
        ax.plot([ranks[a], ranks[b]], [-0.4 - 0.3 * (level % 3)] * 2, color="black", lw=3)
    ax.plot([1, 1 + cd], [-1.2, -1.2], color="red", lw=2)
    ax.text(1 + cd / 2, -1.35, f"CD = {cd:.2f}", ha="center", fontsize=8, color="red")
    ax.set_yticks([])
    ax.set_xlabel("average rank over the problems (1: the best)")
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)
    return _save(fig, output_path(folder, name, ".png"))


def improvement_figure(order: list[str], matrix: np.ndarray, folder: Path, name: str) -> Path:
    """The probability that the row's planner beats the column's on a random problem."""
    plt = _pyplot()
    k = len(order)
    fig, ax = plt.subplots(figsize=(0.55 * k + 3, 0.5 * k + 1.8), layout="constrained")
    shown = ax.imshow(matrix, vmin=0, vmax=1, cmap="RdBu")
    for i in range(k):
        for j in range(k):
            if np.isfinite(matrix[i, j]):
                ax.text(j, i, f"{matrix[i, j]:.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(k), order, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(k), order, fontsize=8)
    fig.colorbar(shown, ax=ax, label="P(row beats column)")
    return _save(fig, output_path(folder, name, ".png"))


def survival_figure(ms: list[dict], colours: dict, folder: Path, name: str) -> Path | None:
    """Per attacker of each match experiment, the hider's Kaplan-Meier survival against
    each hider, the 95 % band shaded, one colour per hider team."""
    plt = _pyplot()
    panels = sorted({(m["experiment"], m["attacker"]) for m in ms if m["survival_curve"]})
    if not panels:
        return None
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.2 * len(panels) + 2, 3.8), squeeze=False, sharey=True,
        layout="constrained",
    )  # fmt: skip
    drawn = {}
    for ax, (exp, attacker) in zip(axes[0], panels, strict=True):
        end = 0.0
        for m in ms:
            km = m["survival_curve"]
            if (m["experiment"], m["attacker"]) != (exp, attacker) or km is None:
                continue
            style = colours[m["hider"]]
            t = np.concatenate([[0.0], km.times])
            end = max(end, t[-1])
            drawn[m["hider"]] = ax.step(
                t, np.concatenate([[1.0], km.survival]), where="post", color=style["color"]
            )[0]
            ax.fill_between(
                t, np.concatenate([[1.0], km.low]), np.concatenate([[1.0], km.high]),
                step="post", alpha=0.15, color=style["color"], linewidth=0,
            )  # fmt: skip
        ax.set_title(f"{exp}: attacker {attacker}", fontsize=9)
        ax.set_xlabel("time (s, simulated)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("hider not yet hit (Kaplan-Meier)")
    fig.legend(drawn.values(), drawn.keys(), loc="outside right upper", fontsize=8, title="hider")
    return _save(fig, output_path(folder, name, ".png"))


def match_figure(ms: list[dict], colours: dict, folder: Path) -> tuple[Path, bool]:
    """Per pairing, the hit rate with its Wilson interval (in the hider's colour), and the
    collisions per match where there were any: ``(path, collisions drawn)``."""
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    labels = [f"{m['experiment']}: {m['attacker']} v {m['hider']}" for m in ms]
    y = np.arange(len(ms))
    per_match = [m["collisions"] / max(m["played"], 1) for m in ms]
    collided = any(per_match)
    fig, axes = plt.subplots(
        1, 2 if collided else 1, figsize=(11 if collided else 7, 0.35 * len(ms) + 1.6),
        sharey=True, squeeze=False, layout="constrained",
    )  # fmt: skip
    ax = axes[0, 0]
    for i, m in enumerate(ms):
        if math.isnan(m["rate"]):
            continue
        err = [[m["rate"] - m["lo"]], [m["hi"] - m["rate"]]]
        style = colours[m["hider"]]
        ax.errorbar(m["rate"], i, xerr=err, capsize=3, linestyle="none", **style)
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("hit rate (95 % Wilson interval)")
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()
    if collided:
        axes[0, 1].barh(y, per_match, color=[colours[m["hider"]]["color"] for m in ms])
        axes[0, 1].set_xlabel("collisions per match")
    for a in axes[0]:
        a.grid(alpha=0.3, axis="x")
    return _save(fig, output_path(folder, "matches", ".png")), collided


def _save(fig, path: Path) -> Path:
    """Write a figure as PNG (whole, or not at all) and free it."""
    import io

    import matplotlib.pyplot as plt

    data = io.BytesIO()
    fig.savefig(data, dpi=90, format="png")
    plt.close(fig)
    return write_atomic(path, data.getvalue(), root=path.parent.parent)


def _map(rows: list, exp: str, folder: Path) -> Path | None:
    """The path map (:func:`arena.compare.figures.path_map`) as a PNG in ``folder``."""
    from arena_planners.arena.compare.figures import path_map
    from arena_planners.arena.game.render import png_bytes

    img = path_map(rows, exp)
    if img is None:  # every trial of the experiment failed: nothing to draw
        return None
    path = output_path(folder, f"{exp}-map", ".png")
    return write_atomic(path, png_bytes(img), root=folder.parent)
