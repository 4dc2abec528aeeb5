"""vdvp.open(db): cases, export and fits against `vdvp export` and `vdvp cases --format json`."""

import json
import math
import sqlite3

import numpy as np
import pandas as pd
import pytest

import vdvp
from conftest import run_cli


def test_studies_and_info(db):
    assert sorted(db.studies()) == ["syn", "tiny"]
    s = db.study("tiny")
    assert s["n_cases"] == 4 and s["status_counts"]["done"] == 4
    assert s["record_profiles"] is True
    assert s["factor_columns"] == ["speed_rpm", "p_out_bar"]
    assert s["definition"]["name"] == "tiny"


@pytest.mark.parametrize("study", ["tiny", "syn"])
@pytest.mark.parametrize("timing", [True, False])
def test_export_equals_cli_csv(small_db, db, tmp_path, study, timing):
    out = tmp_path / f"{study}.csv"
    run_cli("export", "--db", small_db, "--study", study, "--out", out,
            *([] if timing else ["--no-timing"]))
    cli = vdvp.read_export_csv(out)
    df = db.export(study, timing=timing)
    if study == "tiny":
        assert "profiles" in df.columns
        df = df.drop(columns="profiles")
    else:
        assert "profiles" not in df.columns
    pd.testing.assert_frame_equal(df, cli)
    assert ("wall_time_s" in df.columns) == timing


def test_export_status_filter(db):
    failed = db.export("syn", status="failed")
    assert list(failed["index"]) == [2, 5]
    assert set(failed["status"]) == {"failed"} and failed["error"].notna().all()
    done = db.export("syn", status="done")
    assert len(done) == 4 and done["error"].isna().all()


def missing(x):
    return x is None or (isinstance(x, float) and math.isnan(x))


def test_cases_equal_cli_json(small_db, db):
    cli = json.loads(run_cli("cases", "--db", small_db, "--study", "syn", "--format",
                             "json").stdout)
    df = db.cases("syn")
    assert list(df["index"]) == [c["index"] for c in cli]
    for row, c in zip(df.to_dict("records"), cli):
        assert row["key"] == c["key"] and row["status"] == c["status"]
        assert row["exit_class"] == c["exit_class"]
        for k, v in {**c["factors"], **c["scalars"]}.items():
            assert row[k] == v or (v is None and missing(row[k])), k
        if c["error"] is None:
            assert missing(row["error"])
        else:
            assert row["error"] == c["error"]
        assert row["params"]["operating_point"]["speed_rpm"] == c["factors"]["speed_rpm"]


def test_profiles_decoded(db):
    df = db.export("tiny")
    for p in df["profiles"]:
        assert set(p) and all(isinstance(a, np.ndarray)
                              for prof in p.values() for a in prof.values())
    first = next(iter(df["profiles"][0].values()))
    assert list(first)[0] == "phi_deg"
    phi = first["phi_deg"]
    assert phi[0] >= 0 and phi[-1] < 360 and np.all(np.diff(phi) > 0)
    # The same BLOB decoded by hand, as results/README.md documents it.
    con = sqlite3.connect(f"file:{db.path}?mode=ro", uri=True)
    name, cols, blob = con.execute(
        "SELECT p.name, p.columns, p.data FROM profiles p JOIN cases c USING (case_id) "
        "JOIN studies s USING (study_id) WHERE s.name = 'tiny' AND c.idx = 0 "
        "ORDER BY p.name LIMIT 1").fetchone()
    con.close()
    n_rows, n_cols = np.frombuffer(blob, "<u4", count=2, offset=8)
    a = np.frombuffer(blob, "<f8", offset=16).reshape(n_rows, 1 + n_cols)
    mine = df["profiles"][0][name]
    assert list(mine) == ["phi_deg"] + json.loads(cols)
    for i, c in enumerate(mine):
        np.testing.assert_array_equal(mine[c], a[:, i])
    assert db.profiles("tiny", 0).keys() == df["profiles"][0].keys()


def test_stored_case_resimulates_to_its_scalars(db):
    """A stored case's params go back into vdvp.simulate and give the stored outputs."""
    cases = db.cases("tiny")
    row = cases[cases["index"] == 3].iloc[0]
    s = vdvp.simulate(row["params"])
    for k in ("q_a_mean_lpm", "m1_mean_nm", "m1_amplitude_nm", "eta_v", "beta_deg"):
        assert s[k] == pytest.approx(row[k], rel=1e-12, abs=1e-12), k


def test_fits_empty_then_stored(small_db, source_dir, tmp_path):
    with vdvp.open(small_db) as d:
        assert d.fits().empty and "result" in d.fits().columns
    # A fit row as Store::insert_fit writes it (result = the coefficient file), in a copy.
    copy = tmp_path / "fit.db"
    src = sqlite3.connect(small_db)
    dst = sqlite3.connect(copy)
    src.backup(dst)
    src.close()
    coeffs = (source_dir / "studies" / "control" / "reference-surrogates.json").read_text()
    dst.execute("INSERT INTO fits(kind, train_study, validate_study, result, created_at, "
                "vdvp_version, git_sha, git_dirty, build_type, host) VALUES "
                "('surrogate', 'tiny', NULL, ?, '2026-12-17T00:00:00.000Z', '0', 'x', 0, "
                "'Release', 'h')", (coeffs,))
    dst.execute("INSERT INTO fit_cases VALUES (1, 1), (1, 2)")
    dst.commit()
    dst.close()
    with vdvp.open(copy) as d:
        f = d.fits()
    assert len(f) == 1
    r = f.iloc[0]
    assert r["kind"] == "surrogate" and r["train_study"] == "tiny" and r["case_ids"] == [1, 2]
    assert r["validate_study"] is None
    assert r["result"] == json.loads(coeffs)
