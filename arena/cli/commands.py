"""What each ``arena`` command does, given its parsed arguments; each returns the exit code."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

from arena_planners.arena.game import families, scenarios
from arena_planners.arena.game.scenario import Scenario


def load_scenario(name: str, seed: int) -> Scenario:
    """A scenario from a family (a built-in name, a scenario file, a camera frame or a
    folder of them: :mod:`arena.game.families`) and a seed."""
    if name.endswith(".toml") and not Path(name).is_file():
        return Scenario.load(name)  # the missing file's own error
    return families.scenario(families.resolve(name), seed)


def render(args: argparse.Namespace) -> int:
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


def plan(args: argparse.Namespace) -> int:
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
    if optimum.solved:
        best = f"{optimum.length:.1f} px"
    elif optimum.status == "failed":  # the tangent graph proved there is no path
        best = "infeasible"
    else:  # it ran out of time: nothing is proved
        best = f"unknown ({optimum.reason}; raise --time-limit)"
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


def see(args: argparse.Namespace) -> int:
    from arena_planners import vision
    from arena_planners.arena.compare.figures import draw_scene
    from arena_planners.arena.game.render import load_png, save_png

    frame = load_png(args.frame, max_pixels=args.max_pixels)
    specs = None
    if args.robots:
        from arena_planners.arena.game.robot import RobotSpec

        folder = Path(args.robots)
        specs = {t: RobotSpec.from_sprite(folder / f"robot_{t}.bmp") for t in ("A", "B")}
    scene = vision.perceive(frame, team=args.team, specs=specs)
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


def play(args: argparse.Namespace) -> int:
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


def compare(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare import config as config_mod
    from arena_planners.arena.compare import report, runner
    from arena_planners.arena.compare.paths import refuse_links
    from arena_planners.arena.compare.store import Store

    if args.print_default_config:
        print(config_mod.default_text(), end="")
        return 0
    config = config_mod.load(args.config)
    out = Path(args.out or config.out_folder or "arena-results")
    refuse_links(out, out / "results.sqlite")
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
        try:
            md, page = report.build(store, out, config.text)
        except KeyboardInterrupt:
            print(
                f"interrupted while writing the report: the results are stored; "
                f"`arena report {out / 'results.sqlite'}` writes it",
                file=sys.stderr,
            )
            return 130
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


def report(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare import report
    from arena_planners.arena.compare.store import Store

    db = Path(args.results)
    if not db.is_file():
        raise ValueError(f"{db}: no results database")
    store = Store(db)
    out = Path(args.out) if args.out else db.parent
    out.mkdir(parents=True, exist_ok=True)
    md, page = report.build(store, out)  # (it refuses links inside out)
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


def recover(args: argparse.Namespace) -> int:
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


def cluster(args: argparse.Namespace) -> int:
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


def export_ompl(args: argparse.Namespace) -> int:
    from arena_planners.arena.compare.ompl_export import export

    db = export(args.results, args.out, args.version)
    print(f"wrote OMPL benchmark logs and {db} (open it in Planner Arena)")
    return 0


def list_scenarios(args: argparse.Namespace) -> int:
    width = max(len(f) for f in scenarios.families()) + 2
    for family in scenarios.families():
        text = textwrap.fill(
            scenarios.describe(family), 96, initial_indent=family.ljust(width),
            subsequent_indent=" " * width,
        )  # fmt: skip
        print(text)
    return 0
