"""Shared fixtures: the CLI binary (``$INTERTRACK_BIN``) and how to run it."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import List

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "assets" / "scenarios"


class Cli:
    """Runs the ``intertrack`` binary in a scratch folder (so that the
    built-in paper scenario is the default, as for ``Scenario.paper()``)."""

    def __init__(self, binary: str, cwd: Path) -> None:
        self.binary = binary
        self.cwd = cwd

    def run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        done = subprocess.run(
            [self.binary, *args], cwd=self.cwd, capture_output=True, timeout=600
        )
        if check and done.returncode != 0:
            raise AssertionError(
                f"intertrack {' '.join(args)} exited {done.returncode}: {done.stderr.decode()}"
            )
        return done

    def file(self, name: str) -> Path:
        return self.cwd / name

    def error_line(self, *args: str) -> str:
        """The CLI's one-line error for bad input (exit 2), without `error: `."""
        done = self.run(*args, check=False)
        assert done.returncode == 2, done.stderr.decode()
        lines: List[str] = done.stderr.decode().strip().splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith("error: ")
        return lines[0][len("error: ") :]


@pytest.fixture
def cli(tmp_path: Path) -> Cli:
    binary = os.environ.get("INTERTRACK_BIN")
    if not binary:
        pytest.skip(
            "INTERTRACK_BIN is not set: build the CLI (`cargo build --release`) and set "
            "INTERTRACK_BIN=$CARGO_TARGET_DIR/release/intertrack to compare with it"
        )
    if not os.access(binary, os.X_OK):
        pytest.fail(f"INTERTRACK_BIN={binary} is not an executable file")
    return Cli(binary, tmp_path)


def parse_csv(data: bytes):
    """The CLI's CSV as {column: list of fields} (text), in order."""
    lines = data.decode().splitlines()
    header = lines[0].split(",")
    columns = {name: [] for name in header}
    for line in lines[1:]:
        for name, field in zip(header, line.split(",")):
            columns[name].append(field)
    return columns
