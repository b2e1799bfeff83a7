"""The comparison report: ``report.md`` with PNG figures and a self-contained
``report.html``, built from the stored results alone (``arena report results.sqlite``)."""

from __future__ import annotations

import base64
import html
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from arena_planners.arena.compare import metrics
from arena_planners.arena.compare.paths import output_path
from arena_planners.arena.compare.plots import anytime_figure, time_quality_figure
from arena_planners.arena.compare.rows import STAGES
from arena_planners.arena.compare.store import Store


def _median(values) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else math.nan


def _fmt(x: float, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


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


def _figures(rows: list[dict], summary: dict, folder: Path) -> dict[str, Path]:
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


def _match_figure(rows: list[dict], ms: list[dict], folder: Path) -> Path:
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
    per_match = [m["collisions"] / max(m["matches"] - m["failed_trials"], 1) for m in ms]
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


def build(store: Store, out: str | Path, config_text: str | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` (with figures in ``figures/``) and ``report.html``."""
    out = Path(out)
    planning = store.rows("planning")
    matches = store.rows("match")
    summary = planning_summary(planning)
    figs = _figures(planning, summary, out / "figures") if planning else {}
    ms = match_summary(matches)
    if matches:
        figs["matches"] = _match_figure(matches, ms, out / "figures")
    md = ["# Planner and controller comparison", ""]
    experiments = sorted({r["experiment"] for r in planning} | {r["experiment"] for r in matches})
    md.append(
        f"Experiments: {', '.join(experiments)}. Trials: {len(planning)} planning, "
        f"{len(matches)} matches; failed trials (raised, crashed or timed out): "
        f"{sum(not r['ok'] for r in planning + matches)}."
    )
    md.append("")
    if summary:
        md += [
            "## Ranking",
            "",
            "Over all families: mean success rate (valid exact paths over feasible "
            "problems; paths that cut an obstacle between their points count as "
            "failures), median length / exact optimum, median planning time.",
            "",
            "| rank | planner | success | length / optimum | time (ms) |",
            "|---|---|---|---|---|",
        ]
        for i, (p, succ, ratio, t) in enumerate(ranking(summary), 1):
            md.append(f"| {i} | {p} | {_fmt(succ, 2)} | {_fmt(ratio, 4)} | {_fmt(t, 2)} |")
        md.append("")
    for exp, fams in summary.items():
        md += [f"## Planning: {exp}", ""]
        for fam in sorted(fams):
            md += [
                f"### {fam}",
                "",
                "| planner | success | feasible / trials | median "
                "time (ms) | median length / optimum | before simplifying | median checks "
                "| cuts between points | failed trials |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for p, s in sorted(fams[fam].items()):
                md.append(
                    f"| {p} | {_fmt(s['success'], 2)} | {s['feasible']}/{s['trials']} "
                    f"| {_fmt(s['time_ms'], 2)} | {_fmt(s['ratio'], 4)} | "
                    f"{_fmt(s['raw_ratio'], 4)} | "
                    f"{_fmt(s['checks'], 0)} | {s['cuts']} | {s['failed_trials']} |"
                )
            md.append("")
        for key, title in (
            ("success", "Success rates"),
            ("time", "Planning time"),
            ("length_ratio", "Length / optimum"),
            ("quality", "Planning time against length / optimum"),
            ("anytime", "Anytime planners: best cost over time"),
            ("map", "One problem per family, every planner's path and the optimum"),
        ):
            if f"{exp}-{key}" in figs:
                md += [f"![{title}](figures/{figs[f'{exp}-{key}'].name})", ""]
    if ms:
        md += [
            "## Matches: hit rates",
            "",
            "| experiment | attacker | hider | matches | hits "
            "| hit rate | 95% Wilson interval | median time to hit (s) | collisions | out "
            "of bounds | ms per tick | failed trials |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for m in ms:
            md.append(
                f"| {m['experiment']} | {m['attacker']} | {m['hider']} | {m['matches']} "
                f"| {m['hits']} | {_fmt(m['rate'], 2)} | [{_fmt(m['lo'], 2)}, "
                f"{_fmt(m['hi'], 2)}] | {_fmt(m['time_to_hit'], 2)} | {m['collisions']} "
                f"| {m['out_of_bounds']} | {_fmt(m['ms_per_tick'], 2)} | "
                f"{m['failed_trials']} |"
            )
        md += [
            "",
            "## Matches: the teams ranked",
            "",
            "Each team over all its opponents: attackers by hit rate, then the sooner median "
            "time to hit; hiders by survival rate, then the longer median time survived. "
            "Intervals are 95 % (Wilson for rates; for medians, the order statistics that "
            'hold the median whatever the distribution). "apart": its rate\'s interval '
            "and the next team's do not overlap.",
            "",
            "| experiment | side | rank | team | matches | rate | 95% interval | median "
            "time (s) | 95% interval | apart from the next |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for side, word in (("attacker", "attacker (hits)"), ("hider", "hider (survives)")):
            rank, last = 0, None
            for t in match_ranking(matches, side):
                rank = rank + 1 if t["experiment"] == last else 1
                last = t["experiment"]
                md.append(
                    f"| {t['experiment']} | {word} | {rank} | {t['team']} | {t['matches']} "
                    f"| {_fmt(t['rate'], 2)} | [{_fmt(t['lo'], 2)}, {_fmt(t['hi'], 2)}] "
                    f"| {_fmt(t['time'], 2)} | [{_fmt(t['time_lo'], 2)}, "
                    f"{_fmt(t['time_hi'], 2)}] | {'yes' if t['apart'] else 'no'} |"
                )
        md += [
            "",
            "## Matches: the hider's side",
            "",
            "| experiment | attacker | hider | survived | survival rate "
            "| 95% Wilson interval | median time survived (s) | collisions per match "
            "| recoveries | planned manoeuvres | MPC median solve (ms) |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for m in ms:
            n = max(m["matches"] - m["failed_trials"], 1)
            md.append(
                f"| {m['experiment']} | {m['attacker']} | {m['hider']} | {m['survived']} "
                f"| {_fmt(m['survival'], 2)} | [{_fmt(m['survival_lo'], 2)}, "
                f"{_fmt(m['survival_hi'], 2)}] | {_fmt(m['time_survived'], 2)} "
                f"| {_fmt(m['collisions'] / n, 2)} | {m['recoveries']} "
                f"| {m['planned_manoeuvres']} | {_fmt(m['mpc_median_ms'], 2)} |"
            )
        md.append("")
        if "matches" in figs:
            md += [f"![Matches](figures/{figs['matches'].name})", ""]
    failures = [r for r in planning + matches if not r["ok"]]
    if failures:
        md += [
            "## Failed trials",
            "",
            "| experiment | family | seed | what | error |",
            "|---|---|---|---|---|",
        ]
        for r in failures[:50]:
            what = r.get("planner") or f"{r.get('attacker')} v {r.get('hider')}"
            err = (r["error"] or "").splitlines()[0][:120]
            md.append(f"| {r['experiment']} | {r['family']} | {r['seed']} | {what} | {err} |")
        md.append("")
    if config_text:
        md += ["## Config", "", "```toml", config_text.strip(), "```", ""]
    md_path = out / "report.md"
    md_path.write_text("\n".join(md))
    html_path = out / "report.html"
    html_path.write_text(_html("\n".join(md), out))
    return md_path, html_path


def _html(markdown: str, folder: Path) -> str:
    """A self-contained HTML page from the report's markdown: tables, headings, text and
    the figures inlined as base64."""
    body, table, code = [], [], False
    for line in markdown.splitlines() + [""]:
        if line.startswith("```"):
            body.append("</pre>" if code else "<pre>")
            code = not code
            continue
        if code:
            body.append(html.escape(line))
            continue
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if not all(set(c) <= {"-"} for c in cells):
                table.append(cells)
            continue
        if table:
            head, *rest = table
            body.append(
                "<table><tr>"
                + "".join(f"<th>{html.escape(c)}</th>" for c in head)
                + "</tr>"
                + "".join(
                    "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                    for r in rest
                )
                + "</table>"
            )
            table = []
        if line.startswith("!["):
            alt, src = line[2:].split("](")
            data = base64.b64encode((folder / src.rstrip(")")).read_bytes()).decode()
            body.append(
                f'<figure><img alt="{html.escape(alt)}" '
                f'src="data:image/png;base64,{data}"><figcaption>{html.escape(alt)}'
                f"</figcaption></figure>"
            )
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{html.escape(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
        "padding:3px 8px;font-size:13px}th{background:#f3f3f3}img{max-width:100%}"
        "pre{background:#f6f6f6;padding:1em;overflow:auto}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>arena-planners report"
        f"</title><style>{style}</style></head><body>{''.join(body)}</body></html>"
    )
