"""DESIGN.md's dependency rule: planners, vision and control are leaves."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("planners", "vision", "control", "arena")


def imported_packages(package: str) -> set[str]:
    found = set()
    for path in (ROOT / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module.split(".")[0])
    return found


@pytest.mark.parametrize("leaf", ["planners", "vision", "control"])
def test_leaves_import_no_sibling(leaf):
    forbidden = set(PACKAGES) - {leaf}
    assert imported_packages(leaf) & forbidden == set()
