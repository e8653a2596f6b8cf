"""Shared fixtures: control vectors with known behaviour and the Rust CLI."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

#: The learned τ̄ of docs/results.md: walks the 20-step cap from the default start.
WALK = (2.1681, 0.1262, 0.9002, 0.1583)
#: The passive walker from the default start fails on its first step.
PASSIVE = (0.0, 0.0, 0.0, 0.0)

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def qpdw_cli() -> Path:
    """The `qpdw` command-line tool, built by cargo from this repository."""
    cargo = shutil.which("cargo")
    if cargo is None or not (REPO / "Cargo.toml").exists():
        pytest.skip("cargo or the Rust workspace is not available")
    env = dict(os.environ)
    subprocess.run(
        [cargo, "build", "--release", "--quiet", "-p", "qpdw-cli", "--bin", "qpdw"],
        cwd=REPO,
        check=True,
        env=env,
    )
    target = Path(env.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "qpdw"
    assert exe.exists(), exe
    return exe
