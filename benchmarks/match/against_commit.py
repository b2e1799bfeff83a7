"""Match speed here against match speed at another commit, interleaved on one core.

Run: ``python benchmarks/match/against_commit.py BASE [--seeds 10] [--long-seeds 3]
[--rounds 3] [--rows quick long] [--perception truth vision] [--controllers pi mpc]
[--core 0]`` from a git checkout.

The library as it was at commit ``BASE`` is exported to a temporary directory; two worker
processes, one importing it and one importing the working tree's, are pinned to the same
core and take turns: every row of :mod:`run`'s ``--speed`` tables (the same matches) is
played by one, then the other, ``rounds`` times, the order alternating. So the machine's
speed, which varies by up to 2x from hour to hour here, falls on both alike, and neither
shares its core. Each worker first plays a few short matches (vision on every row's seeds,
MPC), so that no compilation or solver build is timed. Prints per row the simulated seconds
per wall second of each (medians over the rounds), their ratio (median, and the smallest
and largest of the rounds), and whether both played the same matches (outcome, time, every
pose of both robots): a change meant only for speed must say ``same``.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("arena", "control", "core", "planners", "vision")
#: perception label -> (perception, vision_refresh)
PERCEPTIONS = {"vision (tracker)": ("vision", 1.0), "truth": ("truth", 1.0)}


def export(commit: str, into: Path) -> Path:
    """The library's packages at ``commit`` as an importable ``arena_planners`` under
    ``into``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, *PACKAGES], check=True, capture_output=True
    ).stdout
    target = into / "arena_planners"
    target.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(target, filter="data")
    return into


def rows(kinds, perceptions, controllers, seeds: int, long_seeds: int) -> list[dict]:
    """The rows to time: ``quick`` (attack v hide, asia and rrtconnect, 60 s) and ``long``
    (wander v hide, 10 s), per perception and controller, as ``--speed`` plays them."""
    out = []
    for kind in kinds:
        planners = ("asia", "rrtconnect") if kind == "quick" else ("wander v hide",)
        for planner in planners:
            for label in perceptions:
                for controller in controllers:
                    out.append(
                        {
                            "kind": kind,
                            "planner": planner,
                            "label": label,
                            "controller": controller,
                            "seeds": seeds if kind == "quick" else long_seeds,
                        }
                    )
    return out


# --- the worker: plays what it is sent, in whichever library it imports -----------------


def _specs(row: dict):
    from arena_planners.arena.match import MatchSpec, Team

    perception, refresh = PERCEPTIONS[row["label"]]
    c = row["controller"]
    if row["kind"] == "quick":
        p = row["planner"]
        teams = lambda: (Team("attack", p, c, perception), Team("hide", p, c, perception))  # noqa: E731
        limit = 60.0
    else:
        teams = lambda: (  # noqa: E731
            Team("wander", "asia", c, perception),
            Team("hide", "rrtconnect", c, perception),
        )
        limit = 10.0
    return [
        MatchSpec("course", s, *teams(), time_limit=limit, seed=s, vision_refresh=refresh)
        for s in range(row["seeds"])
    ]


def _digest(result) -> str:
    h = hashlib.sha1(f"{result.outcome} {result.winner} {result.time!r}".encode())
    for team in sorted(result.trajectories):
        h.update(result.trajectories[team].tobytes())
    return h.hexdigest()


def worker(core: int) -> None:
    import time

    import arena_planners.arena as where
    from arena_planners.arena.match import MatchSpec, Team, play

    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {core})
    print(json.dumps({"library": str(Path(where.__file__).parents[1])}), flush=True)
    for line in sys.stdin:
        message = json.loads(line)
        if message["do"] == "warm":
            for s in range(message["seeds"]):
                for perception in ("vision", "truth"):
                    teams = (
                        Team("attack", "asia", "mpc", perception),
                        Team("hide", "asia", "pi", perception),
                    )
                    play(MatchSpec("course", s, *teams, time_limit=0.2, seed=s))  # fmt: skip
            print(json.dumps({"ok": True}), flush=True)
            continue
        sim = wall = 0.0
        ticks, digests = 0, []
        for spec in _specs(message["row"]):
            t = time.perf_counter()
            result = play(spec)
            wall += time.perf_counter() - t
            sim, ticks = sim + result.time, ticks + result.ticks
            digests.append(_digest(result))
        print(
            json.dumps({"sim": sim, "wall": wall, "ticks": ticks, "digests": digests}), flush=True
        )


# --- the driver ---------------------------------------------------------------------------


class _Worker:
    def __init__(self, pythonpath: str | None, core: int):
        env = dict(os.environ)
        if pythonpath is not None:
            env["PYTHONPATH"] = pythonpath + os.pathsep + env.get("PYTHONPATH", "")
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", "--core", str(core)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
            cwd=tempfile.gettempdir(),
        )  # fmt: skip
        self.library = self._read()["library"]

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("a benchmark worker stopped (see its error above)")
        return json.loads(line)

    def ask(self, message: dict) -> dict:
        self.proc.stdin.write(json.dumps(message) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", nargs="?", help="the commit to compare with (e.g. HEAD~3)")
    parser.add_argument("--seeds", type=int, default=10, help="course seeds of the quick rows")
    parser.add_argument("--long-seeds", type=int, default=3, help="course seeds of the long rows")
    parser.add_argument("--rounds", type=int, default=3, help="turns each side plays each row")
    parser.add_argument("--rows", nargs="+", choices=("quick", "long"), default=["quick", "long"])
    parser.add_argument(
        "--perception", nargs="+", choices=tuple(PERCEPTIONS), default=list(PERCEPTIONS)
    )
    parser.add_argument("--controllers", nargs="+", choices=("pi", "mpc"), default=["pi", "mpc"])
    parser.add_argument("--core", type=int, default=0, help="the core both workers run on")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.core)
        return
    if args.base is None:
        parser.error("give the commit to compare with")
    with tempfile.TemporaryDirectory() as tmp:
        base_dir = export(args.base, Path(tmp))
        sides = {"base": _Worker(str(base_dir), args.core), "here": _Worker(None, args.core)}
        if not sides["base"].library.startswith(str(base_dir)):
            raise RuntimeError(f"the base worker imported {sides['base'].library}")
        for side in sides.values():
            side.ask({"do": "warm", "seeds": args.seeds})
        print(f"base: {args.base}; here: the working tree ({sides['here'].library}); one core")
        print()
        print(
            "| rows | planner | perception | controller | ticks | base sim s per wall s "
            "| here sim s per wall s | here / base | smallest, largest | matches |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|")
        for row in rows(args.rows, args.perception, args.controllers, args.seeds, args.long_seeds):
            speed = {"base": [], "here": []}
            digests, ticks = {}, {}
            for r in range(args.rounds):
                for name in ("base", "here") if r % 2 == 0 else ("here", "base"):
                    out = sides[name].ask({"do": "row", "row": row})
                    speed[name].append(out["sim"] / out["wall"])
                    digests[name], ticks[name] = out["digests"], out["ticks"]
            ratios = [h / b for h, b in zip(speed["here"], speed["base"], strict=True)]
            same = "same" if digests["base"] == digests["here"] else "differ"
            print(
                f"| {row['kind']} | {row['planner']} | {row['label']} | {row['controller']} "
                f"| {ticks['here']} | {statistics.median(speed['base']):.1f} "
                f"| {statistics.median(speed['here']):.1f} | {statistics.median(ratios):.2f} "
                f"| {min(ratios):.2f}, {max(ratios):.2f} | {same} |",
                flush=True,
            )
        for side in sides.values():
            side.close()


if __name__ == "__main__":
    main()
