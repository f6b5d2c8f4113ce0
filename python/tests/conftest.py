"""Shared fixtures: the repository root, the CLI binary (target/release/vibroimpact, or
$VIBROIMPACT_BIN) and a runner of its ``--json`` documents."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_binary() -> pathlib.Path:
    return pathlib.Path(os.environ.get("VIBROIMPACT_BIN", ROOT / "target" / "release" / "vibroimpact"))


@pytest.fixture(scope="session")
def cli():
    """``cli(*args)``: the CLI's stdout for ``args`` (run in the repository root), without the
    final newline; fails the test on a non-zero exit."""
    binary = cli_binary()
    if not binary.exists():
        pytest.fail(f"{binary} not built: cargo build --release first")

    def run(*args: str, expect_rc: int = 0) -> str:
        p = subprocess.run([str(binary), *args], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == expect_rc, p.stderr
        return p.stdout[:-1] if p.stdout.endswith("\n") else p.stdout if expect_rc == 0 else p.stderr

    return run


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    """Every test runs in the repository root (scene paths as the README gives them)."""
    monkeypatch.chdir(ROOT)
