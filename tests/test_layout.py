"""The layers, as docs/architecture.md draws them, checked on the import graph.

- ``core`` (geometry, the registry) imports nothing of the project;
- ``planners``, ``vision`` and ``control`` are leaves: none imports another, or ``arena``;
- in ``arena``, the game (``arena.game``) knows no agent and no harness; the agents
  (tactics, recovery, navigation, match, env) know no harness; only the harness itself and
  the CLI import the harness (``arena.compare``).

And the one home of the shared geometry: angle wrapping is written in ``core.geometry``
only.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "planners", "vision", "control", "arena")
AGENTS = {"agents", "match", "match_spec", "env"}


def modules(package: str) -> dict[str, Path]:
    out = {}
    for path in (ROOT / package).rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


NAMESPACE = "arena_planners"


def imports(path: Path, name: str) -> set[str]:
    """Names of every module ``path`` imports (relative imports resolved), the project's
    own without their prefix: ``arena_planners.planners.asia`` -> ``planners.asia``."""
    return {m.removeprefix(NAMESPACE + ".") for m in _raw_imports(path, name)} - {NAMESPACE}


def _raw_imports(path: Path, name: str) -> set[str]:
    found = set()
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
                base = f"{NAMESPACE}.{base}"
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    return found


def top(name: str) -> str:
    return name.split(".")[0]


@pytest.mark.parametrize("package", PACKAGES)
def test_packages_import_only_what_the_layers_allow(package):
    allowed = {
        "core": set(),
        "planners": {"core"},
        "vision": {"core"},
        "control": {"core"},
        "arena": {"core", "planners", "vision", "control"},
    }[package] | {package}
    for name, path in modules(package).items():
        ours = {top(m) for m in imports(path, name)} & set(PACKAGES)
        assert ours <= allowed, f"{name} imports {sorted(ours - allowed)}"


@pytest.mark.parametrize("package", PACKAGES)
def test_the_project_is_imported_through_its_namespace_only(package):
    # a bare `import control` finds python-control when it is installed, not ours
    for name, path in modules(package).items():
        bare = {top(m) for m in _raw_imports(path, name)} & set(PACKAGES)
        assert not bare, f"{name} imports {sorted(bare)} outside the arena_planners namespace"


def _layer(name: str) -> str:
    parts = name.split(".")
    if len(parts) == 1:
        return "root"
    if parts[1] in ("game", "compare"):
        return parts[1]
    if parts[1] in AGENTS:
        return "agents"
    if parts[1] in ("cli", "__main__"):
        return "cli"
    raise AssertionError(f"{name}: a module in no layer")


# which layers each layer may import (the root package re-exports the game)
_MAY_IMPORT = {
    "game": {"game"},
    "agents": {"game", "agents"},
    "compare": {"game", "agents", "compare"},
    "cli": {"root", "game", "agents", "compare", "cli"},
    "root": {"game"},
}


def test_arena_layers_point_one_way():
    arena = modules("arena")
    for name, path in arena.items():
        layer = _layer(name)
        for m in imports(path, name):
            if top(m) != "arena" or m == "arena" or m not in arena:
                continue
            assert _layer(m) in _MAY_IMPORT[layer], f"{name} ({layer}) imports {m}"


def test_the_layout_test_sees_the_layers():
    # a guard on the guard: the graph it walks has the edges it is about
    match = imports(ROOT / "arena" / "match.py", "arena.match")
    assert "arena.game.world" in match and "arena.agents.agent" in match
    runner = imports(ROOT / "arena" / "compare" / "runner.py", "arena.compare.runner")
    assert "arena.compare.rows" in runner


_WRAP = re.compile(r"math\.remainder|np\.remainder|math\.fmod|arctan2\(np\.sin")


@pytest.mark.parametrize("package", [p for p in PACKAGES if p != "core"])
def test_angles_are_wrapped_in_one_place(package):
    for name, path in modules(package).items():
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not _WRAP.search(line), f"{name}:{n} wraps an angle: use core.geometry"


#: what the results layer may not load: the planners, the controllers, vision, the solvers
#: and the compiler
HEAVY = ("ompl", "casadi", "numba", "fcl", "cv2")


def test_opening_results_loads_no_planner_solver_or_compiler(tmp_path):
    # in a fresh process: open a results database, read its rows into pandas, load the
    # report (its path map draws camera frames, and loads the game, only when it draws)
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from arena_planners.arena.compare.store import Store\n"
        "from arena_planners.arena.compare.results import load_results\n"
        f"store = Store({str(tmp_path / 'r.sqlite')!r})\n"
        "store.rows('planning'), store.rows('match')\n"
        "store.close()\n"
        "import arena_planners.arena.compare.report\n"
        f"load_results({str(tmp_path / 'r.sqlite')!r})\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))\n"
        "print(sorted(m for m in sys.modules if m.startswith('arena_planners.') and m.split('.')[1]"
        " in ('planners', 'control', 'vision')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out == ["[]", "[]"]


def _module_level_imports(path: Path) -> set[str]:
    """What importing ``path`` imports itself: its top-level import statements (not those
    inside functions, nor under ``if TYPE_CHECKING:``)."""
    found = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level:
            found.add(node.module or "")
            found |= {f"{node.module}.{a.name}" for a in node.names}
    return found


def test_value_modules_import_nothing_heavy():
    # the team, the match's spec and the rows are values: no planner, solver or kernel
    for rel in ("arena/agents/team.py", "arena/match_spec.py", "arena/compare/rows.py",
                "arena/compare/store.py", "arena/compare/results.py", "arena/compare/report.py",
                "arena/compare/summaries.py", "arena/compare/metrics.py"):  # fmt: skip
        found = _module_level_imports(ROOT / rel)
        ours = {m.split(".")[1] for m in found if m.startswith(NAMESPACE + ".")}
        assert not {top(m) for m in found} & set(HEAVY), rel
        assert not ours & {"planners", "control", "vision"}, rel


#: the robot radius's default written out, or the image's size or rectangle
_DEFAULTS = re.compile(
    r"(robot_radius|RADIUS)\b[^=\n]*=\s*45(\.0)?\b|\(0(\.0)?, 0(\.0)?, 640(\.0)?, 480(\.0)?\)"
    r"|=\s*\(640, 480\)"
)


@pytest.mark.parametrize("package", PACKAGES)
def test_the_default_radius_and_image_are_named_once(package):
    for name, path in modules(package).items():
        if name == "core.defaults":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not _DEFAULTS.search(line), f"{name}:{n}: use core.defaults"


def test_no_module_of_arena_is_longer_than_a_reader_holds():
    for name, path in modules("arena").items():
        assert len(path.read_text().splitlines()) <= 450, f"{name}: split it along its steps"
