#!/usr/bin/env bash
# The NLopt comparison behind the sizing's stage choice: the reference problem (studies/sizing/
# reference.json, nominal, no verification, no curves) with each global stage at the same budget
# of candidates, no polish, one shared database per algorithm. Reports the answer (least flow,
# then bandwidth), whether it is feasible and how many candidates it took.
# Usage: benchmarks/sizing_algorithms.sh [PATH/TO/vdvp] [BUDGET] [STUDY]   (STUDY: another
# sizing study with absolute paths, default the reference)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=$(realpath "${1:-$root/build/cli/vdvp}")
budget=${2:-30}
base=$(realpath "${3:-$root/studies/sizing/reference.json}")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp" "$root"/studies/sizing/.bench-alg-*.json' EXIT
printf "%-18s %10s %9s %8s %9s %8s\n" global candidates feasible "Q_N" "f_100" "wall_s"
for alg in bisection LN_COBYLA GN_ISRES GN_ORIG_DIRECT_L GN_DIRECT_L LN_BOBYQA; do
  study=$root/studies/sizing/.bench-alg-$alg.json
  python3 - "$base" "$study" "$alg" "$budget" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j.pop("scenarios", None)
j["verify_full_model"] = False
j["curves"] = {"flow_points": 0, "bandwidth_points": 0}
j["optimiser"].update({"global": sys.argv[3], "polish": "none", "max_evaluations": int(sys.argv[4])})
json.dump(j, open(sys.argv[2], "w"), indent=1)
PY
  "$vdvp" -q size-valve "$study" --db "$tmp/$alg.db" --threads 2 --curves-dir "$tmp" --json > "$tmp/$alg.json"
  python3 - "$alg" "$tmp/$alg.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2]))
n = sum(s.get("candidates", 0) for s in d["stages"] if isinstance(s.get("candidates"), int))
print("%-18s %10d %9s %8.2f %9.1f %8.0f" % (sys.argv[1], n, d["feasible"], d["rated_flow_lpm_at_5bar"], d["bandwidth_hz_100"] or float("nan"), d["wall_s"]))
PY
done
