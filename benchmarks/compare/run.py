"""Sweep throughput: local workers and a Dask cluster, and a scaling estimate.

Run: ``python benchmarks/compare/run.py [--seeds 4] [--no-dask]``. The trials are the default
config's planning experiment (its 11 planners on 4 families) for the given seeds, into a
fresh results database each time:

- trials per second with 1 and 2 local workers; parallel efficiency = (rate with 2 / rate
  with 1) / 2;
- the same trials on a Dask ``LocalCluster`` (2 worker processes on loopback): overhead per
  trial = (Dask wall - local wall) x 2 / trials;
- an estimate for the default config with 100 seeds on N workers, from the measured mean
  wall time of a trial (the matches included) and the measured efficiency.
"""

from __future__ import annotations

import argparse
import sqlite3
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.store import Store


def timed(config, workers=None, scheduler=None) -> tuple[float, Path, tempfile.TemporaryDirectory]:
    d = tempfile.TemporaryDirectory()
    store = Store(Path(d.name) / "results.sqlite")
    t = time.perf_counter()
    runner.run(config, store, workers=workers, quiet=True, scheduler=scheduler)
    wall = time.perf_counter() - t
    store.close()
    return wall, Path(d.name) / "results.sqlite", d


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--no-dask", action="store_true")
    args = parser.parse_args()
    base = cfg.load()
    planning = replace(base.experiments[0], seeds=tuple(range(args.seeds)))
    config = replace(base, experiments=(planning,))
    n = len(runner.trials(config))
    walls = {}
    for workers in (1, 2):
        walls[workers], _, d = timed(config, workers=workers)
        d.cleanup()
        print(
            f"local, {workers} worker(s): {n} trials in {walls[workers]:.1f} s = "
            f"{n / walls[workers]:.2f} trials/s"
        )
    efficiency = walls[1] / walls[2] / 2
    print(f"parallel efficiency with 2 workers: {100 * efficiency:.0f}%")
    if not args.no_dask:
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
            processes=True,
        ) as cluster:
            wall, _, d = timed(config, scheduler=cluster.scheduler_address)
            d.cleanup()
        print(
            f"Dask LocalCluster, 2 workers: {n} trials in {wall:.1f} s = {n / wall:.2f} "
            f"trials/s; overhead {1e3 * (wall - walls[2]) * 2 / n:.1f} ms per trial vs "
            f"local workers"
        )
    # the default config (planning and matches): mean wall time per trial, measured
    wall, db, d = timed(base, workers=2)
    con = sqlite3.connect(db)
    per_trial = [
        w
        for t in ("planning", "match")
        for (w,) in con.execute(f"SELECT wall FROM {t} WHERE wall IS NOT NULL")
    ]
    con.close()
    d.cleanup()
    seeds = len(base.experiments[0].seeds)
    total = sum(per_trial) * 100 / seeds
    print(
        f"default config: {len(per_trial)} trials, {sum(per_trial):.1f} s of trial time "
        f"({wall:.1f} s wall on 2 workers). x 100 seeds / {seeds}: {total / 3600:.2f} "
        f"worker-hours; at {100 * efficiency:.0f}% efficiency: "
        + ", ".join(
            f"{workers} workers {total / workers / min(efficiency, 1.0) / 60:.1f} min"
            for workers in (2, 8, 32, 128)
        )
    )


if __name__ == "__main__":
    main()
