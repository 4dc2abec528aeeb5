"""vdvp.simulate against `vdvp simulate --json` and `--profile`."""

import json

import numpy as np
import pandas as pd
import pytest

import vdvp
from conftest import run_cli

# Measured by the clock, so they differ between two runs of the same case.
TIMING = {"wall_time_s", "table_build_s"}


def contract(summary):
    return {k: v for k, v in summary.items() if k not in TIMING}


def test_simulate_path_matches_cli_json_and_profile(source_dir, tmp_path):
    case = source_dir / "studies" / "cases" / "table2.json"
    cli = json.loads(run_cli("simulate", case, "--json", "--profile", tmp_path / "p.csv").stdout)
    summary, profile = vdvp.simulate(case, profile=True)
    assert set(summary) == set(cli)
    assert contract(summary) == contract(cli)  # the same C++ run: equal to the last bit
    for k in ("displacement_cc_per_rev", "speed_rpm", "p_out_bar", "beta_deg", "q_a_mean_lpm",
              "q_theoretical_lpm", "m1_mean_nm", "m1_amplitude_nm", "m_dc_mean_nm",
              "m_vo_mean_nm", "torque_mean_nm", "eta_v", "eta_m", "eta_t", "revolutions",
              "wall_time_s", "solver"):
        assert k in summary, k
    assert summary["wall_time_s"] > 0
    # The profile CSV has 10 significant digits; the arrays are the doubles behind it.
    csv = pd.read_csv(tmp_path / "p.csv")
    assert list(profile) == list(csv.columns)
    assert list(profile)[0] == "phi_deg"
    for c in csv.columns:
        assert isinstance(profile[c], np.ndarray) and profile[c].shape == (len(csv),)
        np.testing.assert_allclose(profile[c], csv[c], rtol=1e-9, atol=1e-9, err_msg=c)
    # The profile's mean outlet flow is the summary's Q_A mean.
    assert np.mean(profile["q_a_lpm"]) == pytest.approx(summary["q_a_mean_lpm"], rel=1e-3)


def test_simulate_dict_equals_file(source_dir):
    case_file = source_dir / "studies" / "cases" / "table2.json"
    case = json.loads(case_file.read_text())
    case["operating_point"]["speed_rpm"] = 2000
    # A relative pump path resolves from base_dir, as a file's does from the file.
    s = vdvp.simulate(case, base_dir=case_file.parent)
    assert s["speed_rpm"] == 2000
    case["pump"] = str(case_file.parent / case["pump"])
    assert contract(vdvp.simulate(case)) == contract(s)
    assert "profile" not in s and isinstance(s, dict)
