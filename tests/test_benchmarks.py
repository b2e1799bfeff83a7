"""The benchmark scripts' own bookkeeping (their figures go into docs/benchmarks/)."""

import importlib.util
from pathlib import Path

from arena_planners.vision import occluded, perception

ROOT = Path(__file__).resolve().parents[1]


def load(path: str):
    spec = importlib.util.spec_from_file_location(Path(path).stem, ROOT / path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_vision_stage_table_splits_perceive_and_puts_perception_back():
    bench = load("benchmarks/vision/run.py")
    classify, circles = perception._classify, perception.region_circles
    trap = bench.stages("trap", "course", n=3)
    # the spies are gone afterwards: perceive runs its own steps again
    assert perception._classify is classify and perception.region_circles is circles
    assert circles is occluded.region_circles
    # a trap's walls take the general path, and perceive calls its two steps (counted,
    # not timed: a timing can come out any way on a loaded machine)
    assert trap["general"] > 0 and trap["calls_classify"] >= 3 and trap["calls_circles"] >= 3


def test_the_vision_benchmark_refuses_an_unknown_table(capsys, monkeypatch):
    bench = load("benchmarks/vision/run.py")
    monkeypatch.setattr("sys.argv", ["run.py", "--parts", "speed"])
    try:
        bench.main()
    except SystemExit as stop:
        assert stop.code == 2
    else:  # pragma: no cover - the failure this test is for
        raise AssertionError("--parts speed was accepted")
    assert "invalid choice: 'speed'" in capsys.readouterr().err


def test_the_match_comparison_imports_the_other_commit_and_plays_the_speed_rows(tmp_path):
    import shutil
    import subprocess
    import sys

    import pytest

    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs the project's git checkout")
    bench = load("benchmarks/match/against_commit.py")
    base = bench.export("HEAD", tmp_path)
    code = "import arena_planners.arena.match as m; print(m.__file__)"
    found = subprocess.run(
        [sys.executable, "-c", code],
        env={"PYTHONPATH": str(base), "PATH": ""}, capture_output=True, text=True,
        check=True, cwd=tmp_path,
    ).stdout.strip()  # fmt: skip
    assert Path(found) == base / "arena_planners" / "arena" / "match.py"
    rows = bench.rows(["quick", "long"], ["truth"], ["pi", "mpc"], seeds=4, long_seeds=2)
    # quick: two planners x two controllers; long: one pairing x two controllers
    assert [(r["kind"], r["planner"], r["controller"], r["seeds"]) for r in rows] == [
        ("quick", "asia", "pi", 4), ("quick", "asia", "mpc", 4),
        ("quick", "rrtconnect", "pi", 4), ("quick", "rrtconnect", "mpc", 4),
        ("long", "wander v hide", "pi", 2), ("long", "wander v hide", "mpc", 2),
    ]  # fmt: skip
    specs = bench._specs(rows[-1])
    assert [s.seed for s in specs] == [0, 1] and specs[0].time_limit == 10.0
