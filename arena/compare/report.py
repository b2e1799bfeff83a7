"""The comparison report: ``report.md`` with PNG figures and a self-contained
``report.html``, built from the stored results alone (``arena report results.sqlite``)."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from arena_planners.arena.compare.report_figures import match_figure, planning_figures
from arena_planners.arena.compare.store import Store
from arena_planners.arena.compare.summaries import (
    match_ranking,
    match_summary,
    planning_summary,
    ranking,
)


def _fmt(x: float, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def build(store: Store, out: str | Path, config_text: str | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` (with figures in ``figures/``) and ``report.html``."""
    out = Path(out)
    planning = store.rows("planning")
    matches = store.rows("match")
    summary = planning_summary(planning)
    figs = planning_figures(planning, summary, out / "figures") if planning else {}
    ms = match_summary(matches)
    if matches:
        figs["matches"] = match_figure(matches, ms, out / "figures")
    md = ["# Planner and controller comparison", ""]
    experiments = sorted({r["experiment"] for r in planning} | {r["experiment"] for r in matches})
    md.append(
        f"Experiments: {', '.join(experiments)}. Trials: {len(planning)} planning, "
        f"{len(matches)} matches; failed trials (raised, crashed or timed out): "
        f"{sum(not r['ok'] for r in planning + matches)}."
    )
    md.append("")
    md += _ranking_section(summary)
    md += _planning_sections(summary, figs)
    md += _match_sections(matches, ms, figs)
    md += _failures_section(planning + matches)
    if config_text:
        md += ["## Config", "", "```toml", config_text.strip(), "```", ""]
    md_path = out / "report.md"
    md_path.write_text("\n".join(md))
    html_path = out / "report.html"
    html_path.write_text(_html("\n".join(md), out))
    return md_path, html_path


def _ranking_section(summary: dict) -> list[str]:
    """The planners ranked over all families."""
    md: list[str] = []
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
    return md


def _planning_sections(summary: dict, figs: dict[str, Path]) -> list[str]:
    """Each planning experiment: a table per family, and its figures."""
    md: list[str] = []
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
    return md


def _match_sections(matches: list, ms: list[dict], figs: dict[str, Path]) -> list[str]:
    """The matches: hit rates per pairing, the teams ranked, the hider's side, the figure."""
    md: list[str] = []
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
            n = max(m["played"], 1)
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
    return md


def _failures_section(rows: list) -> list[str]:
    """The failed trials, with their errors."""
    md: list[str] = []
    failures = [r for r in rows if not r["ok"]]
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
    return md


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
