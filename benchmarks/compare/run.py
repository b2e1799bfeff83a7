"""Sweep throughput: trials per second with 1 and 2 workers, and the parallel efficiency.

Run: ``python benchmarks/compare/run.py [--seeds 4]``. The trials are the default config's
planning experiment (its 11 planners on 4 families) for the given seeds, into a fresh
results database each time; efficiency = (rate with 2 workers / rate with 1) / 2.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from arena import config as cfg
from arena import sweep
from arena.results import Store


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    args = parser.parse_args()
    base = cfg.load()
    planning = replace(base.experiments[0], seeds=tuple(range(args.seeds)))
    config = replace(base, experiments=(planning,))
    n = len(sweep.trials(config))
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            store = Store(Path(d) / "results.sqlite")
            t = time.perf_counter()
            counts = sweep.run(config, store, workers=workers, quiet=True)
            wall = time.perf_counter() - t
            store.close()
        rates[workers] = n / wall
        print(
            f"{workers} worker(s): {n} trials in {wall:.1f} s = {rates[workers]:.2f} "
            f"trials/s ({counts['failed']} failed)"
        )
    print(f"parallel efficiency with 2 workers: {100 * rates[2] / rates[1] / 2:.0f}%")


if __name__ == "__main__":
    main()
