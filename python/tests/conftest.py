"""Shared pieces of the Python binding tests: the repository's fixtures and the release CLI
binary they are compared with (``SFC_TUNE_BIN``, default ``target/release/sfc-tune``)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"
BIN = os.environ.get("SFC_TUNE_BIN", str(ROOT / "target" / "release" / "sfc-tune"))


def cli(*args, stdin=None, cwd=None, check=True):
    """Runs the CLI; returns the CompletedProcess (text mode)."""
    p = subprocess.run(
        [BIN, *map(str, args)],
        input=stdin,
        capture_output=True,
        text=True,
        cwd=cwd,
    )
    if check and p.returncode != 0:
        raise AssertionError(f"sfc-tune {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


def cli_json(*args, **kw):
    return json.loads(cli(*args, **kw).stdout)


@pytest.fixture(scope="session")
def paper_sfc():
    return FIXTURES / "paper" / "sfc-ff.json"


@pytest.fixture(scope="session")
def paper_pd():
    return FIXTURES / "paper" / "pd-ff-ga.json"


def pytest_configure(config):
    if not pathlib.Path(BIN).exists():
        raise pytest.UsageError(f"no sfc-tune binary at {BIN}: cargo build --release first, or set SFC_TUNE_BIN")
