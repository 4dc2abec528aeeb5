"""Shared pieces of the synthetic duty-cycle generators (make-transmission-cycle.py,
make-speed-sweep-cycle.py): the test rig's load of Eq. 8.23, held and linear tables on an integer
millisecond grid, the event and segment records, and the writer of the cycle CSV with its JSON
sidecar (format: studies/cycles/README.md). Standard library only; the scripts import it from
their own directory.
"""
import json
import math
import os

A_823, B_823 = 0.01, 0.11  # Eq. 8.23: p [bar] = 0.01 Q^2 + 0.11 Q, Q in L/min
DISPLACEMENT_CC = 25.0     # reference pump at beta_max (studies/pumps/reference.json)
COLUMNS = "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm"


def q_823(p_bar):
    """The flow [L/min] the 8.23 load takes at p_bar."""
    return (-B_823 + math.sqrt(B_823 * B_823 + 4 * A_823 * p_bar)) / (2 * A_823)


def held(table, t):
    """The value of a (t_ms, value) step table at t: the last entry at or before t."""
    v = table[0][1]
    for tk, vk in table:
        if tk <= t:
            v = vk
    return v


def linear(table, t):
    """A (t_ms, value) breakpoint table, linear between breakpoints (a repeated time holds)."""
    for (t0, n0), (t1, n1) in zip(table, table[1:]):
        if t0 <= t <= t1:
            return n0 if t1 == t0 else n0 + (n1 - n0) * (t - t0) / (t1 - t0)
    return table[-1][1]


def band(n_rpm):
    """Sec. 8.3.2 (L1824): the tracking band, 1 bar at low speed, 1.5 bar at high."""
    return 1.0 if n_rpm <= 2000 else 1.5


def event(t0_ms, t1_ms, kind, direction, label, targets):
    return {"t_start_s": t0_ms / 1000, "t_end_s": t1_ms / 1000, "kind": kind,
            "direction": direction, "label": label, "targets": targets}


def write_cycle(out_dir, name, comment, rows, description, source, warmup_ms, gap_ms, events,
                segments):
    """Writes NAME.csv (a comment line, the column header, rows) and its sidecar NAME.json.

    rows are the CSV lines without newline; segments are (name, t0_ms, t1_ms, what) tuples.
    Returns the sidecar as written.
    """
    with open(os.path.join(out_dir, name + ".csv"), "w", newline="\n") as f:
        f.write("# " + comment + "\n")
        f.write(COLUMNS + "\n")
        f.write("\n".join(rows) + "\n")
    side = {
        "name": name,
        "description": description,
        "provenance": "synthetic",
        "source": source,
        "pump": "reference",
        "temperature_C": 50,
        "air_fraction": 0.03,
        "p_tank_bar_abs": 1.01325,
        "warmup_s": warmup_ms / 1000,
        "max_gap_s": gap_ms / 1000,
        "columns": {
            "t_s": {"unit": "s"},
            "speed_rpm": {"unit": "rpm", "interpolation": "linear"},
            "p_ref_bar": {"unit": "bar", "interpolation": "hold"},
            "load_a_bar_per_lpm2": {"unit": "bar/(L/min)^2", "interpolation": "hold"},
            "load_b_bar_per_lpm": {"unit": "bar/(L/min)", "interpolation": "hold"},
        },
        "limits": {
            "p_floor_bar": 3.0,
            "below_ref_margin_bar": 0.5,
            "tracking_bands": [{"speed_max_rpm": 2000, "band_bar": 1.0},
                               {"speed_max_rpm": 5500, "band_bar": 1.5}],
        },
        "events": events,
        "segments": [{"name": n, "t_start_s": a / 1000, "t_end_s": b / 1000, "what": w}
                     for n, a, b, w in segments],
    }
    with open(os.path.join(out_dir, name + ".json"), "w", newline="\n") as f:
        json.dump(side, f, indent=2)
        f.write("\n")
    return side
