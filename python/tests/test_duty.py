"""vdvp.duty against `vdvp duty --json --timeseries` on part of a shipped cycle."""

import json

import numpy as np
import pandas as pd
import pytest

import vdvp
from conftest import run_cli

T_FROM, T_TO = 1.0, 3.0  # a ramp of the speed-sweep cycle: two seconds, quick on either side


def test_duty_matches_cli(source_dir, tmp_path):
    system = source_dir / "studies" / "control" / "baseline.json"
    cycle = source_dir / "studies" / "cycles" / "speed-sweep.csv"
    out = tmp_path / "trace.csv"
    cli = json.loads(run_cli("duty", system, "--cycle", cycle, "--json", "--timeseries", out,
                             "--from", T_FROM, "--to", T_TO).stdout)
    metrics, trace = vdvp.duty(system, cycle, t_from=T_FROM, t_to=T_TO)
    assert set(metrics) == set(cli)
    timing = {"wall_time_s", "real_time_factor"}
    for k in set(cli) - timing:
        assert metrics[k] == cli[k], k
    csv = pd.read_csv(out)
    assert isinstance(trace, pd.DataFrame) and list(trace.columns) == list(csv.columns)
    assert trace.columns[0] == "t_s" and len(trace) == len(csv) > 100
    np.testing.assert_allclose(trace.to_numpy(), csv.to_numpy(), rtol=1e-9, atol=1e-9)
    assert trace["t_s"].iloc[0] == pytest.approx(T_FROM) and trace["t_s"].iloc[-1] == \
        pytest.approx(T_TO, abs=2e-3)


def test_duty_bad_input(source_dir, tmp_path):
    system = source_dir / "studies" / "control" / "baseline.json"
    with pytest.raises(vdvp.InputError) as e:
        vdvp.duty(system, tmp_path / "none.csv")
    assert e.value.exit_code == 2 and str(tmp_path / "none") in str(e.value)
    with pytest.raises(vdvp.InputError) as e:
        vdvp.duty(system, source_dir / "studies" / "cycles" / "speed-sweep.csv", plant="fast")
    assert e.value.key == "plant"
