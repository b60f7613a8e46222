"""sweep() and merge(): the CLI's bytes, the arrays, shards, xarray, boundary."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import intertrack as it
from conftest import SCENARIOS, parse_csv

X = "period=0.05:0.4:5"
Y = "duty=0.2:0.8:4"
SETS = {"theta0": 2, "t_end": 4}
CLI_SETS = ["--set", "theta0=2", "--t-end", "4"]


def base():
    return it.Scenario.from_file(str(SCENARIOS / "paper.toml")).set(SETS)


def cli_sweep(cli, *extra):
    cli.run("sweep", "--scenario", str(SCENARIOS / "paper.toml"), *CLI_SETS, "--x", X, "--y", Y, "-q", *extra)


def test_to_csv_is_the_cli_bytes_and_the_arrays_its_numbers(cli):
    cli_sweep(cli, "--out", "atlas.csv")
    data = cli.file("atlas.csv").read_bytes()
    atlas = it.sweep(base(), X, Y)
    assert atlas.to_csv() == data
    csv = parse_csv(data)
    ny, nx = len(atlas.y), len(atlas.x)
    assert (atlas.x_key, atlas.y_key) == ("period", "duty")
    assert atlas.x.tobytes() == np.array([float(v) for v in csv["period"][:nx]]).tobytes()
    assert atlas.y.tobytes() == np.array([float(v) for v in csv["duty"][::nx]]).tobytes()
    assert atlas.status.shape == (ny, nx)
    assert list(atlas.status.ravel()) == csv["status"]
    assert atlas.metrics == list(csv)[3:]
    for metric in atlas.metrics:
        grid = atlas[metric]
        assert grid.shape == (ny, nx) and grid.dtype == np.float64
        fields = csv[metric]
        if metric.startswith("holds_"):
            expected = [math.nan if f == "" else float(f == "true") for f in fields]
        else:
            expected = [math.nan if f == "" else float(f) for f in fields]
        assert grid.ravel().tobytes() == np.array(expected).tobytes(), metric


def test_axis_tuples_and_a_one_axis_sweep(cli):
    cli.run("sweep", "--scenario", str(SCENARIOS / "paper.toml"), *CLI_SETS, "--x", "rho=4:16:6", "--log-x", "-q", "--out", "one.csv")
    atlas = it.sweep(base(), ("rho", 4, 16, 6), log_x=True)
    assert atlas.to_csv() == cli.file("one.csv").read_bytes()
    assert atlas.y is None and atlas.y_key is None
    assert atlas["peak_v"].shape == (6,)


def test_a_shard_is_the_cli_part_and_parts_merge_exactly_in_any_order(cli, tmp_path):
    cli_sweep(cli, "--out", "whole.csv")
    whole = cli.file("whole.csv").read_bytes()
    parts = []
    for i in (1, 2, 3):
        cli_sweep(cli, "--shard", f"{i}/3", "--out", f"part_{i}.csv")
        part = it.sweep(base(), X, Y, shard=(i, 3))
        assert part.shard == (i, 3)
        assert part.to_csv() == cli.file(f"part_{i}.csv").read_bytes()
        parts.append(part)
    for order in itertools.permutations(parts):
        assert it.merge(order).to_csv() == whole
    # Bytes and paths work as well as Atlas objects.
    paths = [str(cli.file(f"part_{i}.csv")) for i in (3, 1, 2)]
    merged = it.merge(paths)
    assert merged.to_csv() == whole and merged.shard is None
    assert it.merge([p.to_csv() for p in parts]).to_csv() == whole
    # Outside its block a shard's grid is NaN and its status empty.
    assert np.isnan(parts[0]["peak_v"]).sum() > 0
    assert "" in set(parts[0].status.ravel())


def test_missing_repeated_or_foreign_parts_raise_the_cli_message(cli):
    parts = [it.sweep(base(), X, Y, shard=(i, 3)) for i in (1, 2, 3)]
    for i in (1, 2, 3):
        cli.file(f"p{i}.csv").write_bytes(parts[i - 1].to_csv())
    foreign = it.sweep(base().set(rho=12.0), X, Y, shard=(2, 3))
    cli.file("f2.csv").write_bytes(foreign.to_csv())
    for names in (["p1.csv", "p3.csv"], ["p1.csv", "p2.csv", "p2.csv", "p3.csv"], ["p1.csv", "f2.csv", "p3.csv"]):
        expected = cli.error_line("sweep", "merge", *[str(cli.file(n)) for n in names], "--out", "m.csv")
        with pytest.raises(it.ScenarioError) as e:
            it.merge([str(cli.file(n)) for n in names])
        assert str(e.value) == expected
    with pytest.raises(it.ScenarioError, match="give at least one part"):
        it.merge([])


def test_bad_axes_and_shards_raise_the_cli_message(cli):
    for args, call in [
        (["--x", "period=0.5:0.1"], lambda: it.sweep(base(), "period=0.5:0.1")),
        (["--x", "nope=1:2:3"], lambda: it.sweep(base(), "nope=1:2:3")),
        (["--x", X, "--log-y"], lambda: it.sweep(base(), X, log_y=True)),
        (["--x", X, "--shard", "4/3"], lambda: it.sweep(base(), X, shard=(4, 3))),
        (["--x", "period=0.1:0.2:2", "--shard", "3/3"], lambda: it.sweep(base(), "period=0.1:0.2:2", shard=(3, 3))),
    ]:
        expected = cli.error_line("sweep", "--scenario", str(SCENARIOS / "paper.toml"), *CLI_SETS, *args, "--out", "x.csv")
        with pytest.raises(it.ScenarioError) as e:
            call()
        assert str(e.value) == expected, args
    for n in (0, -1):
        with pytest.raises(it.ScenarioError, match=f"threads={n}: must be ≥ 1"):
            it.sweep(base(), X, threads=n)


def test_one_thread_and_every_core_give_the_same_bits():
    assert it.sweep(base(), X, Y, threads=1).to_csv() == it.sweep(base(), X, Y).to_csv()


def test_to_xarray_has_the_axes_as_dims_and_the_scenario_in_attrs():
    atlas = it.sweep(base(), X, Y)
    ds = atlas.to_xarray()
    assert ds["settling_time"].dims == ("duty", "period")
    assert set(atlas.metrics) | {"status"} == set(ds.data_vars)
    assert ds["period"].values.tobytes() == atlas.x.tobytes()
    assert ds["active_fraction"].values.tobytes() == atlas["active_fraction"].tobytes()
    assert it.Scenario.from_toml(ds.attrs["scenario"]) == base()


def test_boundary_is_a_list_of_point_arrays_in_the_plane():
    atlas = it.sweep(it.Scenario.paper().set(theta0=2, t_end=1), "period=0.02:0.5:4", "duty=0.1:0.9:3")
    for reading in ("proof", "printed"):
        lines = atlas.boundary(reading)
        assert lines, reading
        for line in lines:
            assert line.ndim == 2 and line.shape[1] == 2
            assert np.all(np.isfinite(line))
    with pytest.raises(ValueError, match="proof"):
        atlas.boundary("other")
