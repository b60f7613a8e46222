"""intertrack.dask.sweep on a LocalCluster of two processes equals the local sweep."""

from __future__ import annotations

import pytest

import intertrack as it

distributed = pytest.importorskip("dask.distributed")


def test_dask_sweep_equals_the_local_sweep_bit_for_bit():
    import intertrack.dask

    sc = it.Scenario.paper().set(theta0=2, t_end=3)
    x, y = "period=0.05:0.4:6", "duty=0.2:0.8:5"
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        atlas = intertrack.dask.sweep(client, sc, x=x, y=y, shards=4)
        with pytest.raises(it.ScenarioError, match="more shards than"):
            intertrack.dask.sweep(client, sc, x="period=0.1:0.2:2", shards=3)
    local = it.sweep(sc, x, y)
    assert atlas.to_csv() == local.to_csv()
    assert atlas.shard is None
