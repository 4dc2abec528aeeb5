#!/usr/bin/env python3
"""Port-plate timing search (issue 11, item 4).

Looks for a reference port plate whose moments behave as the text says while it keeps the
Table 2 point:
  - Sec. 3.10: the mean M_DC decreases beta at full displacement and its mean rises (towards
    increasing beta) as the displacement falls (100 -> 50 -> 20 %);
  - Table 3: the direction of mean M_1 for each one-at-a-time change (text sign: + decreases beta);
  - Table 2: Q_A 35.3 +- 0.5 L/min, eta_V 0.94 +- 0.01, the printed (3.41) torque 2.42 +- 0.05 N m.

The plate is varied in its timing only: the delivery opening (kidney start, with its relief groove
moved along), the delivery closing, the suction opening and closing, and both groove lengths,
in shaft degrees relative to studies/pumps/reference.json. Every variant runs `vdvp simulate
--json` on the seven cases; the table goes to --out (CSV), the best variants to stdout.

  python3 benchmarks/port_timing.py build/cli/vdvp [--out port_timing.csv] [--grid full] [--jobs 2]
"""
import argparse
import copy
import csv
import itertools
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Table 3 of the text (mean M_1, text sign: positive decreases beta) and the change of each case.
TABLE3 = {
    "baseline": 5.63,
    "air": 2.14,
    "temperature": 5.04,
    "pressure": 3.41,
    "speed": 16.81,
    "displacement": 3.87,
}
CASES = {
    "baseline": {},
    "air": {"air_fraction": 0.06},
    "temperature": {"temperature_C": 80},
    "pressure": {"p_out_bar": 10.0},
    "speed": {"speed_rpm": 3000},
    "displacement": {"displacement_fraction": 0.5},
    "disp20": {"displacement_fraction": 0.2},
}


def plate_variant(ports, d_open=0.0, d_close=0.0, s_open=0.0, s_close=0.0, g_del=None, g_suc=None):
    """The reference ports with the timing shifted (deg; negative = earlier in the rotation)."""
    p = copy.deepcopy(ports)
    p["delivery"]["start_deg"] += d_open
    p["delivery"]["end_deg"] += d_close
    p["suction"]["start_deg"] += s_open
    p["suction"]["end_deg"] += s_close
    for g in p["relief_grooves"]:
        if g["port"] == "delivery":
            g["tip_angle_deg"] += d_open  # the groove leads the opening
            if g_del is not None:
                g["tip_angle_deg"] = p["delivery"]["start_deg"] - (g_del - 2.0)
                g["length_deg"] = g_del
        else:
            g["tip_angle_deg"] += s_open
            if g_suc is not None:
                g["tip_angle_deg"] = p["suction"]["start_deg"] - (g_suc - 2.0)
                g["length_deg"] = g_suc
    return p


def run_case(vdvp, pump, name, tmp):
    with open(os.path.join(ROOT, "studies", "cases", "table2.json")) as f:
        case = json.load(f)
    case["pump"] = pump
    case["operating_point"].update(CASES[name])
    path = os.path.join(tmp, f"{name}-{abs(hash(json.dumps(pump['ports'], sort_keys=True)))}.json")
    with open(path, "w") as f:
        json.dump(case, f)
    out = subprocess.run([vdvp, "simulate", path, "--json", "-q"], capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return json.loads(out.stdout)


def evaluate(vdvp, base_pump, shift, tmp):
    pump = copy.deepcopy(base_pump)
    pump["ports"] = plate_variant(base_pump["ports"], **shift)
    res = {n: run_case(vdvp, pump, n, tmp) for n in CASES}
    row = dict(shift)
    if any(v is None for v in res.values()):
        row["ok"] = 0
        return row
    row["ok"] = 1
    b = res["baseline"]
    row.update(q_a=b["q_a_mean_lpm"], eta_v=b["eta_v"],
               torque_text=b.get("torque_text_nm", b["torque_mean_nm"]),
               torque=b["torque_mean_nm"], m1_amp_baseline=b["m1_amplitude_nm"])
    for n in CASES:
        row["m1_" + n] = -res[n]["m1_mean_nm"]  # text sign
        row["mdc_" + n] = res[n]["m_dc_mean_nm"]
    row["table2"] = int(abs(b["q_a_mean_lpm"] - 35.3) <= 0.5 and abs(b["eta_v"] - 0.94) <= 0.01
                        and abs(b.get("torque_text_nm", b["torque_mean_nm"]) - 2.42) <= 0.05)
    matched = 0
    for n in ("air", "temperature", "pressure", "speed", "displacement"):
        text_up = TABLE3[n] > TABLE3["baseline"]
        ours_up = row["m1_" + n] > row["m1_baseline"]
        row["dir_" + n] = int(text_up == ours_up)
        matched += row["dir_" + n]
    # Sec. 3.10: M_DC < 0 (decreases beta) at full displacement and rising as it falls.
    row["mdc_trend"] = int(row["mdc_baseline"] < 0 and row["mdc_displacement"] > row["mdc_baseline"]
                           and row["mdc_disp20"] > row["mdc_displacement"])
    row["score"] = matched + 2 * row["mdc_trend"]
    return row


def mark_sane(rows):
    """A plate that traps a DC near IDC (closing the delivery early) spikes the pressure: M_DC
    runs to -40 N m. Such plates meet the trend for the wrong reason; sane = the baseline M_1
    ripple at most 1.5 times the reference plate's (the first row, no shift)."""
    ref = rows[0].get("m1_amp_baseline")
    for r in rows:
        r["sane"] = int(bool(r.get("ok")) and ref is not None and r["m1_amp_baseline"] <= 1.5 * ref)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vdvp")
    ap.add_argument("--out", default="port_timing.csv")
    ap.add_argument("--grid", choices=("quick", "small", "full"), default="full",
                    help="quick: the delivery opening alone (5 plates); small: with the suction "
                         "closing (18); full: also the delivery closing and an 18 deg delivery groove (40)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--pump", default=os.path.join(ROOT, "studies", "pumps", "reference.json"))
    a = ap.parse_args()
    with open(a.pump) as f:
        base = json.load(f)
    if a.grid == "quick":
        grid = [dict(d_open=d) for d in (0, -10, -20, -25, -30)]
    elif a.grid == "small":
        grid = [dict(d_open=d, s_close=s)
                for d, s in itertools.product((0, -10, -15, -20, -25, -30), (0, -10, -20))]
    else:
        grid = [dict(d_open=d, s_close=s, d_close=c, g_del=g)
                for d, s, c, g in itertools.product((0, -10, -15, -20, -25), (0, -10), (0, -10),
                                                    (None, 18.0))]
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(lambda s: evaluate(a.vdvp, base, s, tmp), grid))
    mark_sane(rows)
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in grid[-1], k))
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    good = [r for r in rows if r.get("sane")]
    good.sort(key=lambda r: (-r["table2"] - r["mdc_trend"], -r["score"]))
    print(f"{len(rows)} variants, {len(good)} ran and sane; best (table2 + trend, then score = "
          "directions + 2 trend):")
    for r in good[:8]:
        shift = {k: r[k] for k in grid[0]}
        print(f"  {shift} table2 {r['table2']} score {r['score']} trend {r['mdc_trend']} "
              f"Q_A {r['q_a']:.2f} eta_V {r['eta_v']:.3f} M_DC 100/50/20 % "
              f"{r['mdc_baseline']:.2f}/{r['mdc_displacement']:.2f}/{r['mdc_disp20']:.2f} "
              f"torque (3.41) {r['torque_text']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
