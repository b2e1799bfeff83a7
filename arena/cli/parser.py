"""The ``arena`` command line's arguments: one function per command adds its parser."""

from __future__ import annotations

import argparse

from arena_planners.arena.cli import commands
from arena_planners.arena.game import scenarios
from arena_planners.core.defaults import ROBOT_RADIUS


def build_parser() -> argparse.ArgumentParser:
    """The parser of every ``arena`` command."""
    parser = argparse.ArgumentParser(
        prog="arena",
        description="Compare path planners and controllers on a two-robot "
        "laser-tag game seen by an overhead camera.",
    )
    parser.add_argument(
        "--version", action="version", version=f"%(prog)s (arena-planners) {_version()}"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (
        _render,
        _plan,
        _see,
        _play,
        _compare,
        _cluster,
        _export_ompl,
        _report,
        _recover,
        _scenarios,
    ):
        add(sub)
    return parser


def _render(sub) -> None:
    p = sub.add_parser(
        "render",
        help="draw a scenario's camera frame to a PNG",
        description="Draw the camera frame of a scenario at its start to a PNG.",
    )
    _add_scenario_args(p)
    p.add_argument("--out", default="frame.png", help="output PNG (default: frame.png)")
    p.add_argument("--noise", type=float, default=0.0, help="Gaussian pixel noise, grey levels")
    p.add_argument(
        "--lighting", type=float, default=0.0, help="brightness gradient amplitude (0.3: +-15%%)"
    )
    p.add_argument(
        "--style",
        default="course",
        choices=["course", "flat"],
        help="the course simulator's look (default) or flat discs",
    )
    p.add_argument(
        "--sprites",
        metavar="DIR",
        help="compose from the course's own files in DIR (background.bmp, robot_A.bmp, "
        "robot_B.bmp, obstacle_<colour>.bmp), as its simulator does",
    )
    p.set_defaults(func=commands.render)


def _plan(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan A -> B with one or more planners and draw it",
        description="Plan from robot A's position to robot B's with each "
        "--planner and draw the map, the inflated obstacles and "
        "the paths with their lengths over the camera frame.",
    )
    _add_scenario_args(p)
    p.add_argument(
        "--planner",
        action="append",
        help="a registered planner name (repeat to overlay several; default asia)",
    )
    p.add_argument(
        "--radius",
        type=float,
        default=ROBOT_RADIUS,
        help=f"robot radius the obstacles are inflated by, px (default {ROBOT_RADIUS:g})",
    )
    p.add_argument("--time-limit", type=float, default=1.0, help="seconds per planner")
    p.add_argument("--out", default="plan.png", help="output PNG (default: plan.png)")
    p.set_defaults(func=commands.plan)


def _see(sub) -> None:
    p = sub.add_parser(
        "see",
        help="find every object in a camera frame (PNG)",
        description="Run the perception on a frame: print the objects found, both robots' "
        "positions and free-space queries, as the course report's program did.",
    )
    p.add_argument("frame", help="an RGB image, e.g. from arena render")
    p.add_argument("--team", default="A", choices=["A", "B"], help="whose point of view")
    p.add_argument(
        "--free",
        nargs=2,
        type=float,
        action="append",
        metavar=("X", "Y"),
        help="ask whether pixel (X, Y) is free (repeatable)",
    )
    p.add_argument("--overlay", help="write the frame with what was found drawn over it")
    p.add_argument(
        "--max-pixels",
        type=_positive_int,
        default=None,
        help="refuse larger images, read from the file's header before decoding "
        "(default: 50,000,000)",
    )
    p.add_argument(
        "--course-frame",
        action="store_true",
        help="also print the poses in the course simulator's frame (y up)",
    )
    p.add_argument(
        "--robots",
        metavar="DIR",
        help="each robot's marker layout measured from DIR/robot_A.bmp and DIR/robot_B.bmp "
        "(your own sprites; default: the course's two robots)",
    )
    p.set_defaults(func=commands.see)


def _play(sub) -> None:
    p = sub.add_parser(
        "play",
        help="play one match, attacker (robot A) against hider (robot B)",
        description="Play a closed-loop match: render, perceive, decide, plan, control, "
        "step, in simulated time. Prints the outcome and counts; --gif animates it.",
    )
    _add_scenario_args(p)
    for role, tactic in (("attacker", "attack"), ("hider", "hide")):
        p.add_argument(
            f"--{role}-tactic",
            default=None,
            help=f"tactic of the {role} (default {tactic}; also idle, wander, flee)",
        )
        p.add_argument(f"--{role}-planner", default="rrtconnect", help="a planner name")
        p.add_argument(f"--{role}-controller", default="pi", help="pi or mpc")
        p.add_argument(f"--{role}-perception", default="vision", choices=["vision", "truth"])
    p.add_argument(
        "--radius", type=float, default=ROBOT_RADIUS, help="robot radius for planning, px"
    )
    p.add_argument("--time-limit", type=float, default=60.0, help="simulated seconds")
    p.add_argument("--noise", type=float, default=0.0, help="camera noise (grey levels)")
    p.add_argument("--lighting", type=float, default=0.0, help="lighting gradient amplitude")
    p.add_argument("--gif", help="write an animation of the match (GIF)")
    p.add_argument(
        "--frame-every", type=_positive_int, default=3, help="ticks per animation frame (>= 1)"
    )
    p.set_defaults(func=commands.play)


def _compare(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="run a planner/controller comparison and write a report",
        description="Run every trial of a comparison config (the embedded default unless "
        "--config), storing each result in OUT/results.sqlite as it arrives (re-running "
        "resumes), then write OUT/report.html and OUT/report.md.",
    )
    p.add_argument("--config", help="a comparison config (TOML); default: the embedded one")
    p.add_argument("--out", help="output folder (default: ./arena-results)")
    p.add_argument(
        "--workers", type=_positive_int, help="worker processes, >= 1 (default: all cores)"
    )
    p.add_argument(
        "--print-default-config",
        action="store_true",
        help="write the embedded default config to stdout and stop",
    )
    p.add_argument("--no-report", action="store_true", help="run the trials only")
    p.add_argument(
        "--keep-failed",
        action="store_true",
        help="count stored failed trials as done (by default a re-run retries them)",
    )
    p.add_argument(
        "--scheduler",
        help="run the trials on a Dask cluster (tcp://HOST:8786); "
        "results still stream into the one local results.sqlite",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=commands.compare)


def _cluster(sub) -> None:
    p = sub.add_parser(
        "cluster",
        help="start a local Dask cluster for arena compare --scheduler",
        description="Start a Dask scheduler and workers on this machine (for a real "
        "cluster, run `dask scheduler` on one host and `dask worker tcp://HOST:8786` on "
        "each of the others, each with arena-planners installed).",
    )
    p.add_argument(
        "--workers", type=_positive_int, default=2, help="worker processes, >= 1 (default 2)"
    )
    p.add_argument("--threads", type=int, default=1, help="threads per worker (default 1)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on")
    p.add_argument("--port", type=int, default=8786, help="scheduler port (default 8786)")
    p.set_defaults(func=commands.cluster)


def _export_ompl(sub) -> None:
    p = sub.add_parser(
        "export-ompl",
        help="write planning results as OMPL benchmark logs and a Planner Arena database",
        description="Write one OMPL benchmark log per scenario family and build "
        "OUT/benchmark.db with OMPL's ompl_benchmark_statistics, for Planner Arena.",
    )
    p.add_argument("results", help="a results.sqlite written by arena compare")
    p.add_argument("--out", default="ompl-export", help="output folder (default ompl-export)")
    p.add_argument(
        "--version",
        help="the version string Planner Arena groups by, e.g. "
        "'OMPL 2.0.1' to sit beside OMPL's own benchmarks",
    )
    p.set_defaults(func=commands.export_ompl)


def _report(sub) -> None:
    p = sub.add_parser(
        "report",
        help="rebuild the report from stored results",
        description="Rebuild report.html and report.md from a results database.",
    )
    p.add_argument("results", help="a results.sqlite written by arena compare")
    p.add_argument("--out", help="output folder (default: the database's folder)")
    p.set_defaults(func=commands.report)


def _recover(sub) -> None:
    p = sub.add_parser(
        "recover",
        help="copy every readable row of a damaged results database into a new one",
        description="Read a results database row by row, keeping every row that can "
        "still be read, into a new database (the damaged file is not changed); then "
        "`arena compare --out` that folder resumes from it, rerunning what was lost.",
    )
    p.add_argument("results", help="the damaged results.sqlite")
    p.add_argument(
        "--out", help="the new database (default: RESULTS with .recovered before its suffix)"
    )
    p.set_defaults(func=commands.recover)


def _scenarios(sub) -> None:
    p = sub.add_parser(
        "scenarios",
        help="list the scenario families",
        description="List the scenario families that --scenario accepts.",
    )
    p.set_defaults(func=commands.list_scenarios)


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        default="course",
        help=f"a family ({', '.join(scenarios.families())}) or a scenario .toml file "
        "(default: course)",
    )
    p.add_argument("--seed", type=int, default=0, help="generator seed (default: 0)")


def _positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1, or a message saying so."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("arena-planners")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown"
