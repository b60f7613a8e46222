"""The type stubs match the extension module (mypy's stubtest)."""

from __future__ import annotations

import os
import subprocess
import sys


def test_stubs_pass_stubtest(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "intertrack._core"],
        env={**os.environ, "MYPY_CACHE_DIR": str(tmp_path / "cache")},
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
