"""Controller step responses, the PI gain sweep, and MPC solve times.

Run: ``python benchmarks/control/run.py [--out step_responses.png] [--sweep]``.

- Step responses from standstill (heading 0) to targets on a grid of 8 directions x
  distances 50, 100, 200 px, for ``pi`` and ``mpc`` (no obstacle): time to reach within
  3 px, overshoot past the target, path length / straight line. Plotted like the course
  report's figure 4.2 (distance to the target against time).
- MPC solve time per step over closed-loop runs round an obstacle (median, p95, max), with
  fatrop and with ipopt, and fatrop with the NLP compiled (``jit=True``, where there is a
  C compiler; its commands against the interpreted one's); the PI controller's time per
  command.
- ``--sweep``: the step-response sweep the PI defaults come from.
"""

from __future__ import annotations

import argparse
import itertools
import math
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from arena_planners import control  # noqa: E402

D, DT = 121.0, 0.05


def step_response(ctl, target, seconds=8.0, start=(320.0, 240.0, 0.0)):
    """Distance to the target over time, time to within 3 px, path length, and overshoot
    (how far the robot went past the target along the approach direction)."""
    pose = np.array(start, dtype=float)
    times, dist, length, t_reach = [0.0], [math.dist(pose[:2], target)], 0.0, math.nan
    u = (np.array(target) - pose[:2]) / max(math.dist(pose[:2], target), 1e-9)
    beyond = 0.0
    for k in range(int(seconds / DT)):
        left, right = ctl.command(pose, target, DT)
        new = control.integrate(pose, left, right, D, DT)
        length += math.dist(new[:2], pose[:2])
        pose = new
        times.append((k + 1) * DT)
        dist.append(math.dist(pose[:2], target))
        beyond = max(beyond, float(np.dot(pose[:2] - np.array(target), u)))
        if math.isnan(t_reach) and dist[-1] < 3.0:
            t_reach = times[-1]
    return np.array(times), np.array(dist), t_reach, length, beyond


def grid():
    for r in (50.0, 100.0, 200.0):
        for k in range(8):
            a = k * math.pi / 4
            yield r, a, (320.0 + r * math.cos(a), 240.0 + r * math.sin(a))


def table_and_plot(out: str) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    print(
        "| controller | reached | median time to 3 px (s) | max (s) | max overshoot (px) "
        "| median path / straight line |"
    )
    print("|---|---|---|---|---|---|")
    for ax, name in zip(axes, ("pi", "mpc"), strict=True):
        reach, ratio, over = [], [], []
        for r, a, target in grid():
            t, d, t_reach, length, beyond = step_response(control.make(name), target)
            reach.append(t_reach)
            ratio.append(length / r)
            over.append(beyond)
            if r == 200.0:
                ax.plot(t, d, label=f"{math.degrees(a):.0f} deg")
        ax.set_title(f"{name}: distance to a target 200 px away")
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ok = int(np.sum(~np.isnan(reach)))
        print(
            f"| {name} | {ok}/{len(reach)} | {np.nanmedian(reach):.2f} | {np.nanmax(reach):.2f} | "
            f"{max(over):.2f} | {np.median(ratio):.3f} |"
        )
    axes[0].set_ylabel("distance (px)")
    axes[1].legend(title="direction", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"\nwrote {out}")


def mpc_times() -> None:
    obstacle = np.array([[320.0, 240.0, 35.5]])
    print(
        "\n| solver | solves | median (ms) | p95 (ms) | max (ms) | failures | median iterations |"
    )
    print("|---|---|---|---|---|---|---|")
    from arena_planners.control.mpc import c_compiler

    runs = [("fatrop", False), ("ipopt", False)]
    if c_compiler() is not None:
        runs.append(("fatrop", True))  # the NLP compiled to machine code (jit=True)
    commands = {}
    for solver, jit in runs:
        times, fails, iters, out = [], 0, [], []
        if jit:  # the first solve compiles the NLP (seconds): not timed
            warm = control.make("mpc", obstacles=obstacle, solver=solver, jit=jit)
            warm.command(np.array([100.0, 100.0, 0.0]), (200.0, 120.0), DT)
        for k in range(8):
            a = k * math.pi / 4
            u = np.array([math.cos(a), math.sin(a)])
            mpc = control.make("mpc", obstacles=obstacle, solver=solver, jit=jit)
            pose = np.r_[obstacle[0, :2] - 160 * u, a]
            target = obstacle[0, :2] + 160 * u
            for _ in range(160):
                wheels = mpc.command(pose, target, DT)
                out.append(wheels)
                pose = control.integrate(pose, *wheels, D, DT)
            times += mpc.stats["solve_times"]
            fails += mpc.stats["failures"]
            iters += mpc.stats["iterations"]
        commands[solver, jit] = np.array(out)
        ms = np.array(times) * 1e3
        name = mpc.stats["solver"] + (", jit" if jit else "")
        print(
            f"| {name} | {len(ms)} | {np.median(ms):.2f} | "
            f"{np.percentile(ms, 95):.2f} | {ms.max():.2f} | {fails} | {np.median(iters):.0f} |"
        )
    if ("fatrop", True) in commands:
        gap = np.abs(commands["fatrop", True] - commands["fatrop", False]).max()
        print(f"\nfatrop with jit against without: largest command difference {gap:.2e} px/s")
    pi = control.make("pi")
    pose, target = np.array([100.0, 100.0, 0.3]), (400.0, 300.0)
    runs = []
    for _ in range(20):
        t = time.perf_counter()
        for _ in range(1000):
            pi.command(pose, target, DT)
        runs.append((time.perf_counter() - t) / 1000)
    print(f"\nPI controller: {np.median(runs) * 1e6:.1f} us per command (median of 20 x 1000)")


def sweep() -> None:
    print(
        "\n| kp | k_theta | gate (rad) | worst time to 3 px (s) | max distance increase (px) "
        "| worst path / straight |"
    )
    print("|---|---|---|---|---|---|")
    for kp, kt, gate in itertools.product(
        [2, 3, 4, 6], [3, 5, 8, 10], [math.pi / 6, math.pi / 4, math.pi / 3]
    ):
        worst, rise, ratio = 0.0, 0.0, 0.0
        for r, _, target in grid():
            if r != 200.0:
                continue
            ctl = control.make("pi", kp=kp, k_theta=kt, gate_angle=gate)
            _, d, t_reach, length, _ = step_response(ctl, target)
            worst = max(worst, t_reach)
            rise = max(rise, float(np.max(np.diff(d))))
            ratio = max(ratio, length / r)
        print(f"| {kp} | {kt} | {gate:.2f} | {worst:.2f} | {rise:.2f} | {ratio:.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="step_responses.png")
    parser.add_argument("--sweep", action="store_true")
    args = parser.parse_args()
    table_and_plot(args.out)
    mpc_times()
    if args.sweep:
        sweep()


if __name__ == "__main__":
    main()
