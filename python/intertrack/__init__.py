"""intertrack: the exact simulator of "Tracking control of wheeled mobile robots
via intermittent control" (He, Han, Wei & Li, MBE 21(3), 2024) from Python.

The numbers are the Rust core's own: ``run[name]`` equals, bit for bit, what
``intertrack simulate --out`` writes; ``atlas.to_csv()`` and ``mc.to_csv()``
are the CLI's bytes. Long calls release the GIL and honour Ctrl-C.

>>> import intertrack as it
>>> run = it.simulate(it.Scenario.paper().set(theta0=2), t_end=5)
>>> run.columns[:3]
['t', 'x_m', 'y_m']
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from typing import Optional, Union

from ._core import (
    Atlas,
    IntertrackError,
    MonteCarlo,
    Run,
    Scenario,
    ScenarioError,
    SimulationError,
    merge,
    montecarlo,
    shipped_scenarios,
    simulate,
    sweep,
    theorem,
)

__all__ = [
    "Atlas",
    "IntertrackError",
    "MonteCarlo",
    "Run",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "gui",
    "merge",
    "montecarlo",
    "shipped_scenarios",
    "simulate",
    "sweep",
    "theorem",
]


def _binary() -> str:
    """The ``intertrack`` binary: ``$INTERTRACK_BIN``, else the one on PATH."""
    env = os.environ.get("INTERTRACK_BIN")
    if env:
        if not (os.path.isfile(env) and os.access(env, os.X_OK)):
            raise IntertrackError(
                f"INTERTRACK_BIN={env}: not an executable file (build it with `cargo build --release`)"
            )
        return env
    found = shutil.which("intertrack")
    if found is None:
        raise IntertrackError(
            "intertrack.gui() needs the intertrack binary: set INTERTRACK_BIN to it or put it on PATH "
            "(build it with `cargo build --release`)"
        )
    return found


def gui(
    scenario: Optional[Scenario] = None, *, wait: bool = False
) -> Union[subprocess.Popen, Scenario]:
    """Opens the app on ``scenario`` (default: the paper's example) in its own process.

    The scenario is written to a temporary TOML file that the app opens, so the
    app's *Save* writes back there. With ``wait=False`` (default) returns the
    ``subprocess.Popen`` at once; with ``wait=True`` waits for the window to
    close and returns the scenario the file then holds (what the app saved).
    The binary is ``$INTERTRACK_BIN`` or ``intertrack`` on PATH; without one
    an IntertrackError says so.
    """
    binary = _binary()
    scenario = Scenario.paper() if scenario is None else scenario
    folder = tempfile.mkdtemp(prefix="intertrack-gui-")
    path = os.path.join(folder, f"{scenario.name or 'scenario'}.toml")
    scenario.save(path)
    process = subprocess.Popen([binary, "gui", "--scenario", path])
    if not wait:
        return process
    code = process.wait()
    if code != 0:
        raise IntertrackError(f"the app exited with code {code}")
    return Scenario.from_file(path)
