#!/usr/bin/env bash
# Accuracy of the default solver settings (issue 11 item 1): runs the 64 + 32 surrogate DOE and
# the Table 3 sensitivity cases once at the defaults and once with rtol and atol_Pa both 100x
# tighter, and prints per output the largest relative difference default vs tight (against
# max(|tight|, 1e-3 of the column's largest |tight|), so outputs that cross zero are measured on
# their own scale), the case where it occurs, the steps per revolution and revolutions per case.
#   bash benchmarks/accuracy.sh [build/cli/vdvp] [WORKDIR]
# RTOL / ATOL_PA (environment) are the defaults the tight run divides by 100 (engine/case.hpp).
# The tight run also simulates at least TIGHT_MIN_REVS revolutions (default 3), so an early stop
# of the default run's steady test shows up as an error too. REUSE_TIGHT=1 reuses WORKDIR's
# tight.db from an earlier run of the same model version instead of recomputing it.
# Exit 0 when every output is within 2 %, 1 otherwise.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$src/build/cli/vdvp}")
dir=${2:-$(mktemp -d)}
rtol=${RTOL:-1e-5} atol=${ATOL_PA:-5} tight_revs=${TIGHT_MIN_REVS:-3}
mkdir -p "$dir"
studies="surrogate surrogate-validation sensitivity"
python3 - "$src" "$dir" "$rtol" "$atol" "$tight_revs" $studies <<'EOF'
import json, sys, os
src, d, rtol, atol = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
tight_revs = int(sys.argv[5])
base = json.load(open(f"{src}/studies/cases/table2.json"))
base["pump"] = f"{src}/studies/pumps/reference.json"
json.dump(base, open(f"{d}/base-default.json", "w"))
base["model"] = {"solver": {"rtol": rtol / 100, "atol_Pa": atol / 100},
                 "run": {"min_revolutions": tight_revs}}
json.dump(base, open(f"{d}/base-tight.json", "w"))
for s in sys.argv[6:]:
    st = json.load(open(f"{src}/studies/doe/{s}.json"))
    for who in ("default", "tight"):
        st["base_case"] = f"{d}/base-{who}.json"
        json.dump(st, open(f"{d}/{s}-{who}.json", "w"))
EOF
for who in default tight; do
  # REUSE_TIGHT=1 keeps a tight.db already in WORKDIR (the slow half; same model version).
  if [[ $who == tight && ${REUSE_TIGHT:-0} == 1 && -f $dir/tight.db ]]; then
    for s in $studies; do
      "$bin" cases --db "$dir/$who.db" --study "$s" --format json >"$dir/$who-$s.json"
    done
    continue
  fi
  rm -f "$dir/$who.db"
  for s in $studies; do
    start=$(date +%s.%N)
    "$bin" sweep "$dir/$s-$who.json" --db "$dir/$who.db" --quiet
    echo "$s $who: $(echo "$(date +%s.%N) - $start" | bc) s wall"
    "$bin" cases --db "$dir/$who.db" --study "$s" --format json >"$dir/$who-$s.json"
  done
done
python3 - "$dir" $studies <<'EOF'
import json, sys
d, studies = sys.argv[1], sys.argv[2:]
skip = {"wall_time_s", "revolutions", "steady", "speed_rpm", "temperature_C", "air_fraction"}
worst, scale, cost = {}, {}, {"default": [0, 0, 0], "tight": [0, 0, 0]}
rows = []
for s in studies:
    cases = {w: {c["index"]: c for c in json.load(open(f"{d}/{w}-{s}.json"))} for w in cost}
    for i, t in cases["tight"].items():
        a = cases["default"][i]
        if a["status"] != "done" or t["status"] != "done":
            print(f"  {s} case {i}: default {a['status']}, tight {t['status']}")
            continue
        rows.append((s, i, a, t))
        for w, c in (("default", a), ("tight", t)):
            cost[w][0] += c["solver"]["steps"]
            cost[w][1] += c["scalars"]["revolutions"]
            cost[w][2] += 1
        for k, v in t["scalars"].items():
            if k not in skip:
                scale[k] = max(scale.get(k, 0), abs(v))
for s, i, a, t in rows:
    for k, v in t["scalars"].items():
        if k in skip:
            continue
        # mass_balance_error is itself a residual (relative to the mass delivered): it is held to
        # the 1e-4 the mass balance test asks for, as a difference, not relative to itself.
        if k == "mass_balance_error":
            r = abs(a["scalars"][k] - v) / 1e-4 * 0.02
        else:
            r = abs(a["scalars"][k] - v) / max(abs(v), 1e-3 * scale[k], 1e-300)
        if r > worst.get(k, (-1,))[0]:
            f = t["factors"]
            where = f"{s}#{i} ({f.get('speed_rpm')} rpm, {f.get('p_out_bar')} bar, " \
                    f"{f.get('displacement_fraction')})"
            worst[k] = (r, where, a["scalars"][k], v)
print(f"{'output':24s} {'max rel err':>11s}  default vs tight at")
bad = 0
for k in sorted(worst):
    r, where, a, t = worst[k]
    bad |= r > 0.02
    print(f"{k:24s} {r:11.2e}  {a:.6g} vs {t:.6g}  {where}{'  > 2 %' if r > 0.02 else ''}")
for w, (steps, revs, n) in cost.items():
    print(f"{w}: {n} cases, {steps / revs:.0f} steps/rev, {revs / n:.2f} revolutions/case, "
          f"{steps / n:.0f} steps/case")
sys.exit(bad)
EOF
