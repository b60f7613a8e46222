"""Ctrl-C: a long sweep or Monte Carlo in a subprocess ends with
KeyboardInterrupt within 0.5 s of SIGINT, returning nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

SCRIPT = textwrap.dedent(
    """
    import sys, time
    import intertrack as it
    which = sys.argv[1]
    result = None
    print("started", flush=True)
    try:
        if which == "sweep":
            sc = it.Scenario.paper().set(theta0=2, t_end=200)
            result = it.sweep(sc, "period=0.02:0.5:64", "duty=0.1:0.9:64")
        else:
            # 20 000 runs of 200 s (about 10 s of work), sampled each second:
            # 32 MB of bands, well under the 512 MiB the study keeps in memory.
            sc = it.Scenario.shipped("gritsbot").set(
                {"digital.noise_position": 0.005, "t_end": 200, "sample_dt": 1.0}
            )
            result = it.montecarlo(sc, runs=20000)
    except KeyboardInterrupt:
        print("interrupted", time.monotonic(), result is None, flush=True)
        sys.exit(42)
    print("finished", flush=True)
    """
)


@pytest.mark.parametrize("which", ["sweep", "montecarlo"])
def test_sigint_raises_keyboard_interrupt_within_half_a_second(which):
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, which],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "started"
        time.sleep(0.5)  # well inside the long call
        assert child.poll() is None, "the call finished before the signal"
        sent = time.monotonic()
        os.kill(child.pid, signal.SIGINT)
        out, err = child.communicate(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 42, (out, err)
    word, when, nothing = out.split()
    assert word == "interrupted" and nothing == "True"
    assert float(when) - sent < 0.5, float(when) - sent
