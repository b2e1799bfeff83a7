"""The ``arena`` command line: ``compare``, ``report``, ``recover``, ``render``, ``see``,
``plan``, ``play``, ``cluster``, ``export-ompl``, ``scenarios``."""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

from arena_planners.arena.game import scenarios
from arena_planners.arena.game.scenario import Scenario
from arena_planners.core.defaults import ROBOT_RADIUS


def load_scenario(name: str, seed: int) -> Scenario:
    """A scenario from a family name and seed, or from a TOML file path."""
    if name.endswith(".toml") or Path(name).is_file():
        return Scenario.load(name)
    return scenarios.generate(name, seed)


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        default="course",
        help=f"a family ({', '.join(scenarios.families())}) or a scenario .toml file "
        "(default: course)",
    )
    p.add_argument("--seed", type=int, default=0, help="generator seed (default: 0)")


def _cmd_render(args: argparse.Namespace) -> int:
    from arena_planners.arena.game.render import render, save_png
    from arena_planners.arena.game.world import World

    world = World(load_scenario(args.scenario, args.seed))
    frame = render(
        world,
        noise=args.noise,
        lighting=args.lighting,
        seed=args.seed,
        style=args.style,
        sprites=args.sprites,
    )
    save_png(frame, args.out)
    print(
        f"wrote {args.out} ({frame.shape[1]}x{frame.shape[0]}, scenario "
        f"{world.scenario.name}, {len(world.obstacles)} obstacles)"
    )
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from arena_planners import planners
    from arena_planners.arena.compare.figures import draw_plans
    from arena_planners.arena.compare.problems import planning_problem
    from arena_planners.arena.game.render import render, save_png
    from arena_planners.arena.game.world import World

    scenario = load_scenario(args.scenario, args.seed)
    problem = planning_problem(
        scenario, robot_radius=args.radius, seed=args.seed, time_limit=args.time_limit
    )
    optimum = planners.make("tangent").plan(problem)
    plans = [planners.make(name).plan(problem) for name in args.planner or ["asia"]]
    frame = render(World(scenario), seed=args.seed)
    save_png(
        draw_plans(frame, problem, plans, optimum.length if optimum.solved else None), args.out
    )
    best = f"{optimum.length:.1f} px" if optimum.solved else "infeasible"
    print(
        f"{scenario.name}: start ({problem.start[0]:.1f}, {problem.start[1]:.1f}) -> goal "
        f"({problem.goal[0]:.1f}, {problem.goal[1]:.1f}), robot radius {args.radius:g}, "
        f"optimum {best}"
    )
    for plan in plans:
        ratio = (
            f"{plan.length / optimum.length:.4f} x opt" if plan.solved and optimum.solved else ""
        )
        print(
            f"  {plan.planner:22s} {plan.status:11s} {plan.length:9.1f} px  {ratio:14s} "
            f"{plan.time * 1e3:8.2f} ms  {plan.collision_checks:7d} checks"
            f"  {plan.reason}"
        )
    print(f"wrote {args.out}")
    return 0


def _cmd_see(args: argparse.Namespace) -> int:
    from arena_planners import vision
    from arena_planners.arena.compare.figures import draw_scene
    from arena_planners.arena.game.render import load_png, save_png

    frame = load_png(args.frame)
    scene = vision.perceive(frame, team=args.team)
    print(scene.report([tuple(q) for q in args.free or []]))
    if args.course_frame:
        from arena_planners.arena.game.course_frame import to_course

        h = frame.shape[0]
        print("in the course simulator's frame (y up, pixel centres at whole numbers):")
        for name, pose in (("self", scene.self_pose), ("enemy", scene.enemy_pose)):
            if pose is None:
                print(f"{name}_position: not seen")
            else:
                x, y, theta = to_course(pose, h)
                print(f"{name}_position: {x:.3f}, {y:.3f}, {theta:.6f},")
    if args.overlay:
        save_png(draw_scene(frame, scene), args.overlay)
        print(f"wrote {args.overlay}")
    return 0


def _team(args: argparse.Namespace, role: str, tactic: str):
    from arena_planners.arena.match import Team

    get = lambda key: getattr(args, f"{role}_{key}")  # noqa: E731
    return Team(
        tactic=get("tactic") or tactic,
        planner=get("planner"),
        controller=get("controller"),
        perception=get("perception"),
        robot_radius=args.radius,
    )


def _cmd_play(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare.figures import match_frames, save_gif
    from arena_planners.arena.match import MatchSpec, play

    spec = MatchSpec(
        scenario=args.scenario,
        scenario_seed=args.seed,
        attacker=_team(args, "attacker", "attack"),
        hider=_team(args, "hider", "hide"),
        time_limit=args.time_limit,
        seed=args.seed,
        noise=args.noise,
        lighting=args.lighting,
    )
    result = play(spec, record=bool(args.gif), frame_every=args.frame_every)
    print(result.summary())
    if args.gif:
        save_gif(
            match_frames(result, f"{args.scenario}-{args.seed}"),
            args.gif,
            fps=1.0 / (spec.control_period * args.frame_every),
        )
        print(f"wrote {args.gif} ({len(result.frames)} frames)")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare import config as config_mod
    from arena_planners.arena.compare import report, runner
    from arena_planners.arena.compare.store import Store

    if args.print_default_config:
        print(config_mod.default_text(), end="")
        return 0
    config = config_mod.load(args.config)
    out = Path(args.out or config.out_folder or "arena-results")
    store = Store(out / "results.sqlite")
    print(
        f"config {config.source} ({config.hash}): "
        f"{', '.join(f'{e.name} ({e.kind})' for e in config.experiments)}; "
        f"results in {out / 'results.sqlite'}",
        file=sys.stderr,
    )
    try:
        counts = runner.run(
            config,
            store,
            workers=args.workers,
            quiet=args.quiet,
            scheduler=args.scheduler,
            retry_failed=not args.keep_failed,
        )
    except KeyboardInterrupt:
        print(
            "interrupted: finished trials are stored; run the same command to resume",
            file=sys.stderr,
        )
        return 130
    print(summary(counts))
    if not args.no_report:
        md, page = report.build(store, out, config.text)
        print(f"report: {page} and {md}")
    store.close()
    if counts["failed"] and not counts["ok"]:
        print(
            f"every trial attempted failed ({counts['failed']}): their errors are in the results "
            "and the report's failed trials",
            file=sys.stderr,
        )
        return 1
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare import report
    from arena_planners.arena.compare.store import Store

    db = Path(args.results)
    if not db.is_file():
        raise ValueError(f"{db}: no results database")
    store = Store(db)
    out = Path(args.out) if args.out else db.parent
    out.mkdir(parents=True, exist_ok=True)
    md, page = report.build(store, out)
    print(f"report: {page} and {md}")
    return 0


def summary(counts: dict[str, int]) -> str:
    """The sweep's closing line: what was stored before, attempted, succeeded and failed."""
    attempted = counts["ok"] + counts["failed"]
    retried = (
        f"; {counts['retried']} of those attempted had failed before" if counts["retried"] else ""
    )
    return (
        f"trials: {counts['trials']} ({counts['skipped']} already stored; {attempted} "
        f"attempted: {counts['ok']} succeeded, {counts['failed']} failed{retried})"
    )


def _cmd_recover(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare.store import NothingRecovered, recover

    src = Path(args.results)
    dst = Path(args.out) if args.out else src.with_name(f"{src.stem}.recovered{src.suffix}")
    try:
        kept = recover(src, dst)
    except NothingRecovered as e:
        print(f"arena recover: {e}", file=sys.stderr)
        return 1
    rows = ", ".join(f"{n} {kind}" for kind, n in kept.items())
    print(f"{dst}: {rows} rows read from {src} (which is left as it is)")
    return 0


def _cmd_cluster(args: argparse.Namespace) -> int:
    try:
        from distributed import LocalCluster
    except ImportError:
        raise ValueError("arena cluster needs Dask: pip install 'arena-planners[dask]'") from None
    cluster = LocalCluster(
        n_workers=args.workers,
        threads_per_worker=args.threads,
        host=args.host,
        scheduler_port=args.port,
        dashboard_address=None,
        processes=True,
    )
    print(
        f"Dask cluster at {cluster.scheduler_address} with {args.workers} workers; run\n"
        f"  arena compare --scheduler {cluster.scheduler_address}\nCtrl-C stops it.",
        flush=True,
    )
    try:
        import time

        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        cluster.close()
    return 0


def _cmd_export_ompl(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare.ompl_export import export

    db = export(args.results, args.out, args.version)
    print(f"wrote OMPL benchmark logs and {db} (open it in Planner Arena)")
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
    width = max(len(f) for f in scenarios.families()) + 2
    for family in scenarios.families():
        text = textwrap.fill(
            scenarios.describe(family), 96, initial_indent=family.ljust(width),
            subsequent_indent=" " * width,
        )  # fmt: skip
        print(text)
    return 0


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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="arena",
        description="Compare path planners and controllers on a two-robot "
        "laser-tag game seen by an overhead camera.",
    )
    parser.add_argument(
        "--version", action="version", version=f"%(prog)s (arena-planners) {_version()}"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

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
    p.set_defaults(func=_cmd_render)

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
    p.set_defaults(func=_cmd_plan)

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
        "--course-frame",
        action="store_true",
        help="also print the poses in the course simulator's frame (y up)",
    )
    p.set_defaults(func=_cmd_see)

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
    p.add_argument("--frame-every", type=int, default=3, help="ticks per animation frame")
    p.set_defaults(func=_cmd_play)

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
    p.set_defaults(func=_cmd_compare)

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
    p.set_defaults(func=_cmd_cluster)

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
    p.set_defaults(func=_cmd_export_ompl)

    p = sub.add_parser(
        "report",
        help="rebuild the report from stored results",
        description="Rebuild report.html and report.md from a results database.",
    )
    p.add_argument("results", help="a results.sqlite written by arena compare")
    p.add_argument("--out", help="output folder (default: the database's folder)")
    p.set_defaults(func=_cmd_report)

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
    p.set_defaults(func=_cmd_recover)

    p = sub.add_parser(
        "scenarios",
        help="list the scenario families",
        description="List the scenario families that --scenario accepts.",
    )
    p.set_defaults(func=_cmd_scenarios)
    return parser


_announcing = False


def announce_compiling(stream=None) -> None:
    """Say so, once, when numba compiles a kernel in this process: the first run after an
    install compiles them (about a minute for vision, the slowest) and caches them; later
    runs load the cache."""
    from numba.core import event

    global _announcing
    if _announcing:
        return
    _announcing = True
    pid, said = os.getpid(), []

    class Notice(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            if not said and os.getpid() == pid:  # not once per forked trial
                said.append(True)
                print(
                    "arena: compiling its kernels with numba on first use (once, up to about "
                    "a minute; later runs load them from numba's cache)",
                    file=stream or sys.stderr,
                    flush=True,
                )

        def on_end(self, ev: event.Event) -> None:
            pass

    event.register("numba:compile", Notice())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``arena`` console script."""
    args = build_parser().parse_args(argv)
    if args.command not in ("scenarios", "cluster", "export-ompl", "recover"):
        announce_compiling()
    try:
        return args.func(args)
    except (ValueError, OSError) as e:  # ConfigError is a ValueError
        print(f"arena {args.command}: error: {e}", file=sys.stderr)
        return 2
