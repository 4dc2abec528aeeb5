"""Fixtures of the vdvp Python tests: the vdvp binary to compare against (VDVP_EXE), the source
tree's shipped inputs (VDVP_SOURCE_DIR) and small studies swept once per session."""

import json
import os
import pathlib
import subprocess

import pytest

import vdvp

SOURCE_DIR = pathlib.Path(os.environ.get("VDVP_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))


def vdvp_exe():
    exe = os.environ.get("VDVP_EXE", str(SOURCE_DIR / "build" / "cli" / "vdvp"))
    if not os.access(exe, os.X_OK):
        pytest.fail(f"no vdvp binary at {exe} (set VDVP_EXE; ctest does)")
    return exe


def run_cli(*args, env=None, check=True):
    """Runs `vdvp ARGS`; returns the CompletedProcess (text)."""
    e = dict(os.environ, **(env or {}))
    r = subprocess.run([vdvp_exe(), *map(str, args)], capture_output=True, text=True, env=e)
    if check and r.returncode != 0:
        raise AssertionError(f"vdvp {' '.join(map(str, args))} exited {r.returncode}:\n"
                             f"{r.stderr}")
    return r


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


def _write(path, obj):
    path.write_text(json.dumps(obj, indent=1))
    return path


@pytest.fixture(scope="session")
def small_db(tmp_path_factory):
    """A database with a 4-case full-model study (profiles recorded) and a 6-case synthetic
    study whose every third case fails (VDVP_TEST_EVALUATOR hook of results/README.md)."""
    d = tmp_path_factory.mktemp("db")
    tiny = _write(d / "tiny.json", {
        "name": "tiny",
        "description": "two speeds x two outlet pressures around the Table 2 point",
        "base_case": str(SOURCE_DIR / "studies" / "cases" / "table2.json"),
        "factors": [
            {"path": "operating_point.speed_rpm", "levels": [1500, 2500]},
            {"path": "operating_point.p_out_bar", "levels": [5.2, 10]},
        ],
        "design": {"type": "full_factorial"},
        "record": {"profiles": True},
    })
    syn = _write(d / "syn.json", {
        "name": "syn",
        "base_case": str(SOURCE_DIR / "studies" / "cases" / "table2.json"),
        "factors": [{"path": "operating_point.speed_rpm", "levels": [1000, 1100, 1200, 1300,
                                                                     1400, 1500]}],
        "design": {"type": "full_factorial"},
    })
    db = d / "small.db"
    run_cli("-q", "sweep", tiny, "--db", db, "--threads", 1)
    r = run_cli("-q", "sweep", syn, "--db", db, "--threads", 1, check=False,
                env={"VDVP_TEST_EVALUATOR": "synthetic", "VDVP_TEST_FAIL_EVERY": "3"})
    assert r.returncode == 3, r.stderr  # the sweep completed with failed cases
    return db


@pytest.fixture()
def db(small_db):
    with vdvp.open(small_db) as d:
        yield d
