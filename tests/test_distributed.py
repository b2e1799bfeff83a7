"""Sweeps on a real Dask cluster (on loopback) give the rows of a local run."""

from distributed import LocalCluster

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.store import Store


def test_dask_cluster_rows_equal_a_local_runs(tmp_path, small_config, key_rows):
    config = cfg.parse(small_config, "small")
    local = Store(tmp_path / "local" / "results.sqlite")
    runner.run(config, local, workers=2, quiet=True)
    local.close()
    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        remote = Store(tmp_path / "dask" / "results.sqlite")
        counts = runner.run(config, remote, quiet=True, scheduler=cluster.scheduler_address)
        assert counts["ok"] == 13 and counts["failed"] == 0
        again = runner.run(config, remote, quiet=True, scheduler=cluster.scheduler_address)
        assert again["skipped"] == 13  # resume works the same way
        remote.close()
    assert key_rows(tmp_path / "dask" / "results.sqlite") == key_rows(
        tmp_path / "local" / "results.sqlite"
    )
