"""Fixtures of the Python module's tests: the `bisector` binary they compare against, and a
small dataset made with it (5 synthetic clips, indexed), generated once per test run."""
import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _binary():
    b = os.environ.get("BISECTOR_BINARY") or str(ROOT / "build" / "apps" / "bisector")
    if not os.path.exists(b):
        pytest.exit(f"no bisector binary at {b} (set BISECTOR_BINARY)", returncode=2)
    return b


BINARY = _binary()


def run_cli(*args, check=True):
    """Runs `bisector ARGS...`; returns the CompletedProcess (text)."""
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"bisector {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def cli():
    return run_cli


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """5 synthetic clips at 30 Hz (the same as tests/apps/test_cli_info.cpp) and their
    multi_pfh and multi_pfh_rel (the default) database indexed at 5 Hz: (clip directory, sorted session paths, database)."""
    d = tmp_path_factory.mktemp("dataset")
    run_cli("synth", "--out", d, "--clips", 5, "--rate", 30, "--seed", 3, "--threads", 2)
    db = d / "interactions.db"
    run_cli("index", d, "-o", db, "--methods", "multi_pfh,multi_pfh_rel", "--rate", 5, "--threads", 2)
    sessions = sorted(p for p in d.rglob("*.bsn"))
    assert len(sessions) == 5, sessions
    return d, sessions, db


@pytest.fixture()
def session_copy(dataset, tmp_path):
    """A writable copy of the first clip."""
    src = dataset[1][0]
    dst = tmp_path / src.name
    shutil.copy(src, dst)
    return dst
