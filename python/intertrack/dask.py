"""Sweeps on a Dask cluster: the shards of a sweep as tasks, merged exactly.

>>> from dask.distributed import Client, LocalCluster          # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, processes=True))  # doctest: +SKIP
>>> atlas = intertrack.dask.sweep(client, sc, x="period=0.02:0.5:64",
...                               y="duty=0.1:0.9:64", shards=16)  # doctest: +SKIP

Each task runs ``intertrack.sweep(..., shard=(i, shards))`` on a worker and
returns the part's bytes (what ``intertrack sweep --shard I/N`` writes); the
client merges them with ``intertrack.merge``, so the result equals
``intertrack.sweep`` on one machine bit for bit.
"""

from __future__ import annotations

from typing import Any, Optional, Tuple, Union

from . import Atlas, Scenario, merge
from . import sweep as _sweep

Axis = Union[str, Tuple[str, float, float, int]]


def _part(
    scenario: Scenario,
    x: Axis,
    y: Optional[Axis],
    log_x: bool,
    log_y: bool,
    threads: Optional[int],
    shard: Tuple[int, int],
) -> bytes:
    """One shard, computed on a worker: the part's CSV bytes."""
    atlas = _sweep(
        scenario, x, y, log_x=log_x, log_y=log_y, threads=threads, shard=shard
    )
    return atlas.to_csv()


def sweep(
    client: Any,
    scenario: Scenario,
    x: Axis = "period=0.02:0.5:64",
    y: Optional[Axis] = None,
    *,
    shards: int,
    log_x: bool = False,
    log_y: bool = False,
    threads: Optional[int] = None,
) -> Atlas:
    """Submits the ``shards`` shards of a sweep to a ``dask.distributed`` client
    and merges them: the Atlas equals ``intertrack.sweep(scenario, x, y, ...)``.

    ``threads`` is each worker's thread count (None: every core of the worker).
    """
    if not isinstance(shards, int) or shards < 1:
        from . import ScenarioError

        raise ScenarioError(f"shards={shards!r}: must be an integer ≥ 1")
    futures = [
        client.submit(
            _part, scenario, x, y, log_x, log_y, threads, (i, shards), pure=False
        )
        for i in range(1, shards + 1)
    ]
    parts = client.gather(futures)
    return merge(parts)
