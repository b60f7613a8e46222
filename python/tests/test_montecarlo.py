"""montecarlo(): the CLI's CSV bytes and JSON summary."""

from __future__ import annotations

import json

import numpy as np
import pytest

import intertrack as it
from conftest import SCENARIOS, parse_csv

SC = ["--scenario", str(SCENARIOS / "gritsbot.toml"), "--set", "digital.noise_position=0.005", "--t-end", "3"]


def scenario():
    return it.Scenario.from_file(SCENARIOS / "gritsbot.toml").set({"digital.noise_position": 0.005, "t_end": 3})


def test_bands_and_summary_equal_the_cli(cli):
    cli.run("montecarlo", *SC, "--runs", "24", "--seed", "7", "-q", "--out", "mc.csv", "--json", "mc.json")
    mc = it.montecarlo(scenario(), runs=24, seed=7)
    data = cli.file("mc.csv").read_bytes()
    assert mc.to_csv() == data
    assert mc.summary == json.loads(cli.file("mc.json").read_text())
    csv = parse_csv(data)
    assert mc.columns == list(csv)
    assert mc.t.tobytes() == mc["t"].tobytes()
    for name in mc.columns:
        assert mc[name].tobytes() == np.array([float(v) for v in csv[name]]).tobytes(), name


def test_threads_do_not_change_the_bits():
    a = it.montecarlo(scenario(), runs=12, seed=3, threads=1)
    b = it.montecarlo(scenario(), runs=12, seed=3)
    assert a.to_csv() == b.to_csv() and a.summary == b.summary


def test_bad_studies_raise_the_cli_message(cli):
    for args, call in [
        (["--runs", "0"], lambda: it.montecarlo(scenario(), runs=0)),
    ]:
        expected = cli.error_line("montecarlo", *SC, *args, "--out", "x.csv")
        with pytest.raises(it.ScenarioError) as e:
            call()
        assert str(e.value) == expected
    expected = cli.error_line("montecarlo", "--runs", "3", "--out", "x.csv")
    with pytest.raises(it.ScenarioError) as e:
        it.montecarlo(it.Scenario.paper(), runs=3)
    assert str(e.value) == expected


def test_negative_counts_raise_scenario_error_not_overflow():
    for kwargs, text in (({"runs": -1}, "runs=-1"), ({"seed": -2}, "seed=-2"), ({"threads": -3}, "threads=-3")):
        with pytest.raises(it.ScenarioError, match=text):
            it.montecarlo(scenario(), **{"runs": 2, **kwargs})


def test_progress_true_draws_a_tqdm_bar(capsys):
    it.montecarlo(scenario(), runs=8, seed=1, progress=True)
    assert "Monte Carlo" in capsys.readouterr().err
