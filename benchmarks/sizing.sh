#!/usr/bin/env bash
# Issue 10's sizing times on 2 threads, each into a fresh database: the nominal sizing of
# studies/sizing/reference.json (its scenarios removed; with the full-model verification), then
# the robust one (the shipped study as is: scenario list + Monte Carlo). Wall and CPU time
# (user + sys: the machine is shared, wall alone overstates on a loaded VM). With KEEP=DIR the
# two --json results are kept as DIR/sizing-nominal.json and DIR/sizing-robust.json.
# Usage: [KEEP=DIR] benchmarks/sizing.sh [PATH/TO/vdvp]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=$(realpath "${1:-$root/build/cli/vdvp}")
tmp=$(mktemp -d)
nominal=$root/studies/sizing/.bench-nominal.json
trap 'rm -rf "$tmp" "$nominal"' EXIT
python3 - "$root/studies/sizing/reference.json" "$nominal" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j.pop("scenarios", None)
json.dump(j, open(sys.argv[2], "w"), indent=1)
PY
one() {  # label, study, db
  local t0 t1 out
  /usr/bin/time -f "%e %U %S" -o "$tmp/time" "$vdvp" -q size-valve "$2" --db "$3" --threads 2 \
    --curves-dir "$tmp" --json > "$tmp/out.json"
  python3 - "$1" "$tmp/out.json" "$tmp/time" <<'PY'
import json, sys
d = json.load(open(sys.argv[2])); wall, user, sys_ = map(float, open(sys.argv[3]).read().split()[-3:])
r = d["robust"]
def binds(a):
    b = a["binding_constraint"]
    return "%s%s in %s" % (b["name"], "" if b["event"] is None else " (event %d)" % b["event"], b["scenario"])
mc = r.get("monte_carlo", {}).get("robust")
print("%-8s %6.1f s wall, %6.1f s CPU, %4d duty cases | nominal %.2f L/min at 5 bar (%.2f (L/min)/bar), %.1f Hz at +-100 %%, binds %s | robust %.2f L/min, %.1f Hz, binds %s%s | active at the answer: %s | full model %s"
      % (sys.argv[1], wall, user + sys_, d["evaluations"], d["rated_flow_lpm_at_5bar"], d["flow_gain_lpm_per_bar"],
         d["bandwidth_hz_100"], binds(d), r["rated_flow_lpm_at_5bar"], r["bandwidth_hz_100"], binds(r),
         "" if not mc else ", Monte Carlo %d of %d" % (mc["meets_all"], mc["samples"]),
         d["active_constraint"]["name"], "meets" if d["verified_full_model"] else "FAILS"))
PY
  if [ -n "${KEEP:-}" ]; then mkdir -p "$KEEP" && cp "$tmp/out.json" "$KEEP/sizing-$1.json"; fi
}
one nominal "$nominal" "$tmp/nominal.db"
one robust "$root/studies/sizing/reference.json" "$tmp/robust.db"
