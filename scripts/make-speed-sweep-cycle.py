#!/usr/bin/env python3
"""Writes the synthetic speed-sweep duty cycle studies/cycles/speed-sweep.csv and its sidecar
speed-sweep.json: the experiments of Sec. 8.3 (Steps 6-10, L1805-1824) on the test rig's load of
Eq. 8.23. Deterministic, standard library only. Usage: scripts/make-speed-sweep-cycle.py [OUT_DIR]
(default: studies/cycles next to this script's repository root).

Part 1 (0-12 s), Steps 6-8: a constant reference of 6 bar while the speed ramps 1000 -> 3000 rpm
and back at 500 rpm/s (control-notes.md Sec. 3, "Experiment tests"). Part 2 (12-22 s), Steps 9-10:
a 6 <-> 12 bar square wave at 0.5 Hz while the speed ramps 2000 <-> 3000 rpm at 500 rpm/s.
The 8.23 load is fixed (the constant loading-valve position of the experiment). 6 bar, not 12,
holds part 1: at 1000 rpm the reference pump delivers at most 25 L/min, and 8.23 takes
29.6 L/min at 12 bar; so the square wave runs at 2000 rpm and above. See studies/cycles/README.md.
"""
import os
import sys

from cycle_writer import A_823, B_823, DISPLACEMENT_CC, band, event as ev, held, linear, q_823, \
    write_cycle

BETA_CHECK = (0.25, 0.85)  # the ideal beta stays inside the surrogates' 0.2-1.0 box with room

# Speed breakpoints (ms, rpm), linear between them.
SPEED = [
    (0, 1000), (2000, 1000), (6000, 3000), (7000, 3000), (11000, 1000), (12000, 1000),
    (14000, 2000), (16000, 2000), (18000, 3000), (20000, 2000), (22000, 2000),
]
# Reference steps (ms, bar gauge), held: a 0.5 Hz square wave from 16 s.
P_REF = [(0, 6), (16000, 12), (17000, 6), (18000, 12), (19000, 6), (20000, 12), (21000, 6)]
T_END = 22000
WARMUP_MS = 1000


def speed_at(t):
    return linear(SPEED, t)


def events():
    e = [ev(2000, 6000, "speed_transient", "up", "ramp 1000 -> 3000 rpm at 500 rpm/s, 6 bar",
            {"error_band_bar": 1.5}),
         ev(7000, 11000, "speed_transient", "down", "ramp 3000 -> 1000 rpm at 500 rpm/s, 6 bar",
            {"error_band_bar": 1.5}),
         ev(12000, 14000, "speed_transient", "up", "ramp 1000 -> 2000 rpm at 500 rpm/s, 6 bar",
            {"error_band_bar": 1.0})]
    for i, (t, p) in enumerate(P_REF[1:]):
        prev = P_REF[i][1]
        e.append(ev(t, t + 1000, "p_ref_step", "up" if p > prev else "down",
                    f"square wave {prev} -> {p} bar at {speed_at(t):.0f} rpm",
                    {"rise_time_s": 0.065, "overshoot_bar": 1.0,
                     "error_band_bar": band(speed_at(t))}))
    e.sort(key=lambda x: (x["t_start_s"], x["kind"]))
    return e


SEGMENTS = [
    ("warm-up", 0, 1000, "1000 rpm, 6 bar; excluded from the cycle metrics"),
    ("ramps-constant-reference", 1000, 12000, "Steps 6-8: 6 bar held while the speed ramps "
     "1000 -> 3000 -> 1000 rpm at 500 rpm/s"),
    ("to-2000", 12000, 16000, "1000 -> 2000 rpm at 500 rpm/s, 6 bar"),
    ("square-wave", 16000, 22000, "Steps 9-10: 6 <-> 12 bar at 0.5 Hz while the speed ramps "
     "2000 -> 3000 -> 2000 rpm at 500 rpm/s"),
]


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "studies", "cycles")
    ts = set(range(0, T_END + 1, 50))  # 50 ms; speed is linear, so the breakpoints carry it
    for tk in [t for t, _ in P_REF[1:]] + [t for t, _ in SPEED]:
        ts.update(range(max(0, tk - 50), min(T_END, tk + 200) + 1, 10))
    ts = sorted(ts)
    rows = []
    for t in ts:
        n, p = speed_at(t), held(P_REF, t)
        b = q_823(p) / (DISPLACEMENT_CC * n * 1e-3)
        if not (BETA_CHECK[0] <= b <= BETA_CHECK[1]):
            raise SystemExit(f"t = {t} ms: ideal beta {b:.3f} outside {BETA_CHECK}")
        rows.append(f"{t / 1000:.3f},{n:.7g},{p:g},{A_823:g},{B_823:g}")
    gap = max(b - a for a, b in zip(ts, ts[1:]))
    side = write_cycle(
        out, "speed-sweep",
        "Synthetic speed-sweep cycle of the Sec. 8.3 experiments on the 8.23 load; "
        "written by scripts/make-speed-sweep-cycle.py, see speed-sweep.json", rows,
        description="The Sec. 8.3 experiments as a cycle: a constant 6 bar reference through "
                    "1000 <-> 3000 rpm ramps at 500 rpm/s, then a 6 <-> 12 bar square wave at "
                    "0.5 Hz through 2000 <-> 3000 rpm ramps, on the test rig's load (8.23). "
                    "Not measured data: the measured traces (Fig. 81-84) are not available.",
        source="scripts/make-speed-sweep-cycle.py (deterministic); control-notes.md Sec. 3 "
               "(experiment tests); studies/cycles/README.md",
        warmup_ms=WARMUP_MS, gap_ms=gap, events=events(), segments=SEGMENTS)
    print(f"{len(rows)} samples, max gap {gap} ms, {len(side['events'])} events")


if __name__ == "__main__":
    main()
