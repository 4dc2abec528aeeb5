"""vdvp.Surrogate: predictions of a stored fit against the polynomials written out by hand."""

import json
import sqlite3
import warnings

import numpy as np
import pandas as pd
import pytest

import vdvp


@pytest.fixture(scope="module")
def coeff_file(source_dir):
    return source_dir / "studies" / "control" / "reference-surrogates.json"


def by_hand(model, point):
    """The file's scaled polynomial: sum_t c_t prod_v ((x_v - centre_v) / scale_v)^e_tv."""
    z = [(point[v["name"]] - v["centre"]) / v["scale"] for v in model["variables"]]
    return sum(t["coefficient"] * np.prod([zi ** e for zi, e in zip(z, t["exponents"])])
               for t in model["terms"])


def test_predict_matches_the_file(coeff_file):
    s = vdvp.Surrogate.load(coeff_file)
    f = json.loads(coeff_file.read_text())
    assert s.models == sorted(f["models"]) and s.variables == ["speed_rpm", "p_out_bar",
                                                              "beta_deg"]
    rng = np.random.default_rng(7)
    pts = pd.DataFrame({"speed_rpm": rng.uniform(600, 5500, 20),
                        "p_out_bar": rng.uniform(5, 18, 20),
                        "beta_deg": rng.uniform(1.2, 5.5, 20), "other": 1.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # inside the box: no extrapolation warning
        df = s.predict(pts)
    assert list(df.columns) == [f["models"][m]["response"]["name"] for m in s.models] + \
        ["inside_box"]
    assert df["inside_box"].all()
    for m in s.models:
        col = f["models"][m]["response"]["name"]
        want = [by_hand(f["models"][m], p) for p in pts.to_dict("records")]
        np.testing.assert_allclose(df[col], want, rtol=1e-12, atol=1e-12, err_msg=m)
    one = s.predict(speed_rpm=1500, p_out_bar=5.2, beta_deg=5.0)
    assert set(one) == set(df.columns) and one["inside_box"] is True
    assert one["q_a_mean_lpm"] == pytest.approx(
        by_hand(f["models"]["q_a"], {"speed_rpm": 1500, "p_out_bar": 5.2, "beta_deg": 5.0}),
        rel=1e-12)


def test_outside_the_box_is_flagged(coeff_file):
    s = vdvp.Surrogate.load(coeff_file)
    with pytest.warns(vdvp.ExtrapolationWarning, match="outside the training range"):
        df = s.predict(speed_rpm=[1500, 7000], p_out_bar=10, beta_deg=4)
    assert list(df["inside_box"]) == [True, False]
    assert s.box("q_a")["speed_rpm"] == (600, 5500)


def test_stored_fit_predicts_like_its_file(small_db, coeff_file, tmp_path):
    # A fit stored in a database (result = the coefficient file) predicts as the file does.
    copy = tmp_path / "fit.db"
    src, dst = sqlite3.connect(small_db), sqlite3.connect(copy)
    src.backup(dst)
    src.close()
    dst.execute("INSERT INTO fits(kind, train_study, result, created_at, vdvp_version, git_sha, "
                "git_dirty, build_type, host) VALUES ('surrogate', 'tiny', ?, 'now', '0', 'x', "
                "0, 'Release', 'h')", (coeff_file.read_text(),))
    dst.commit()
    dst.close()
    with vdvp.open(copy) as d:
        stored = vdvp.Surrogate.from_dict(d.fits().iloc[0]["result"])
        export = d.export("tiny")
    by_file = vdvp.Surrogate.load(coeff_file)
    a, b = stored.predict(export), by_file.predict(export)  # the export's columns by name
    pd.testing.assert_frame_equal(a, b)
    assert len(a) == 4 and a["inside_box"].all()
    # The surrogate reproduces the full model at the study's points (Sec. 8.2.2 accuracy).
    np.testing.assert_allclose(a["q_a_mean_lpm"], export["q_a_mean_lpm"], rtol=0.05)


def test_predict_bad_input(coeff_file):
    s = vdvp.Surrogate.load(coeff_file)
    with pytest.raises(vdvp.InputError) as e:
        s.predict(speed_rpm=1500, p_out_bar=10)
    assert e.value.key == "beta_deg" and e.value.exit_code == 2
    with pytest.raises(vdvp.InputError) as e:
        s.predict(speed_rpm=1500, p_out_bar=10, beta_deg=4, beta_rad=0.07)
    assert e.value.key == "beta_rad"
    with pytest.raises(vdvp.InputError, match="radians"):
        s.predict(speed_rpm=[1500, 1600], p_out_bar=10, beta_deg=[0.07, 0.08])
    with pytest.raises(vdvp.InputError):
        s.predict(speed_rpm=float("nan"), p_out_bar=10, beta_deg=4)


def test_load_bad_file(tmp_path):
    bad = tmp_path / "c.json"
    bad.write_text('{"format": "vdvp-surrogates", "version": 1, "modles": {}}')
    with pytest.raises(vdvp.InputError) as e:
        vdvp.Surrogate.load(bad)
    assert e.value.file == str(bad) and e.value.exit_code == 2
