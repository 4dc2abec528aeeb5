"""vdvp_report's data layer without vdvp: profile BLOBs, surrogate evaluation, the port-window
classification, and the refusal of empty and foreign databases (exit 2 in the CLI)."""

import os
import sqlite3
import struct
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from vdvp_report import BadInput, data, figures  # noqa: E402


def test_profile_blob_round_trip():
    a = np.array([[0.0, 1.0, 2.0], [0.5, 3.0, 4.0]])
    blob = b"VDPF" + struct.pack("<III", 1, 2, 2) + a.astype("<f8").tobytes()
    d = data.decode_profile(blob, ["p_dc1_bar", "q_a_lpm"])
    assert list(d) == ["phi_deg", "p_dc1_bar", "q_a_lpm"]
    assert d["q_a_lpm"].tolist() == [2.0, 4.0]
    with pytest.raises(ValueError):
        data.decode_profile(blob[:-8], ["p_dc1_bar", "q_a_lpm"])
    with pytest.raises(ValueError):
        data.decode_profile(b"XXXX" + blob[4:], ["p_dc1_bar", "q_a_lpm"])


def test_surrogate_predict_follows_the_scaled_monomials():
    model = {"variables": [{"name": "x", "centre": 1.0, "scale": 2.0},
                           {"name": "y", "centre": 0.0, "scale": 1.0}],
             "terms": [{"coefficient": 3.0, "exponents": [0, 0]},
                       {"coefficient": 2.0, "exponents": [1, 0]},
                       {"coefficient": -1.0, "exponents": [2, 1]}]}
    x, y = np.array([1.0, 5.0]), np.array([7.0, 2.0])
    z = (x - 1.0) / 2.0
    expected = 3.0 + 2.0 * z - z ** 2 * y
    assert np.allclose(data.surrogate_predict(model, {"x": x, "y": y}), expected)


def test_port_windows_classify_ports_grooves_and_isolation():
    phi = np.arange(0.0, 360.0, 1.0)
    hp = np.where((phi >= 120) & (phi < 130), 6.0, np.where((phi >= 130) & (phi < 240), 60.0, 0))
    lp = np.where((phi >= 290) | (phi < 80), 150.0, 0.0)
    areas = {"dc": np.ones(2 * len(phi)), "phi_deg": np.concatenate([phi, phi]),
             "beta_deg": np.concatenate([np.zeros_like(phi), np.full_like(phi, 5.6)]),
             "A_HP_mm2": np.concatenate([hp, hp]), "A_LP_mm2": np.concatenate([lp, lp])}
    _, a_hp, _, spans = figures.port_windows(areas, 2.0, 6.0)
    assert np.allclose(a_hp, hp)
    kinds = [k for _, _, k in spans]
    assert kinds == ["suction port", "isolated", "delivery groove", "delivery port", "isolated",
                     "suction port"]
    start = {k: a for a, _, k in spans[1:4]}
    assert start["delivery groove"] == pytest.approx(119.5)
    assert start["delivery port"] == pytest.approx(129.5)


def test_missing_empty_and_foreign_databases_are_bad_input(tmp_path):
    with pytest.raises(BadInput, match="no such file"):
        data.open_db(str(tmp_path / "none.db"))
    empty = tmp_path / "empty.db"
    empty.write_bytes(b"")
    with pytest.raises(BadInput, match="empty file"):
        data.open_db(str(empty))
    text = tmp_path / "text.db"
    text.write_text("hello")
    with pytest.raises(BadInput, match="not an SQLite database"):
        data.open_db(str(text))
    foreign = tmp_path / "foreign.db"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE t(x)")
    con.commit()
    con.close()
    with pytest.raises(BadInput, match="not a vdvp results database"):
        data.open_db(str(foreign))
    nostudy = tmp_path / "nostudy.db"
    con = sqlite3.connect(nostudy)
    con.execute(f"PRAGMA application_id = {data.APPLICATION_ID}")
    con.execute("CREATE TABLE studies(study_id INTEGER PRIMARY KEY, name TEXT)")
    con.commit()
    con.close()
    with pytest.raises(BadInput, match="without any study"):
        data.open_db(str(nostudy))


def test_read_csv_skips_comments_and_refuses_empty_files(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("# note\nt_s,p_a_bar\n0,1\n0.5,2\n")
    d = data.read_csv(str(f))
    assert d["p_a_bar"].tolist() == [1.0, 2.0]
    (tmp_path / "b.csv").write_text("t_s,p_a_bar\n")
    with pytest.raises(BadInput, match="no data rows"):
        data.read_csv(str(tmp_path / "b.csv"))


def _status_db(path):
    """The columns of a vdvp store's studies, cases and meta that the report's counts read:
    one study with a case of every status the store writes."""
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE studies(study_id INTEGER PRIMARY KEY, name TEXT, n_cases INTEGER,"
                " model_version TEXT, vdvp_version TEXT, git_sha TEXT, git_dirty INTEGER,"
                " created_at TEXT, finished_at TEXT, definition TEXT)")
    con.execute("CREATE TABLE cases(case_id INTEGER PRIMARY KEY, study_id INTEGER, idx INTEGER,"
                " status TEXT, exit_class TEXT, error TEXT, wall_time_s REAL, steps INTEGER,"
                " rhs_evals INTEGER, jac_evals INTEGER, solver_failures INTEGER)")
    con.execute("CREATE TABLE runs(run_id INTEGER PRIMARY KEY, study_id INTEGER)")
    con.execute("CREATE TABLE meta(key TEXT, value TEXT)")
    con.execute("INSERT INTO studies VALUES(1, 's', 6, 'm', 'v', '0123456789abcdef', 0, 'c',"
                " NULL, '{}')")
    for idx, status, exit_class, error in [
            (0, "done", None, None), (1, "failed", "solver", "step budget"),
            (2, "invalid", "bad_input", "p_out_bar: out of range"),
            (3, "invalid", "bad_input", "speed_rpm: out of range"),
            (4, "pending", None, None), (5, "running", None, None)]:
        con.execute("INSERT INTO cases(study_id, idx, status, exit_class, error, wall_time_s)"
                    " VALUES(1, ?, ?, ?, ?, 1.0)", (idx, status, exit_class, error))
    con.commit()
    con.row_factory = sqlite3.Row
    return con


def test_invalid_cases_are_counted_and_listed_beside_the_failed(tmp_path):
    from vdvp_report import report

    con = _status_db(tmp_path / "s.db")
    st = data.solver_statistics(con, "s")
    assert (st["n"], st["done"], st["failed"], st["invalid"], st["open"]) == (6, 1, 1, 2, 2)

    cases = [dict(r, factors={}, scalars={}) for r in con.execute(
        "SELECT * FROM cases ORDER BY idx")]
    rep = report.Report(str(tmp_path), cli=None)
    report.failures_section(rep, con, [("s", cases)])
    html_text = "".join(rep.sections[-1][2])
    assert rep.sections[-1][1] == "Failed, invalid and warned cases"
    for idx, status, reason in [(1, "failed", "step budget"),
                                (2, "invalid", "p_out_bar: out of range"),
                                (3, "invalid", "speed_rpm: out of range")]:
        assert (f"<tr><td>s</td><td>{idx}</td><td>{status}</td>"
                f"<td>{'solver' if status == 'failed' else 'bad_input'}</td>"
                f"<td>{reason}</td></tr>") in html_text

    report.duty_studies_section(rep, [{"name": "s", "model_version": "m+duty"}], {"s": cases})
    html_text = "".join(rep.sections[-1][2])
    assert "<th>failed</th><th>invalid</th>" in html_text
    assert "<tr><td>s</td><td>6</td><td>1</td><td>1</td><td>2</td>" in html_text

    class Cli:
        def version(self):
            return {"version": "v", "git_sha": "g", "model_version": "m"}

    rep.cli = Cli()
    report.provenance_section(rep, con, str(tmp_path / "s.db"),
                              [dict(r) for r in con.execute("SELECT * FROM studies")])
    html_text = "".join(rep.sections[-1][2])
    assert "<th>done/failed/invalid/open</th>" in html_text
    assert "<td>1/1/2/2</td>" in html_text
