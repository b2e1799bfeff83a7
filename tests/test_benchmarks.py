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
