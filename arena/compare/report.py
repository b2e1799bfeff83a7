"""The comparison report: ``report.md`` with PNG figures and a self-contained
``report.html``, built from the stored results alone (``arena report results.sqlite``).

Three layers: the statistics are pure functions of the rows
(:mod:`arena.compare.summaries`), the figures are drawn from those
(:mod:`arena.compare.report_figures`), and a Jinja2 template (``templates/report.md.j2``)
writes both as Markdown, which markdown-it-py turns into the HTML page (its images inlined,
and only those from the report's own ``figures/``).
"""

from __future__ import annotations

import base64
import json
import math
import re
from pathlib import Path

from arena_planners.arena.compare import report_figures as rf
from arena_planners.arena.compare import stats
from arena_planners.arena.compare import summaries as sm
from arena_planners.arena.compare.paths import refuse_links, write_atomic
from arena_planners.arena.compare.store import Store

#: the planning figures, in the order the report shows them
PLANNING_FIGURES = (
    ("success", "Success rates"),
    ("time", "Planning time"),
    ("length_ratio", "Length / optimum"),
    ("quality", "Planning time against length / optimum"),
    ("anytime", "Anytime planners: best cost over time, and the fraction solved"),
    ("map", "One problem per family, every planner's path and the optimum"),
)


def _f(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return "never" if x == math.inf else f"{x:.{digits}f}"


def _p(x) -> str:
    if x is None or math.isnan(x):
        return "-"
    return f"{x:.2g}" if x < 0.001 else f"{x:.3f}"


def _interval(lo, hi, digits: int = 2) -> str:
    return f"[{_f(lo, digits)}, {_f(hi, digits)}]"


def _median_cell(row: dict, key: str, digits: int) -> str:
    """A median and its interval in one cell: ``1.23 [1.10, 1.40]``."""
    if row[key] is None or math.isnan(row[key]):
        return "-"
    return f"{_f(row[key], digits)} {_interval(row[f'{key}_lo'], row[f'{key}_hi'], digits)}"


#: the characters that could make a value from the data into Markdown of its own (a link,
#: an image, code, raw HTML, a table cell's end): escaped wherever one is shown
_MARKDOWN = re.compile(r"([\\`\[\]<>!|])")


def _cell(x) -> str:
    """A value from the data as Markdown text: on one line, every character that Markdown
    would read as markup escaped, so that it shows as written and does nothing else."""
    return _MARKDOWN.sub(r"\\\1", " ".join(str(x).split()))


def _fence(text: str) -> str:
    """A code fence longer than any run of backticks in ``text``, so it cannot close early."""
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    return "`" * max(3, longest + 1)


def statistics(planning: list, matches: list) -> dict:
    """Everything the report shows, from the rows: the template's context, less the
    figures."""
    ranked = sm.planning_ranking(planning)
    friedman = sm.planning_friedman(planning)
    return {
        "planning": sm.planning_summary(planning),
        "planning_rankings": _by_experiment(ranked),
        "paired": _by_experiment(sm.paired_with_best(planning, ranked=ranked)),
        "friedman": {exp: f for exp, (_, f) in friedman.items()},
        "friedman_planners": {exp: p for exp, (p, _) in friedman.items()},
        "improvement": sm.improvement_matrix(planning, ranked=ranked),
        "pairings": sm.match_summary(matches),
        "team_rankings": [
            (side, word, sm.match_ranking(matches, side))
            for side, word in (("attacker", "attacker"), ("hider", "hider"))
        ],
        "team_pairs": sm.team_pairs(matches, "attacker") + sm.team_pairs(matches, "hider"),
    }


def _by_experiment(table: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for e in table:
        out.setdefault(e["experiment"], []).append(e)
    return out


def provenance(planning: list, matches: list, config_text: str | None) -> dict:
    """Where the results come from: versions, the commit where known, the config's hash,
    the seeds and the machine, from the rows themselves."""
    rows = planning + matches
    seen = [json.loads(r["versions"]) for r in rows if r.get("versions")]
    v = seen[-1] if seen else {}
    created = sorted(r["created"] for r in rows if r.get("created"))
    seeds = sorted({r["seed"] for r in rows})
    hashes = sorted({r["config_hash"] for r in rows if r.get("config_hash")})
    return {
        "version": v.get("arena-planners", "-"),
        "commit": v.get("commit"),
        "config_hash": ", ".join(hashes) or "-",
        "experiments": sorted({r["experiment"] for r in rows}),
        "seeds": _seeds(seeds),
        "planning": len(planning),
        "matches": len(matches),
        "failed": sum(not r["ok"] for r in rows),
        "cores": v.get("cores", "-"),
        "python": v.get("python", "-"),
        "ompl": v.get("ompl", "-"),
        "casadi": v.get("casadi", "-"),
        "first": created[0] if created else "-",
        "last": created[-1] if created else "-",
    }


def _seeds(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}..{seeds[-1]} ({len(seeds)})"
    return ", ".join(map(str, seeds)) or "-"


def _failures(rows: list) -> list[dict]:
    return [
        {
            "experiment": r["experiment"], "family": r["family"], "seed": r["seed"],
            "what": r.get("planner") or f"{r.get('attacker')} v {r.get('hider')}",
            "error": (r["error"] or "").splitlines()[0][:120] if r["error"] else "",
        }
        for r in rows
        if not r["ok"]
    ][:50]  # fmt: skip


def figures(planning: list, matches: list, context: dict, folder: Path) -> tuple[dict, bool]:
    """Draw the figures from the statistics into ``folder``: ``({key: relative path},
    whether any match collided)``."""
    names = {r["planner"] for r in planning} | {r["attacker"] for r in matches}
    colours = rf.palette(names | {r["hider"] for r in matches})
    drawn: dict[str, Path] = {}
    if planning:
        drawn.update(rf.planning_figures(planning, context["planning"], folder, colours))
        for exp, test in context["friedman"].items():
            drawn[f"{exp}-cd"] = rf.critical_difference_figure(
                context["friedman_planners"][exp], test, colours, folder,
                f"{exp}-critical-difference",
            )  # fmt: skip
        for exp, (order, matrix) in context["improvement"].items():
            if len(order) > 1:
                drawn[f"{exp}-improvement"] = rf.improvement_figure(
                    order, matrix, folder, f"{exp}-improvement"
                )
    collided = False
    if context["pairings"]:
        path, collided = rf.match_figure(context["pairings"], colours, folder)
        drawn["matches"] = path
        survival = rf.survival_figure(context["pairings"], colours, folder, "survival")
        if survival is not None:
            drawn["survival"] = survival
    return {k: f"figures/{p.name}" for k, p in drawn.items()}, collided


def markdown(context: dict) -> str:
    """The report's Markdown from its context (statistics, figures, provenance)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("arena_planners.arena.compare", "templates"),
        autoescape=False,  # Markdown, escaped cell by cell; the HTML escapes it all again
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )
    from arena_planners.arena.game.families import label

    env.filters.update(f=_f, p=_p, cell=_cell, s=lambda x: _f(x, 2), family=label)
    env.globals.update(
        interval=_interval,
        interval_s=lambda lo, hi: _interval(lo, hi, 2),
        yes=lambda b: "yes" if b else "no",
        mi=_median_cell,
        alpha=stats.ALPHA,
    )
    text = env.get_template("report.md.j2").render(**context)
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    return text


def build(store: Store, out: str | Path, config_text: str | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` (with figures in ``figures/``) and ``report.html``."""
    out = Path(out)
    for name in ("report.md", "report.html", "figures"):  # before any work is done
        refuse_links(out, out / name)
    planning = store.rows("planning")
    matches = store.rows("match")
    context = statistics(planning, matches)
    figs, collided = figures(planning, matches, context, out / "figures")
    context.update(
        figures=_Missing(figs),
        collided=collided,
        planning_figures=PLANNING_FIGURES,
        provenance=provenance(planning, matches, config_text),
        machine_dependent=any(
            s["machine_dependent"]
            for f in context["planning"].values()
            for p in f.values()
            for s in p.values()
        ),  # fmt: skip
        failures=_failures(planning + matches),
        config_text=config_text.strip() if config_text else "",
        fence=_fence(config_text or ""),
    )
    md = markdown(context)
    out.mkdir(parents=True, exist_ok=True)
    page = html(md, out)
    # each whole or not at all, never through a link (paths.write_atomic)
    md_path = write_atomic(out / "report.md", md, root=out)
    html_path = write_atomic(out / "report.html", page, root=out)
    return md_path, html_path


class _Missing(dict):
    """The figures by key; a figure that was not drawn reads as empty."""

    def __missing__(self, key: str) -> str:
        return ""


def html(text: str, folder: Path) -> str:
    """A self-contained HTML page from the report's Markdown (markdown-it-py: tables, code
    blocks kept line by line, raw HTML escaped), with the images of ``folder/figures``
    inlined and any other image left out."""
    import jinja2
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    figures = (folder / "figures").resolve()

    def image(renderer, tokens, idx, options, env) -> str:
        token = tokens[idx]
        src = token.attrGet("src") or ""
        alt = jinja2.filters.escape(token.content)
        path = (folder / src).resolve()
        if path.parent != figures or path.suffix != ".png" or not path.is_file():
            return f"<em>[figure left out: {jinja2.filters.escape(src)}]</em>"
        data = base64.b64encode(path.read_bytes()).decode()
        return f'<img alt="{alt}" src="data:image/png;base64,{data}">'

    md.add_render_rule("image", image)
    page = jinja2.Environment(autoescape=True).from_string(_PAGE)
    return page.render(body=jinja2.filters.Markup(md.render(text)))


_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>arena-planners report</title>
<style>
body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;
font-size:13px}th{background:#f3f3f3}img{max-width:100%}
pre{background:#f6f6f6;padding:1em;overflow:auto}
</style></head><body>
{{ body }}
</body></html>
"""
