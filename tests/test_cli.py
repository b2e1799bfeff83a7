"""The command line, run as a user runs it."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from arena_planners.arena.cli import main
from arena_planners.arena.game.render import load_png
from arena_planners.arena.game.scenarios import generate


def test_render_writes_the_scenarios_frame(tmp_path, capsys):
    out = tmp_path / "frame.png"
    assert main(["render", "--scenario", "course", "--seed", "3", "--out", str(out)]) == 0
    frame = load_png(out)
    assert frame.shape == (480, 640, 3)
    from arena_planners.arena import World, render

    assert np.array_equal(frame, render(World(generate("course", 3)), seed=3))
    assert "wrote" in capsys.readouterr().out


def test_render_from_toml(tmp_path):
    path = tmp_path / "s.toml"
    generate("trap", 1).save(path)
    out = tmp_path / "f.png"
    assert main(["render", "--scenario", str(path), "--out", str(out)]) == 0
    assert out.exists()


def test_scenarios_describes_each_family_in_whole_sentences(capsys):
    from arena_planners.arena.game import scenarios

    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for family in scenarios.families():
        text = scenarios.describe(family)
        assert text.endswith(".") and len(text) > 20, family
        assert " ".join(text.split()) in " ".join(out.split())  # printed whole, wrapped


def test_scenarios_lists_families(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines if not ln.startswith(" ")] == [
        "course",
        "cluttered",
        "trap",
        "corridor",
        "contested",
    ]


def test_bad_scenario_is_a_clear_error(capsys):
    assert main(["render", "--scenario", "maze"]) == 2
    assert "unknown family 'maze'; allowed: a built-in family (course" in capsys.readouterr().err


def test_python_dash_m_and_help():
    res = subprocess.run(
        [sys.executable, "-m", "arena_planners.arena", "render", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "--scenario" in res.stdout and "--out" in res.stdout


def test_plan_draws_several_planners(tmp_path, capsys):
    out = tmp_path / "plan.png"
    code = main(
        [
            "plan",
            "--planner",
            "asia",
            "--planner",
            "tangent",
            "--scenario",
            "trap",
            "--seed",
            "0",
            "--radius",
            "20",
            "--out",
            str(out),
        ]
    )
    assert code == 0 and load_png(out).shape == (480, 640, 3)
    text = capsys.readouterr().out
    assert "asia" in text and "oscillation" in text  # the failure is shown, not hidden
    assert "tangent" in text and "1.0000 x opt" in text


def test_plan_unknown_planner(capsys):
    assert main(["plan", "--planner", "nope", "--out", "/dev/null"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err


def test_see_prints_the_course_printout_and_draws_an_overlay(tmp_path, capsys):
    frame = tmp_path / "frame.png"
    assert main(["render", "--scenario", "course", "--seed", "3", "--out", str(frame)]) == 0
    overlay = tmp_path / "overlay.png"
    code = main(
        [
            "see",
            str(frame),
            "--team",
            "B",
            "--free",
            "5",
            "5",
            "--free",
            "700",
            "5",
            "--overlay",
            str(overlay),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    world_b = generate("course", 3).starts["B"]
    line = next(ln for ln in out.splitlines() if ln.startswith("self_position"))
    assert [float(v) for v in line.split(":")[1].split(",")[:2]] == pytest.approx(
        world_b[:2], abs=0.1
    )
    assert "is 5, 5 free? 1" in out and "is 700, 5 free? 0" in out
    assert load_png(overlay).shape == (480, 640, 3)


def test_version_and_bad_command_line_values(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and "arena-planners" in capsys.readouterr().out
    for argv in (["compare", "--workers", "0"], ["cluster", "--workers", "-2"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2 and "must be an integer >= 1" in capsys.readouterr().err
    out = tmp_path / "x.jpgx"
    assert main(["render", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown extension '.jpgx'" in err and ".png" in err and not out.exists()


def test_a_missing_frame_is_one_clear_line(capfd, tmp_path):
    assert main(["see", str(tmp_path / "missing.png")]) == 2
    err = capfd.readouterr().err  # the file descriptor: OpenCV writes its warnings there
    assert err.startswith("arena see: error:") and "no such file" in err and "WARN" not in err


def test_the_first_run_says_it_is_compiling_and_later_runs_do_not(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))  # a cold cache
    args = [
        sys.executable,
        "-m",
        "arena_planners.arena",
        "render",
        "--out",
        str(tmp_path / "f.png"),
    ]
    first = subprocess.run(args, env=env, capture_output=True, text=True)
    again = subprocess.run(args, env=env, capture_output=True, text=True)
    assert first.returncode == again.returncode == 0
    assert first.stderr.count("compiling its kernels with numba on first use") == 1
    assert "compiling" not in again.stderr


def _huge_png(path, width, height):
    """A tiny PNG whose header claims ``width`` x ``height`` (one row of real data, the
    rest missing): what a decompression bomb looks like from outside."""
    import struct
    import zlib

    def chunk(kind, data):
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    body = zlib.compress(b"\x00" + b"\x00" * 3 * width)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body)
                     + chunk(b"IEND", b""))  # fmt: skip
    return path


def test_an_image_over_the_pixel_limit_is_refused_from_its_header(tmp_path, capsys):
    bomb = _huge_png(tmp_path / "bomb.png", 30000, 30000)
    assert bomb.stat().st_size < 100_000
    assert main(["see", str(bomb)]) == 2
    err = capsys.readouterr().err
    assert "30000 x 30000 pixels (900.0 megapixels) is over the limit of 50,000,000" in err
    small = _huge_png(tmp_path / "wide.png", 1000, 1000)
    assert main(["see", str(small), "--max-pixels", "999999"]) == 2
    assert "over the limit of 999,999 pixels" in capsys.readouterr().err


def test_cli_odds_get_clear_messages(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["play", "--frame-every", "0"])
    assert "--frame-every: must be an integer >= 1, got 0" in capsys.readouterr().err
    assert main(["see", str(tmp_path)]) == 2
    assert "it is a folder, not a file" in capsys.readouterr().err


def test_output_into_a_closed_pipe_ends_quietly(tmp_path):
    # `arena scenarios | head -1`: the reader leaves after one line
    cmd = f"{sys.executable} -m arena_planners.arena scenarios | head -1"
    done = subprocess.run(["bash", "-c", f"set -o pipefail; {cmd}"], capture_output=True,
                          text=True, cwd=tmp_path)  # fmt: skip
    assert done.stdout.startswith("course") and done.stdout.count("\n") == 1
    assert "Broken pipe" not in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_plan_says_unknown_not_infeasible_when_the_optimum_ran_out_of_time(tmp_path, capsys):
    args = ["plan", "--scenario", "cluttered", "--seed", "1", "--planner", "asia",
            "--time-limit", "0.00001", "--out", str(tmp_path / "p.png")]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "optimum unknown (the tangent graph was not built within the time limit" in out
    assert "infeasible" not in out


def test_see_measures_each_robots_markers_from_sprite_files(tmp_path, capsys):
    from arena_planners.arena import RobotSpec, World, render
    from arena_planners.arena.game.course_style import course_sprites
    from arena_planners.arena.game.images import save_png

    specs = {
        "A": RobotSpec(marker_front=6.0, marker_front_lateral=2.5, marker_rear=70.0),
        "B": RobotSpec(marker_front=-4.0, marker_rear=84.0, marker_rear_lateral=-3.0),
    }
    world = World(generate("course", 5), specs)
    course_sprites(specs).save(tmp_path / "robots")
    save_png(render(world), tmp_path / "frame.png")

    def position(args):
        assert main(["see", str(tmp_path / "frame.png"), *args]) == 0
        out = capsys.readouterr().out
        line = next(ln for ln in out.splitlines() if ln.startswith("enemy_position"))
        return [float(v) for v in line.split(":")[1].split(",")[:2]]

    truth = world.pose("B")[:2]
    assert position(["--robots", str(tmp_path / "robots")]) == pytest.approx(truth, abs=0.1)
    assert math.dist(position([]), truth) > 2.0  # the course's layouts are not these
    assert main(["see", str(tmp_path / "frame.png"), "--robots", str(tmp_path / "none")]) == 2
    assert "robot_A.bmp" in capsys.readouterr().err
