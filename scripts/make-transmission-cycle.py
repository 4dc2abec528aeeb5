#!/usr/bin/env python3
"""Writes the synthetic automatic-transmission duty cycle studies/cycles/transmission.csv and its
sidecar transmission.json (header, limits, events, segments). Deterministic, standard library only.

The cycle follows control-notes.md Sec. 4 ("the shipped synthetic cycle"); studies/cycles/README.md
says what each segment is and why. Usage: scripts/make-transmission-cycle.py [OUT_DIR]
(default: studies/cycles next to this script's repository root).

Everything is built on an integer millisecond grid so sample times print exactly.
"""
import os
import sys

from cycle_writer import A_823 as A_RIG, B_823 as B_RIG, DISPLACEMENT_CC, band, event as ev, \
    held, linear, q_823 as q_rig, write_cycle

# --- the load: p = a Q^2 + b Q (bar, L/min), the test-rig form of 8.23 scaled by an orifice
# factor k (k parallel rig restrictions): a = 0.01 / k^2, b = 0.11 / k, so Q_k(p) = k Q_rig(p).


def load_ab(k):
    return A_RIG / (k * k), B_RIG / k


def k_for(q_lpm, p_bar):
    """The orifice factor that draws q_lpm at p_bar."""
    return q_lpm / q_rig(p_bar)


BETA_BOX = (0.2, 1.0)    # surrogate DOE: 20-100 % of beta_max (studies/doe/surrogate.json)
BETA_CHECK = (0.25, 0.85)  # what this script demands of the ideal beta (margin for leakage)

K_IDLE = 0.6     # 11.8 L/min of lube and leakage at 6 bar, constant at idle
K_DRIVE1 = 1.0   # the test rig itself (8.23): 19.6 L/min at 6 bar
K_DRIVE2 = 1.5   # converter lock-up and cooler flow after the 1-2 upshift: 29.4 L/min at 6 bar
K_CRUISE = 2.3   # 40.3 L/min at 5 bar: keeps beta >= 0.29 at 5500 rpm
K_COOLER = 2.8   # cooler bypass closed during cruise: 49.1 L/min at 5 bar
K_FILL1 = k_for(K_IDLE * q_rig(12) + 8.0, 12)    # +8 L/min fill pulse on the idle load
K_FILL2 = k_for(K_DRIVE1 * q_rig(12) + 6.0, 12)  # +6 L/min on the drive load
K_FILL3 = k_for(K_IDLE * q_rig(12) + 6.0, 12)    # +6 L/min on the idle load

# Speed breakpoints (ms, rpm), linear between them.
SPEED = [
    (0, 700), (6500, 700), (7000, 620), (7500, 700),      # idle, accessory dip
    (8000, 700), (9200, 2500),                            # launch 1: 1500 rpm/s
    (11100, 2500), (11500, 1700),                         # 1-2 upshift ratio change
    (12800, 3000),                                        # ramp at 1000 rpm/s
    (14000, 3000), (14100, 2300),                         # tip-out (sizing event)
    (16000, 2300), (16500, 2000),
    (21000, 2000), (23000, 4000),                         # acceleration, 1000 rpm/s
    (25000, 4000), (28000, 5500),                         # to cruise, 500 rpm/s
    (34000, 5500), (36000, 4500),
    (42000, 4500), (45000, 2500),                         # coast-down
    (47000, 2500), (50000, 700),                          # to a stop
    (53000, 700), (53800, 2700),                          # launch 2: 2500 rpm/s
    (56000, 2700), (58000, 2400), (60000, 2400),
]
# Reference pressure steps (ms, bar gauge), held.
P_REF = [
    (0, 6), (8400, 12), (9200, 6),        # clutch fill 1
    (10500, 12), (11100, 6),              # clutch fill 2 (upshift)
    (17000, 10), (19000, 6),              # Fig. 73-like set-point step and back
    (24000, 5),                           # cruise
    (38000, 18), (39500, 5),              # the 18 bar event
    (45000, 6),
    (53200, 12), (53800, 6),              # clutch fill 3 (second launch)
]
# Load steps (ms, k), held.
LOAD = [
    (0, K_IDLE), (8400, K_FILL1), (8800, K_IDLE), (9200, K_DRIVE1),
    (10500, K_FILL2), (10800, K_DRIVE1), (11100, K_DRIVE2),
    (24000, K_CRUISE), (30000, K_COOLER), (32000, K_CRUISE),
    (45000, K_DRIVE2), (48000, K_DRIVE1), (49500, K_IDLE),
    (53200, K_FILL3), (53500, K_IDLE), (53800, K_DRIVE2),
]
T_END = 60000
WARMUP_MS = 5000


def speed_at(t):
    return linear(SPEED, t)


def sample_times():
    ts = set(range(0, T_END + 1, 100))  # 100 ms where nothing changes
    for t0, t1 in ((a, b) for (a, _), (b, _) in zip(SPEED, SPEED[1:])):
        if SPEED and speed_at(t0) != speed_at(t1):  # ramps: 50 ms
            ts.update(range(t0, t1 + 1, 50))
    for tk in [t for t, _ in P_REF[1:] + LOAD[1:]] + [t for t, _ in SPEED]:
        ts.update(range(max(0, tk - 50), min(T_END, tk + 300) + 1, 10))  # 10 ms around changes
    return sorted(ts)


def fmt(x, digits=6):
    s = f"{x:.{digits}g}"
    return s


def beta_ideal(t):
    """Q_load(p_ref) / Q_th(n): the displacement fraction a leak-free pump needs."""
    k, p, n = held(LOAD, t), held(P_REF, t), speed_at(t)
    return k * q_rig(p) / (DISPLACEMENT_CC * n * 1e-3)


def ref_targets(t_ms):
    return {"rise_time_s": 0.1, "delay_s": 0.05, "overshoot_bar": 1.0,
            "error_band_bar": band(speed_at(t_ms))}


def events():
    e = []
    nxt = {t: (P_REF[i + 1][0] if i + 1 < len(P_REF) else T_END) for i, (t, _) in enumerate(P_REF)}
    labels = {8400: "clutch fill 1 (launch), 6 -> 12 bar", 9200: "fill 1 done, 12 -> 6 bar",
              10500: "clutch fill 2 (1-2 upshift), 6 -> 12 bar", 11100: "fill 2 done, 12 -> 6 bar",
              17000: "Fig. 73-like set-point step 6 -> 10 bar", 19000: "set point back 10 -> 6 bar",
              24000: "cruise set point 6 -> 5 bar", 38000: "18 bar event (kickdown), 5 -> 18 bar",
              39500: "18 bar event ends, 18 -> 5 bar", 45000: "coast set point 5 -> 6 bar",
              53200: "clutch fill 3 (second launch), 6 -> 12 bar", 53800: "fill 3 done, 12 -> 6 bar"}
    prev = P_REF[0][1]
    for t, p in P_REF[1:]:
        end = min(nxt[t], t + 2000)
        e.append(ev(t, end, "p_ref_step", "up" if p > prev else "down", labels[t], ref_targets(t)))
        prev = p
    flow = [(8400, 8800, "up", "fill 1 pulse, +8 L/min"), (8800, 9200, "down", "fill 1 pulse ends"),
            (10500, 10800, "up", "fill 2 pulse, +6 L/min"), (10800, 11100, "down", "fill 2 pulse ends"),
            (30000, 32000, "up", "cooler bypass closes, +8.8 L/min at 5 bar"),
            (32000, 34000, "down", "cooler bypass opens"),
            (48000, 49500, "down", "converter unlocks on the coast-down"),
            (49500, 50500, "down", "vehicle stopped, idle load"),
            (53200, 53500, "up", "fill 3 pulse, +6 L/min"), (53500, 53800, "down", "fill 3 pulse ends")]
    for t0, t1, d, lbl in flow:
        e.append(ev(t0, t1, "flow_step", d, lbl, {"error_band_bar": band(speed_at(t0))}))
    speed = [(6500, 7000, "down", "idle dip 700 -> 620 rpm (accessory load)"),
             (8000, 9200, "up", "launch 1 ramp 700 -> 2500 rpm at 1500 rpm/s"),
             (11100, 11500, "down", "1-2 upshift, 2500 -> 1700 rpm"),
             (11500, 12800, "up", "ramp 1700 -> 3000 rpm at 1000 rpm/s"),
             (14000, 15000, "down",
              "sizing event: tip-out 3000 -> 2300 rpm in 100 ms, ideal beta +30 %"),
             (21000, 23000, "up", "acceleration 2000 -> 4000 rpm"),
             (25000, 28000, "up", "to cruise 4000 -> 5500 rpm"),
             (42000, 45000, "down", "coast-down 4500 -> 2500 rpm"),
             (53000, 53800, "up", "launch 2 ramp 700 -> 2700 rpm at 2500 rpm/s")]
    for t0, t1, d, lbl in speed:
        e.append(ev(t0, t1, "speed_transient", d, lbl, {"error_band_bar": band(speed_at(t0))}))
    e.sort(key=lambda x: (x["t_start_s"], x["kind"]))
    return e


SEGMENTS = [
    ("warm-up", 0, 5000, "idle at 700 rpm, 6 bar, idle load; excluded from the cycle metrics"),
    ("idle", 5000, 8000, "700 rpm with an accessory dip to 620 rpm at 6.5-7.5 s; 6 bar; "
     "11.8 L/min constant lube and leakage"),
    ("launch-1", 8000, 10500, "700 -> 2500 rpm at 1500 rpm/s; clutch fill 6 -> 12 -> 6 bar for "
     "0.8 s from 8.4 s with a +8 L/min pulse for 0.4 s; drive load from 9.2 s"),
    ("upshift", 10500, 12800, "clutch fill 6 -> 12 -> 6 bar for 0.6 s with a +6 L/min pulse; "
     "ratio change 2500 -> 1700 rpm; ramp to 3000 rpm at 1000 rpm/s; load to k = 1.5"),
    ("tip-out", 12800, 16500, "the sizing event (L1679): 3000 -> 2300 rpm in 100 ms at 6 bar and "
     "a constant load, so the ideal beta rises 30 % in 100 ms; then 2000 rpm"),
    ("set-point-step", 16500, 21000, "Fig. 73-like step 6 -> 10 bar at 2000 rpm and constant "
     "load, held 2 s, and back"),
    ("acceleration", 21000, 25000, "2000 -> 4000 rpm at 1000 rpm/s; cruise load and 5 bar "
     "from 24 s"),
    ("cruise", 25000, 42000, "4000 -> 5500 rpm, 5 bar; cooler flow step +8.8 L/min at 30-32 s; "
     "5500 -> 4500 rpm; the 18 bar event at 38-39.5 s"),
    ("coast-down", 42000, 50000, "4500 -> 2500 rpm, 6 bar, then to a stop at 700 rpm; the load "
     "falls in two flow steps"),
    ("idle-2", 50000, 53000, "700 rpm, 6 bar, idle load"),
    ("launch-2", 53000, 56000, "700 -> 2700 rpm at 2500 rpm/s; clutch fill 6 -> 12 -> 6 bar for "
     "0.6 s from 53.2 s with a +6 L/min pulse for 0.3 s"),
    ("drive-off", 56000, 60000, "2700 -> 2400 rpm at 6 bar"),
]


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "studies", "cycles")
    ts = sample_times()
    rows = []
    for t in ts:
        n, p = speed_at(t), held(P_REF, t)
        b = beta_ideal(t)
        if not (600 <= n <= 5500 and 5 <= p <= 18):
            raise SystemExit(f"t = {t} ms: {n} rpm, {p} bar outside the surrogate box")
        if not (BETA_CHECK[0] <= b <= BETA_CHECK[1]):
            raise SystemExit(f"t = {t} ms: ideal beta {b:.3f} outside {BETA_CHECK}")
        a_, b_ = load_ab(held(LOAD, t))
        rows.append(f"{t / 1000:.3f},{n:.7g},{p:g},{fmt(a_)},{fmt(b_)}")
    gaps = max(b - a for a, b in zip(ts, ts[1:]))
    side = write_cycle(
        out, "transmission",
        "Synthetic automatic-transmission duty cycle; written by "
        "scripts/make-transmission-cycle.py, see transmission.json and README.md", rows,
        description="Synthetic automatic-transmission cycle of 60 s (control-notes.md Sec. 4): "
                    "idle, two launches with clutch-fill plateaus, an upshift, the Ch. 8 sizing "
                    "event (tip-out), a Fig. 73-like set-point step, cruise at 4000-5500 rpm "
                    "and 5 bar, one 18 bar event, a coast-down to a stop. Not measured data.",
        source="scripts/make-transmission-cycle.py (deterministic); segments in "
               "studies/cycles/README.md",
        warmup_ms=WARMUP_MS, gap_ms=gaps, events=events(), segments=SEGMENTS)
    lo = min(beta_ideal(t) for t in ts)
    hi = max(beta_ideal(t) for t in ts)
    print(f"{len(rows)} samples, max gap {gaps} ms, ideal beta {lo:.3f}-{hi:.3f}, "
          f"{len(side['events'])} events")


if __name__ == "__main__":
    main()
