#!/usr/bin/env bash
# Issue 9's speed figures: the simplified plant with PI (20 Hz valve) over the shipped 60 s cycle,
# with the M1A ripple resolved (8.16) and with the mean moment only, and the full model with the
# baseline block over the same cycle; each on one core (taskset), real-time factor = simulated
# time / wall time. Usage: benchmarks/duty_realtime.sh [PATH/TO/vdvp]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=$(realpath "${1:-$root/build/cli/vdvp}")
cycle=$root/studies/cycles/transmission.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The same system with the mean moment only, next to the shipped files so its paths resolve.
mean=$root/studies/control/.bench-pi-20hz-mean.json
trap 'rm -rf "$tmp" "$mean"' EXIT
python3 - "$root/studies/control/pi-20hz.json" "$mean" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["name"] = j["name"] + "-mean-only"
j.setdefault("plant", {})["m1"] = "mean_only"
json.dump(j, open(sys.argv[2], "w"), indent=1)
PY
one() {  # label, system, plant
  local out
  out=$(taskset -c 0 "$vdvp" -q duty "$2" --cycle "$cycle" --plant "$3" --json)
  python3 -c 'import json,sys; d=json.loads(sys.argv[2]); print("%-44s %8.1fx real time (%.2f s wall for %.0f s; %d steps)" % (sys.argv[1], d["real_time_factor"], d["wall_time_s"], d["simulated_s"], d["solver"]["steps"]))' "$1" "$out"
}
one "simplified plant + PI 20 Hz, M1A ripple" "$root/studies/control/pi-20hz.json" simplified
one "simplified plant + PI 20 Hz, mean M1 only" "$mean" simplified
one "full model + baseline block" "$root/studies/control/baseline.json" full
