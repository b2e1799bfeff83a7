"""The docs describe what the code has: every results column, every page in the site's nav."""

import re
from pathlib import Path

import yaml

from arena_planners.arena.compare.rows import MatchRow, PlanningRow, Row
from arena_planners.arena.game import scenarios

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _columns(section: str) -> set[str]:
    page = (DOCS / "guide" / "results.md").read_text()
    body = page.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
    return set(re.findall(r"^\| `(\w+)` \|", body, re.M))


def test_the_results_page_describes_every_column_once():
    shared = set(Row.columns())
    assert _columns("Both tables") == shared
    assert _columns("`planning`") == set(PlanningRow.columns()) - shared
    assert _columns("`match`") == set(MatchRow.columns()) - shared


def test_the_world_guide_names_every_scenario_family():
    page = (DOCS / "guide" / "world.md").read_text()
    for family in scenarios.families():
        assert f"`{family}`" in page, family


def _nav_pages(nav) -> set[str]:
    out = set()
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out |= _nav_pages(value) if isinstance(value, list) else {value}
    return out


def test_every_docs_page_is_in_the_sites_nav():
    config = yaml.safe_load((DOCS.parent / "mkdocs.yml").read_text())
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert _nav_pages(config["nav"]) == pages


def test_the_api_reference_has_every_module():
    root = DOCS.parent
    listed = set()
    for page in (DOCS / "api").glob("*.md"):
        listed |= set(re.findall(r"^::: arena_planners\.([\w.]+)", page.read_text(), re.M))
    for folder in ("core", "planners", "vision", "control", "arena"):
        for path in (root / folder).rglob("*.py"):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__main__" or "cli" in parts:
                continue  # the command line is documented as commands, not as an API
            if parts[-1] == "__init__":
                parts = parts[:-1]
            name = ".".join(parts)
            if path.name == "__init__.py" and "." in name:
                continue  # a subpackage's own page is its modules'
            assert name in listed, f"docs/api lacks {name}"
