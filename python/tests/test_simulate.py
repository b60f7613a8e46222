"""simulate(): the arrays and JSON sections equal what the CLI writes."""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np
import pytest

import intertrack as it
from conftest import SCENARIOS, parse_csv

CASES = [
    ("paper", ["theta0=2", "t_end=10"]),
    ("sliding", ["t_end=8", "sample_dt=0.005"]),
    ("gritsbot", ["t_end=4", "digital.noise_position=0.004"]),
    ("aperiodic", ["t_end=6"]),
]


def typed(text):
    """A --set value as the TOML number it reads as."""
    try:
        return int(text)
    except ValueError:
        return float(text)


def scenario_for(name, sets):
    sc = it.Scenario.from_file(str(SCENARIOS / f"{name}.toml"))
    return sc.set({k: typed(v) for k, v in (s.split("=") for s in sets)})


@pytest.mark.parametrize("name,sets", CASES)
def test_columns_equal_the_cli_csv_bit_for_bit(cli, name, sets):
    args = ["simulate", "--scenario", str(SCENARIOS / f"{name}.toml"), "-q"]
    for s in sets:
        args += ["--set", s]
    cli.run(*args, "--out", "run.csv", "--json", "run.json")
    csv = parse_csv(cli.file("run.csv").read_bytes())
    run = it.simulate(scenario_for(name, sets))
    assert run.columns == list(csv)
    assert len(run) == len(csv["t"])
    for column in run.columns[:-1]:
        expected = np.array([float(v) for v in csv[column]])
        got = run[column]
        assert got.dtype == np.float64
        assert got.tobytes() == expected.tobytes(), column
    assert list(run["mode"]) == csv["mode"]
    summary = json.loads(cli.file("run.json").read_text())
    assert run.metrics == summary["metrics"]
    assert run.theorem == summary["theorem"]
    assert run.solver == summary["solver"]
    assert run.contraction == summary["contraction"]


def test_t_end_and_sample_dt_are_the_cli_flags(cli):
    cli.run("simulate", "--set", "theta0=2", "--t-end", "3", "--sample-dt", "0.02", "-q", "--out", "a.csv")
    csv = parse_csv(cli.file("a.csv").read_bytes())
    run = it.simulate(it.Scenario.paper().set(theta0=2), t_end=3, sample_dt=0.02)
    assert run["t"].tobytes() == np.array([float(v) for v in csv["t"]]).tobytes()
    assert run["lyapunov"].tobytes() == np.array([float(v) for v in csv["lyapunov"]]).tobytes()


def test_theorem_without_simulating_is_the_json_section(cli):
    cli.run("simulate", "--scenario", str(SCENARIOS / "theorem-fails.toml"), "--t-end", "1", "-q", "--out", "x.csv", "--json", "x.json")
    summary = json.loads(cli.file("x.json").read_text())
    assert it.theorem(it.Scenario.shipped("theorem-fails")) == summary["theorem"]


def test_arrays_are_read_only_and_unknown_columns_raise_key_error():
    run = it.simulate(it.Scenario.paper(), t_end=1)
    with pytest.raises(ValueError):
        run["t"][0] = 1.0
    with pytest.raises(KeyError, match="no such column"):
        run["nope"]


def test_pandas_and_polars_frames_hold_the_same_columns():
    run = it.simulate(it.Scenario.paper().set(theta0=2), t_end=2)
    df = run.to_pandas()
    assert list(df.columns) == run.columns
    assert df["x_n"].to_numpy().tobytes() == run["x_n"].tobytes()
    pl = run.to_polars()
    assert pl.columns == run.columns
    assert pl["omega"].to_numpy().tobytes() == run["omega"].tobytes()


def test_a_missing_frame_library_is_a_one_line_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    run = it.simulate(it.Scenario.paper(), t_end=1)
    with pytest.raises(ImportError) as e:
        run.to_pandas()
    assert str(e.value) == "Run.to_pandas() needs pandas, which is not installed: pip install pandas"


def test_a_run_that_fails_raises_simulation_error():
    # A step budget too small for the horizon but above the up-front
    # estimate (t_end / h_max = 400 steps): the run stops midway.
    sc = it.Scenario.paper().set({"theta0": 2, "simulation.max_steps": 400})
    with pytest.raises(it.SimulationError, match="^scenario paper: ") as e:
        it.simulate(sc)
    assert isinstance(e.value, RuntimeError) and isinstance(e.value, it.IntertrackError)


def test_simulate_releases_the_gil_for_the_whole_run():
    # A long run (about 0.7 s of integration) in a thread, while this thread
    # keeps running Python: with the GIL held across the call, this loop
    # would stall for the whole run. Not a speed test: the longest stall is
    # compared with the run's own duration, whatever the machine's load.
    sc = it.Scenario.shipped("sliding").set(t_end=10000)
    it.simulate(sc.set(t_end=10))  # warm up
    span = {}

    def one():
        span["start"] = time.perf_counter()
        it.simulate(sc)
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=one)
    worker.start()
    stamps = []
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    inside = [t for t in stamps if span["start"] <= t <= span["end"]]
    run = span["end"] - span["start"]
    assert len(inside) > 100, (len(inside), run)
    gaps = [b - a for a, b in zip(inside, inside[1:])]
    gaps.append(inside[0] - span["start"])
    gaps.append(span["end"] - inside[-1])
    assert max(gaps) < 0.5 * run, (max(gaps), run)
