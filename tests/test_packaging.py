"""The distribution: one import name, `arena_planners`, mapped over the top-level folders."""

import importlib.metadata
import sysconfig
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("core", "planners", "vision", "control", "arena")


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_folder_is_listed_under_the_namespace():
    listed = set(_setuptools()["packages"])
    found = {
        "arena_planners." + ".".join(p.parent.relative_to(ROOT).parts)
        for folder in FOLDERS
        for p in (ROOT / folder).rglob("__init__.py")
    }
    assert found == listed, f"unlisted: {sorted(found - listed)}, stale: {sorted(listed - found)}"


def test_each_top_level_folder_maps_into_the_namespace():
    assert _setuptools()["package-dir"] == {f"arena_planners.{f}": f for f in FOLDERS}


def test_the_installed_distribution_has_one_top_level_import_name():
    # the installed record, not an egg-info a build left in the checkout
    site = sysconfig.get_paths()["purelib"]
    (dist,) = importlib.metadata.distributions(name="arena-planners", path=[site])
    tops = {
        f.parts[0]
        for f in dist.files or ()
        if f.suffix == ".py"
        and not f.parts[0].endswith((".dist-info", ".pth"))
        and not f.parts[0].startswith("__editable__")
    }
    # an editable install lists only its finder; a regular one lists every module
    assert tops <= {"arena_planners"}, tops
    entry = {e.name: e.value for e in dist.entry_points}["arena"]
    assert entry == "arena_planners.arena.cli:main"


def test_a_bare_folder_name_does_not_import_in_the_tests():
    # pytest puts the checkout on sys.path; the conftest's guard makes a bare name fail here
    # as it fails for a user (a string such as resources.files("arena") included)
    import importlib

    for name in FOLDERS:
        with pytest.raises(ImportError, match=f"use arena_planners.{name}"):
            importlib.import_module(name)
