"""The analysis notebook runs, every cell, on a small results file made here."""

from pathlib import Path

import nbformat
from nbclient import NotebookClient

from arena.compare import config as cfg
from arena.compare import runner
from arena.compare.store import Store

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "analysis.ipynb"

CONFIG = """
[[experiment]]
name = "plan"
kind = "planning"
families = ["course", "cluttered"]
seeds = 2
time_limit = 0.1
planners = ["asia", "asia-escape", { name = "rrtconnect", params = { max_checks = 400 } }]
""" + "".join(
    f"""
[[experiment]]
name = "noise-{n}"
kind = "match"
families = ["course"]
seeds = [3]
time_limit = 3.0
noise = {n}.0

[[experiment.attackers]]
name = "asia"
planner = "asia"

[[experiment.hiders]]
name = "idle"
tactic = "idle"
"""
    for n in (0, 6)
)


def test_notebook_executes_without_errors(tmp_path, monkeypatch):
    store = Store(tmp_path / "results.sqlite")
    runner.run(cfg.parse(CONFIG, "notebook"), store, workers=2, quiet=True)
    store.close()
    monkeypatch.setenv("ARENA_RESULTS", str(tmp_path / "results.sqlite"))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 4  # the report's plots and the three new analyses
