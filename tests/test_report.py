"""The comparison report: its statistics on rows with known answers, two runs giving the
same tables, one colour per planner and team in every figure, no empty axes, and an HTML
page that keeps code blocks and shows only its own figures."""

import math
import re

import numpy as np
import pytest

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import report, report_figures, runner
from arena_planners.arena.compare import summaries as sm
from arena_planners.arena.compare.store import Store

from .conftest import match_toml, planning_toml

CONFIG = planning_toml(
    "plan", ["course", "cluttered"], 3, 3.0, ["asia", "rrtconnect", "rrtstar", "prm"],
    "{ checks = 3000 }",
) + match_toml(
    "duel", [{"name": "asia", "planner": "asia", "perception": "truth"}],
    [{"name": "idle", "tactic": "idle", "perception": "truth"},
     {"name": "hide", "tactic": "hide", "planner": "rrtconnect", "perception": "truth"}],
    families=["contested"], seeds=[0, 1, 2], time_limit=6.0,
)  # fmt: skip


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """The same config run twice into fresh folders, each with its report; the figures of
    the first are kept (as matplotlib figures) for the figure tests."""
    root = tmp_path_factory.mktemp("two-runs")
    config = cfg.parse(CONFIG, "report-test")
    kept: list = []
    save = report_figures._save

    def keep(fig, path):
        kept.append((path.name, fig))
        import matplotlib.pyplot as plt

        fig.savefig(path, dpi=40)
        plt.close(fig)
        return path

    out = {}
    for run in ("a", "b"):
        store = Store(root / run / "results.sqlite")
        runner.run(config, store, workers=2, quiet=True)
        report_figures._save = keep if run == "a" else save
        try:
            out[run] = report.build(store, root / run, config.text)
        finally:
            report_figures._save = save
        store.close()
    return out, kept, root


#: the columns that hold wall-clock times (they differ from run to run)
_TIMED = re.compile(r"\(ms|ms\)|ms per tick|time, ms")


def _tables(md: str) -> list[list[list[str]]]:
    """Every Markdown table, rows of cells, without the wall-clock columns and the
    provenance table (its store times)."""
    tables, current = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            current.append([c.strip() for c in line.strip("|").split("|")])
        elif current:
            tables.append(current)
            current = []
    out = []
    for t in tables:
        if t[0][0] == "provenance":
            continue
        keep = [i for i, h in enumerate(t[0]) if not _TIMED.search(h)]
        out.append([[row[i] for i in keep] for row in t])
    return out


def test_two_runs_give_the_same_tables_but_for_the_time_columns(two_runs):
    (a, _), (b, _) = two_runs[0]["a"], two_runs[0]["b"]
    ta, tb = _tables(a.read_text()), _tables(b.read_text())
    assert len(ta) >= 8  # rankings, paired, per family, pairings, teams, pairs, hider's side
    assert ta == tb
    text = a.read_text()
    for heading in ("the planners ranked", "Every planner against", "Matches: each pairing",
                    "Matches: the teams ranked", "Every pair of teams"):  # fmt: skip
        assert heading in text
    assert "apart from the next" in text and "verdict" in text


def test_the_header_states_its_provenance(two_runs):
    (md, _) = two_runs[0]["a"]
    text = md.read_text()
    config = cfg.parse(CONFIG, "report-test")
    assert config.hash in text and "seeds | 0..2 (3)" in text
    assert re.search(r"machine \| \d+ cores, Python 3\.\d+", text)


def test_each_name_keeps_one_colour_in_every_figure(two_runs):
    _, kept, _ = two_runs
    colours = report_figures.palette(["asia", "rrtconnect", "rrtstar", "prm", "idle", "hide"])
    seen: dict[str, set] = {}
    for _, fig in kept:
        for ax in fig.axes:
            labels = [t.get_text() for t in ax.get_yticklabels()]
            for bar in ax.patches:  # bars and boxes: one per planner, at its tick
                i = int(round(np.mean(bar.get_path().transformed(bar.get_patch_transform())
                                      .vertices[:, 1])))  # fmt: skip
                if labels and 0 <= i < len(labels) and labels[i] in colours:
                    seen.setdefault(labels[i], set()).add(_rgb(bar.get_facecolor()))
        for legend in [*fig.legends, *(ax.get_legend() for ax in fig.axes)]:
            if legend is None:
                continue
            for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
                colour = getattr(handle, "get_color", lambda: None)()
                if text.get_text() in colours and colour is not None:
                    seen.setdefault(text.get_text(), set()).add(_rgb(colour))
    assert {"asia", "rrtconnect", "rrtstar", "prm", "idle", "hide"} <= set(seen)
    for name, found in seen.items():
        assert found == {_rgb(colours[name]["color"])}, name


def _rgb(colour) -> tuple:
    import matplotlib.colors as mc

    return tuple(round(c, 4) for c in mc.to_rgb(colour))


def test_the_palette_tells_twelve_and_more_apart():
    names = [f"p{i}" for i in range(20)]
    colours = report_figures.palette(names)
    assert len({c["color"] for c in colours.values()}) == 20
    assert report_figures.palette(reversed(names)) == colours  # by name, not by order


def test_no_figure_has_an_empty_panel(two_runs):
    _, kept, _ = two_runs
    assert len(kept) >= 8
    for name, fig in kept:
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                continue
            assert ax.has_data(), name


def test_the_html_keeps_the_config_block_and_only_its_own_figures(two_runs, tmp_path):
    (_, page) = two_runs[0]["a"]
    text = page.read_text()
    assert '<code class="language-toml">' in text
    block = text.split('<code class="language-toml">')[1].split("</code>")[0]
    assert block.count("\n") >= CONFIG.strip().count("\n") - 2  # its lines, not one line
    assert "[[experiment]]" in block
    assert text.count("data:image/png;base64,") >= 8
    (tmp_path / "figures").mkdir()
    (tmp_path / "secret.png").write_bytes(b"\x89PNG not ours")
    page = report.html(
        "![x](../secret.png)\n\n![y](secret.png)\n\n<script>alert(1)</script>\n", tmp_path
    )
    assert "data:image" not in page and "figure left out" in page
    assert "<script>" not in page and "&lt;script&gt;" in page


def _planning_row(planner, family, seed, ratio, time=0.01):
    solved = ratio is not None
    return dict(
        experiment="e", family=family, seed=seed, planner=planner, ok=1, feasible=1,
        solved=int(solved), cuts_obstacle=0, length_ratio=ratio, time=time,
        length=100.0 * ratio if solved else None, budget={"checks": 1}, clock_bound=0,
        collision_checks=10, raw_length_ratio=None,
    )  # fmt: skip


def _rows():
    """On 12 problems: "exact" solves each at the optimum; "close" at 1.05 and "close2"
    likewise, the two trading places by a hair; "flaky" solves 4 of 12."""
    rows = []
    for s in range(12):
        rows.append(_planning_row("exact", "f", s, 1.0))
        rows.append(_planning_row("close", "f", s, 1.05 + (0.001 if s % 2 else -0.001)))
        rows.append(_planning_row("close2", "f", s, 1.05 + (-0.001 if s % 2 else 0.001)))
        rows.append(_planning_row("flaky", "f", s, 1.2 if s < 4 else None))
    return rows


def test_the_planning_ranking_parts_what_differs_and_ties_what_does_not():
    ranked = sm.planning_ranking(_rows())
    assert [e["planner"] for e in ranked][0] == "exact" and ranked[-1]["planner"] == "flaky"
    exact, first_close, second_close, flaky = ranked
    # all solved, exact shorter on all 12: Wilcoxon's exact p = 2 / 4096, times Holm's 3
    assert exact["decided_by"] == "length" and exact["apart"]
    assert exact["p"] == pytest.approx(3 * 2 / 4096)
    assert not first_close["apart"] and first_close["rank"] == second_close["rank"] == 2
    # 12 against 4 solved, every discordant pair for the close one: McNemar 2 / 2^8
    assert second_close["decided_by"] == "success" and second_close["apart"]
    assert flaky["rank"] == 4 and flaky["success"] == pytest.approx(4 / 12)
    assert flaky["success_lo"] < 4 / 12 < flaky["success_hi"]


def test_every_planner_is_compared_with_the_best_on_the_same_problems():
    paired = {c["planner"]: c for c in sm.paired_with_best(_rows())}
    close = paired["close"]
    assert (close["wins"], close["ties"], close["losses"]) == (0, 0, 12)
    assert close["ratio"] == pytest.approx(1.05) and close["improvement"] == 0.0
    flaky = paired["flaky"]
    assert flaky["p_success"] == pytest.approx(2 / 2**8)  # 8 discordant, all one way
    assert flaky["losses"] == 12


def test_friedman_over_the_problems():
    planners, test = sm.planning_friedman(_rows())["e"]
    ranks = dict(zip(planners, test.ranks, strict=True))
    assert ranks["exact"] == 1.0 and ranks["flaky"] == 4.0
    assert ranks["close"] == ranks["close2"] == 2.5
    assert test.pvalue < 1e-4 and test.problems == 12


def test_the_anytime_median_never_rises():
    from arena_planners.arena.compare.plots import anytime_curves

    # three trials: one solves early and badly, one late and well, one never
    series = [([[0.1, 2.0], [0.9, 1.5]], 1.0), ([[0.5, 1.1]], 1.0), ([[0.2, None]], 1.0)]
    grid = np.linspace(0, 1, 21)
    c = anytime_curves(series, grid)
    assert np.all(np.diff(c["median"][np.isfinite(c["median"])]) <= 0)
    assert np.all(np.diff(c["solved"]) >= 0)
    assert c["solved"][-1] == pytest.approx(2 / 3)
    assert math.isinf(c["median"][2])  # at 0.1 s one of three has a path: no median yet
    assert c["median"][-1] == 1.5  # of 1.5, 1.1 and none (last)


def test_rows_planned_by_the_clock_are_machine_dependent():
    budgeted = [_planning_row("a", "f", s, 1.0) for s in range(3)]
    by_clock = [dict(r, planner="b", budget={}) for r in budgeted]
    stopped = [dict(r, planner="c", clock_bound=1 if r["seed"] == 1 else 0) for r in budgeted]
    summary = sm.planning_summary(budgeted + by_clock + stopped)["e"]["f"]
    assert not summary["a"]["machine_dependent"]
    assert summary["b"]["machine_dependent"] and summary["c"]["machine_dependent"]
    assert summary["c"]["clock_bound"] == 1
    ranked = {e["planner"]: e for e in sm.planning_ranking(budgeted + by_clock + stopped)}
    assert [ranked[p]["machine_dependent"] for p in "abc"] == [False, True, True]


def test_strings_from_the_data_render_as_text(tmp_path):
    # a planner label edited to hold an image of a file outside the report, a link, HTML
    # and a fence: each shows as written and none does anything
    (tmp_path / "figures").mkdir()
    outside = tmp_path / "outside.png"
    outside.write_bytes(b"\x89PNG not the report's")
    hostile = f"![x]({outside}) [y](javascript:alert(1)) <b>z</b> ``` | cut"
    assert report._cell(hostile).count("\\") >= 8
    md = f"| planner |\n|---|\n| {report._cell(hostile)} |\n"
    page = report.html(md, tmp_path)
    assert "data:image" not in page and "<img" not in page
    assert "<a " not in page and "<b>" not in page
    assert "![x](" in page  # shown as text, in its one cell
    config = "a = '''\n```\n![x](/etc/passwd)\n'''"
    fence = report._fence(config)
    assert fence == "````"
    page = report.html(f"{fence}toml\n{config}\n{fence}\n", tmp_path)
    assert "<img" not in page and "![x](/etc/passwd)" in page and page.count("<pre>") == 1
