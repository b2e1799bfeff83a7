"""The README is a guide that works: its commands come first, its examples run as written."""

import re
from pathlib import Path

import pytest

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.store import Store

from .conftest import SMALL_CONFIG

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, re.S)


def test_the_readme_is_a_guide_of_at_most_15000_characters():
    assert len(README) <= 15_000


def test_the_readme_starts_with_the_two_quick_start_commands():
    lang, first = BLOCKS[0]
    assert lang == "bash" and README.index("```bash") < README.index("\n## ")
    install, tests = first.strip().splitlines()
    assert install.endswith("pip install . && arena compare")
    assert tests.endswith('pip install ".[dev]" && python -m pytest -q')
    assert (ROOT / ".ci" / "run").read_text().count("python -m pytest -q") >= 1


def test_the_readmes_config_is_a_valid_config():
    (text,) = [body for lang, body in BLOCKS if lang == "toml" and "[[experiment]]" in body]
    config = cfg.parse(text, "README")
    kinds = [e.kind for e in config.experiments]
    assert kinds == ["planning", "match"] and config.experiments[0].budget == {"checks": 20000}
    (_, vision_team) = config.experiments[1].attackers[1]
    assert (vision_team.controller, vision_team.perception) == ("mpc", "vision")


@pytest.fixture
def a_users_folder(tmp_path, monkeypatch):
    """A folder as the README's reader has it: the map file written, a comparison run."""
    (body,) = [b for lang, b in BLOCKS if lang == "toml" and 'name = "my-map"' in b]
    (tmp_path / "my-map.toml").write_text(body)
    store = Store(tmp_path / "arena-results" / "results.sqlite")
    runner.run(cfg.parse(SMALL_CONFIG), store, workers=2, quiet=True)
    store.close()
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PWD", str(tmp_path))
    return tmp_path


def test_the_readmes_python_examples_run_as_written(a_users_folder, capsys):
    examples = [body for lang, body in BLOCKS if lang == "python"]
    assert len(examples) == 3
    for body in examples:
        exec(compile(body, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "exact" in out  # the plan's status
    assert "rrtstar" in out and "tangent" in out  # planners.available()
    assert "length_ratio" in out and "hits" in out  # the two pandas summaries
