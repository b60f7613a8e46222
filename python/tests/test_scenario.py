"""Scenario: constructors, immutable set(), get, TOML, save, ==, repr, pickle,
and the exceptions with the CLI's one-line messages."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import pytest

import intertrack as it
from conftest import SCENARIOS


def test_exception_hierarchy():
    assert issubclass(it.IntertrackError, Exception)
    assert issubclass(it.ScenarioError, it.IntertrackError)
    assert issubclass(it.ScenarioError, ValueError)
    assert issubclass(it.SimulationError, it.IntertrackError)
    assert issubclass(it.SimulationError, RuntimeError)
    assert it.ScenarioError.__module__ == "intertrack"


def test_shipped_scenarios_are_the_assets():
    names = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    assert sorted(it.shipped_scenarios()) == names
    for name in names:
        assert it.Scenario.shipped(name) == it.Scenario.from_file(SCENARIOS / f"{name}.toml")
    assert it.Scenario.shipped("paper") == it.Scenario.paper()


def test_set_returns_a_new_validated_scenario_and_leaves_the_old_one():
    paper = it.Scenario.paper()
    moved = paper.set(theta0=2, rho=12.5)
    assert paper.get("theta0") == 0.0
    assert moved.get("robot.theta0") == 2.0
    assert moved.get("rho") == 12.5
    assert moved != paper
    # The mapping is positional-only: any key works as a keyword, d included.
    assert paper.set(d=0.3).get("robot.d") == 0.3
    assert paper.set({"digital.sample_period": 0.033}).get("digital.sample_period") == 0.033
    assert paper.set({}, rho=12.5) == paper.set(rho=12.5)
    # Strings, booleans and lists as in TOML.
    assert paper.set(set="disc").get("controller.set") == "disc"
    listed = paper.set({"schedule.kind": "list", "schedule.widths": [0.05, 0.07]})
    assert listed.get("schedule.widths") == [0.05, 0.07]


def test_get_of_an_absent_optional_section_is_none():
    assert it.Scenario.paper().get("digital.sample_period") is None


def test_bad_keys_and_values_raise_the_cli_message(cli):
    for args, kv in [
        (["--set", "rho=-1"], {"rho": -1}),
        (["--set", "nope=1"], {"nope": 1}),
        (["--set", "schedule.width=0.5"], {"schedule.width": 0.5}),
        (["--set", "set=triangle"], {"set": "triangle"}),
        (["--set", "k1=abc"], {"k1": "abc"}),
    ]:
        expected = cli.error_line("check", *args)
        with pytest.raises(it.ScenarioError) as e:
            it.Scenario.paper().set(kv)
        assert str(e.value) == expected, args


def test_get_of_an_unknown_key_raises_scenario_error():
    with pytest.raises(it.ScenarioError, match="unknown key `nope`"):
        it.Scenario.paper().get("nope")


def test_a_bad_file_raises_the_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[robot]\nd = "far"\n')
    expected = cli.error_line("check", "--scenario", str(bad))
    with pytest.raises(it.ScenarioError) as e:
        it.Scenario.from_file(str(bad))
    assert str(e.value) == expected
    with pytest.raises(it.ScenarioError, match="cannot read scenario file"):
        it.Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(it.ScenarioError, match="no shipped scenario is called `nope`"):
        it.Scenario.shipped("nope")
    with pytest.raises(it.ScenarioError, match=r"^<string>:"):
        it.Scenario.from_toml("[robot\n")


def test_toml_round_trips_and_save_is_atomic(tmp_path):
    sc = it.Scenario.shipped("gritsbot").set(theta0=1.25)
    again = it.Scenario.from_toml(sc.to_toml())
    assert again == sc
    path = tmp_path / "s.toml"
    path.write_text("old")
    sc.save(path)
    assert path.read_text() == sc.to_toml()
    assert it.Scenario.from_file(path) == sc
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]  # no temporary file left
    with pytest.raises(OSError):
        sc.save(tmp_path / "no" / "such" / "dir.toml")
    assert not (tmp_path / "no").exists()


def test_repr_lists_what_differs_from_the_paper():
    assert repr(it.Scenario.paper()) == "<Scenario \"paper\": the paper's example>"
    r = repr(it.Scenario.paper().set(theta0=2, rho=12.0))
    assert "robot.theta0=2.0" in r and "controller.rho=12.0" in r
    assert "robot.d" not in r


def test_scenarios_pickle_exactly():
    sc = it.Scenario.from_file(SCENARIOS / "sliding.toml").set(rho=11.0)
    back = pickle.loads(pickle.dumps(sc))
    assert back == sc and back.to_toml() == sc.to_toml()


def test_gui_without_a_binary_says_so(monkeypatch, tmp_path):
    monkeypatch.delenv("INTERTRACK_BIN", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(it.IntertrackError, match="needs the intertrack binary"):
        it.gui(it.Scenario.paper())


def test_a_rust_panic_surfaces_as_an_exception():
    # In a long call's worker: SimulationError.
    with pytest.raises(it.SimulationError, match="internal error: a worker panicked: a test panic in a worker"):
        it._core._panic_for_tests("worker")
    # On the calling thread: pyo3's PanicException (a BaseException).
    with pytest.raises(BaseException) as e:
        it._core._panic_for_tests("here")
    assert type(e.value).__name__ == "PanicException"


def test_a_string_that_reads_as_a_number_stays_a_string():
    # "2" must not become the number 2: the scenario's name is a string.
    assert it.Scenario.paper().set(name="2").get("name") == "2"
    assert it.Scenario.paper().set(name="my run").get("name") == "my run"
