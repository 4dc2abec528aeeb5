"""Errors carry file, key and exit class, as `vdvp --json` reports them."""

import json

import pytest

import vdvp
from conftest import run_cli


def bad_case(source_dir):
    case = json.loads((source_dir / "studies" / "cases" / "table2.json").read_text())
    case["pump"] = str(source_dir / "studies" / "pumps" / "reference.json")
    case["operating_point"]["speed_rpm"] = -5
    return case


def test_bad_case_file_like_cli(source_dir, tmp_path):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(bad_case(source_dir)))
    r = run_cli("simulate", f, "--json", check=False)
    assert r.returncode == 2
    cli = json.loads(r.stderr)["error"]
    with pytest.raises(vdvp.InputError) as e:
        vdvp.simulate(f)
    err = e.value
    assert isinstance(err, vdvp.Error) and isinstance(err, ValueError)
    assert err.exit_code == cli["exit_code"] == 2 and err.kind == cli["kind"]
    assert err.where == cli["where"] and err.message == cli["message"]
    assert err.file == str(f) and err.key == "operating_point.speed_rpm"
    assert str(f) in str(err) and "out of range" in str(err)


def test_bad_dict_names_the_key(source_dir):
    with pytest.raises(vdvp.InputError) as e:
        vdvp.simulate(bad_case(source_dir))
    assert e.value.file is None and e.value.key == "operating_point.speed_rpm"
    case = bad_case(source_dir)
    case["operating_point"]["speed_rmp"] = case["operating_point"].pop("speed_rpm")
    with pytest.raises(vdvp.InputError, match="speed_rpm") as e:  # suggests the allowed key
        vdvp.simulate(case)


def test_missing_files(tmp_path):
    with pytest.raises(vdvp.InputError) as e:
        vdvp.simulate(tmp_path / "nope.json")
    assert e.value.file == str(tmp_path / "nope.json")
    with pytest.raises(TypeError):
        vdvp.simulate(42)


def test_bad_database(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not a database\n")
    for path in (text, tmp_path / "missing.db"):
        with pytest.raises(vdvp.InputError) as e:
            vdvp.open(path)
        assert e.value.exit_code == 2 and str(path) in str(e.value)


def test_unknown_study(db):
    with pytest.raises(vdvp.InputError, match="nosuch"):
        db.export("nosuch")
    with pytest.raises(vdvp.InputError, match="nosuch"):
        db.cases("nosuch")
    db.close()
    with pytest.raises(vdvp.InputError, match="closed"):
        db.studies()


def test_solver_error_class():
    e = vdvp.SolverError("integrator gave up at t = 1 s")
    assert e.exit_code == 3 and e.kind == "solver_failure" and e.file is None
    assert isinstance(e, vdvp.Error) and isinstance(e, RuntimeError)


def test_split_where():
    from vdvp.errors import split_where
    assert split_where("a.json: x.y") == ("a.json", "x.y", None)
    assert split_where("cycle.csv:12") == ("cycle.csv", None, 12)
    assert split_where("<dict>: pump") == (None, "pump", None)
    assert split_where("") == (None, None, None)
