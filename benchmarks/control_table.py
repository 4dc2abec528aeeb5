#!/usr/bin/env python3
"""The README's comparison of the control systems (issue 9): baseline vs PI vs FBLZ at 20 and
60 Hz valve bandwidth, on the simplified and the full plant, over the shipped cycle.

Runs `vdvp duty SYSTEM --cycle CYCLE --plant P --json` for each and prints a Markdown table; the
ratios are the median reference-step response time over the baseline's on the same plant. The
PI systems carry the gains of the text's tuning procedure (`vdvp analyze pi-tune`) and pass
`vdvp duty`'s sustained-oscillation check; the FBLZ runs (9.29's feedback is the text's, see
studies/control/README.md) pass --allow-oscillation so that a loop that limit-cycles is
tabulated with its oscillation figure (peak 0.5 s RMS of p_A band-passed 10-100 Hz) instead of
failing.
Usage: benchmarks/control_table.py PATH/TO/vdvp [--cycle CSV] [--plants simplified,full]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SYSTEMS = ["baseline", "pi-20hz", "pi-60hz", "fblz-20hz", "fblz-60hz"]
# The systems that still limit-cycle on the shipped cycle (the README says why).
ALLOW_OSCILLATION = {"fblz-20hz", "fblz-60hz"}


def run(vdvp, system, cycle, plant):
    cmd = [vdvp, "-q", "duty", os.path.join(ROOT, "studies", "control", system + ".json"),
           "--cycle", cycle, "--plant", plant, "--json"]
    if system in ALLOW_OSCILLATION:
        cmd.append("--allow-oscillation")
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return {"error": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "exit %d" % p.returncode}
    return json.loads(p.stdout)


def cell(v, fmt):
    return "-" if v is None else fmt % v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("vdvp")
    ap.add_argument("--cycle", default=os.path.join(ROOT, "studies", "cycles", "transmission.csv"))
    ap.add_argument("--plants", default="simplified,full")
    a = ap.parse_args()
    print("| plant | system | median response [ms] | vs baseline | RMS error [bar] | "
          "max error [bar] | oscillation [bar] | spool within ±20 % / ±50 % | real-time factor |")
    print("|---|---|---|---|---|---|---|---|---|")
    for plant in a.plants.split(","):
        base = None
        for s in SYSTEMS:
            r = run(a.vdvp, s, a.cycle, plant)
            if "error" in r:
                print("| %s | %s | failed: %s ||||||| " % (plant, s, r["error"]))
                continue
            t = r.get("response_time_median_s")
            if s == "baseline":
                base = t
            ratio = t / base if (t is not None and base) else None
            spool = "-" if r.get("spool_within_20") is None else "%.0f %% / %.0f %%" % (
                100 * r["spool_within_20"], 100 * r["spool_within_50"])
            print("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                plant, s, cell(None if t is None else 1e3 * t, "%.0f"), cell(ratio, "%.2f"),
                cell(r.get("rms_error_bar"), "%.2f"), cell(r.get("max_error_bar"), "%.2f"),
                cell(r.get("oscillation_peak_rms_bar"), "%.2f"), spool,
                cell(r.get("real_time_factor"), "%.1f")))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
