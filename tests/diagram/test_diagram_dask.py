"""A diagram on a Dask cluster equals the local run (needs the distributed extra)."""
import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from bellopt.diagram import Axis, Grid, compute_diagram  # noqa: E402

GRID = Grid(x=Axis("lr", -1.0, 0.2, 0.3), y=Axis("torque", 150, 550, 200))  # 5 x 3


def test_local_cluster_gives_the_local_table(tmp_path):
    local = compute_diagram(GRID, judge="perceived", launch="quadratic", workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = compute_diagram(GRID, judge="perceived", launch="quadratic", client=client,
                                 chunk_size=2, out_dir=tmp_path)
        # the scheduler-address form opens (and closes) its own client
        by_address = compute_diagram(GRID, judge="perceived", launch="quadratic",
                                     scheduler=cluster.scheduler_address, chunk_size=3)
    pd.testing.assert_frame_equal(remote.table, local.table)
    pd.testing.assert_frame_equal(by_address.table, local.table)
    assert len(list((tmp_path / "chunks").glob("chunk-*.json"))) == 8


def test_unreachable_scheduler_is_a_clear_error(monkeypatch):
    import bellopt.diagram._run as run
    from bellopt import ParameterError

    monkeypatch.setattr(run, "CONNECT_TIMEOUT", "1s")
    with pytest.raises(ParameterError, match="Dask scheduler"):
        compute_diagram(GRID, judge="perceived", scheduler="tcp://127.0.0.1:9")


def test_best_launch_diagram_on_a_local_cluster_equals_the_local_run():
    from bellopt.diagram.best import compute_best_diagram

    grid = Grid(x=Axis("lr", -1.0, 0.0, 1.0), y=Axis("torque", 600, 600, 50))  # 2 cells
    local = compute_best_diagram(grid, workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = compute_best_diagram(grid, client=client, chunk_size=1)
    cols = [c for c in local.table.columns if c != "launch_cpu"]
    pd.testing.assert_frame_equal(remote.table[cols], local.table[cols])
    pd.testing.assert_frame_equal(remote.launches, local.launches)
