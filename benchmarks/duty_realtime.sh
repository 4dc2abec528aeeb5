#!/usr/bin/env bash
# Issue 9's speed figures over the shipped 60 s cycle, each on one core (taskset -c CORE):
#   the simplified plant with PI on the 20 Hz design valve and on the Moog D633, with the M1A
#   ripple stepped (integrated step by step), harmonic (superposed analytically,
#   "plant": {"ripple": "harmonic"}) and the mean moment only; the full model with the baseline.
# Real-time factor = simulated time / time: "wall" is the duty run's own figure
# (real_time_factor), "cpu" the process's user + system time (steadier on a shared machine).
# Each case runs REPS times (default 3); the median and every repetition are printed.
# Usage: benchmarks/duty_realtime.sh [PATH/TO/vdvp]   (env: REPS, CORE, SKIP_FULL=1)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=$(realpath "${1:-$root/build/cli/vdvp}")
export VDVP_BENCH_ROOT=$root VDVP_BENCH_BIN=$vdvp
python3 - <<'PY'
import json, os, statistics, subprocess, sys, tempfile

root, vdvp = os.environ["VDVP_BENCH_ROOT"], os.environ["VDVP_BENCH_BIN"]
reps, core = int(os.environ.get("REPS", "3")), os.environ.get("CORE", "0")
cycle = os.path.join(root, "studies", "cycles", "transmission.csv")
ctl = os.path.join(root, "studies", "control")
made = []


def variant(base, plant):
    """The shipped system with plant options patched in, next to it so its paths resolve."""
    j = json.load(open(os.path.join(ctl, base + ".json")))
    j["name"] = j["name"] + "-" + "-".join(f"{k}-{v}" for k, v in plant.items())
    j.setdefault("plant", {}).update(plant)
    fd, path = tempfile.mkstemp(prefix=".bench-", suffix=".json", dir=ctl)
    with os.fdopen(fd, "w") as f:
        json.dump(j, f, indent=1)
    made.append(path)
    return path


def one(system, plant):
    cmd = ["taskset", "-c", core, vdvp, "-q", "duty", system, "--cycle", cycle, "--plant", plant,
           "--json"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = p.communicate()
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {err.decode()[-2000:]}")
    return json.loads(out)


def timed(system, plant):
    before = os.times()
    d = one(system, plant)
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system -
                                                           before.children_system)
    return d, cpu


cases = []
for valve, base in (("20 Hz", "pi-20hz"), ("Moog", "pi-moog")):
    cases.append((f"simplified + PI {valve}, ripple stepped", os.path.join(ctl, base + ".json"),
                  "simplified"))
    cases.append((f"simplified + PI {valve}, ripple harmonic",
                  variant(base, {"ripple": "harmonic"}), "simplified"))
    cases.append((f"simplified + PI {valve}, mean M1 only", variant(base, {"m1": "mean_only"}),
                  "simplified"))
if os.environ.get("SKIP_FULL") != "1":
    cases.append(("full model + baseline block", os.path.join(ctl, "baseline.json"), "full"))
try:
    print(f"one core (taskset -c {core}), {reps} repetitions; real-time factor wall / cpu")
    for label, system, plant in cases:
        wall, cpu, steps = [], [], None
        for _ in range(reps):
            d, c = timed(system, plant)
            wall.append(d["real_time_factor"])
            cpu.append(d["simulated_s"] / c if c > 0 else float("inf"))
            steps = d["solver"]["steps"]
        print(f"{label:44s} wall {statistics.median(wall):7.1f}x  cpu {statistics.median(cpu):7.1f}x"
              f"  ({steps} steps; wall " + ", ".join(f"{w:.1f}" for w in wall) + "; cpu " +
              ", ".join(f"{c:.1f}" for c in cpu) + ")", flush=True)
finally:
    for p in made:
        os.remove(p)
PY
