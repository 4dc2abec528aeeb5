#!/usr/bin/env bash
# Sensitivity of the duty-cycle response times to the control chamber's |tau_RC| = |dV_D/dbeta|
# (issue 9 item 7; studies/control/README.md "Control-chamber calibration").
# Runs the baseline and PI-20 systems on the simplified plant over studies/cycles/transmission.csv
# for |tau_RC| in {1,2,3,4,6,8}e-4 m^3 and prints, per system and value, over the cycle's
# p_ref_step events: the median 10-90 % rise time, the median delay, the median and largest
# overshoot, the cycle's response_time_median_s and RMS error.
# The chamber is overridden in temporary system files: tau_rc_m3 = -|tau|, dV_D/dbeta = tau_RC
# (virtual work), V_D0 = |tau|*beta_max + 5.2 cc (the same 5.2 cc left at beta_max as the
# shipped 1e-4 / 15 cc chamber).
# Usage: benchmarks/control_sensitivity.sh PATH/TO/vdvp [TAU_LIST (default "1 2 3 4 6 8", in 1e-4 m^3)] [SYSTEMS (default "baseline pi-20hz")]
set -euo pipefail
vdvp=${1:?usage: $0 PATH/TO/vdvp [taus in 1e-4 m^3] [systems]}
taus=${2:-"1 2 3 4 6 8"}
systems=${3:-"baseline pi-20hz"}
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "# per system and |tau_RC|: the Fig. 73-like step 6 -> 10 bar at 17 s (rise 10-90 %, delay, overshoot);"
echo "# over the p_ref_step events: median rise of the up-steps and of the down-steps, median delay,"
echo "# median and largest overshoot; vdvp's response_time_median_s; RMS error over the cycle; wall time"
printf '%-9s %6s %7s | %6s %6s %6s | %6s %6s %6s | %6s %6s %6s | %6s %5s\n' system tau VD0 \
  f73_tr f73_td f73_os up_tr dn_tr td_med os_med os_max resp rms wall
printf '%-9s %6s %7s | %6s %6s %6s | %6s %6s %6s | %6s %6s %6s | %6s %5s\n' "" e-4m3 cc \
  s s bar s s s bar bar s bar s
for sys in $systems; do
  for t in $taus; do
    f="$tmp/$sys-$t.json"
    python3 - "$root/studies/control/$sys.json" "$f" "$t" "$root" <<'PY'
import json, math, os, sys
src, dst, t, root = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
d = json.load(open(src))
base = os.path.dirname(src)
pump = d["pump"]
pump_file = pump["file"] if isinstance(pump, dict) else pump
def merge(a, b):  # RFC 7396
    if not isinstance(b, dict): return b
    a = dict(a) if isinstance(a, dict) else {}
    for k, v in b.items():
        if v is None: a.pop(k, None)
        else: a[k] = merge(a.get(k), v)
    return a
beta_max = math.radians(5.6)
tau = t * 1e-4
adj = {"tau_rc_m3": -tau,
       "control_chamber": {"V0_cc": round(tau * 1e6 * beta_max + 5.2, 3),
                           "dV_dbeta_cc_per_rad": -tau * 1e6}}
# A patched copy of the pump file (the same RFC 7396 merge as a system file's "adjustment"
# override, so the script runs on any vdvp that reads a system file).
pj = json.load(open(os.path.join(base, pump_file)))
if isinstance(pump, dict) and "adjustment" in pump:
    pj["adjustment"] = merge(pj["adjustment"], pump["adjustment"])
pj["adjustment"] = merge(pj["adjustment"], adj)
json.dump(pj, open(dst + ".pump.json", "w"), indent=1)
d["pump"] = dst + ".pump.json"
d["surrogates"] = os.path.join(base, d["surrogates"])
if isinstance(d.get("valve"), str):
    d["valve"] = os.path.join(base, d["valve"])
c = d.get("controller", {})
if "schedules" in c:
    c["schedules"] = os.path.join(base, c["schedules"])
json.dump(d, open(dst, "w"), indent=1)
PY
    s=$(date +%s.%N)
    if "$vdvp" duty "$f" --cycle "$root/studies/cycles/transmission.csv" --plant simplified \
         --json -q --allow-oscillation > "$tmp/out.json" 2> "$tmp/err.txt"; then
      e=$(date +%s.%N)
      python3 - "$tmp/out.json" "$sys" "$t" "$(echo "$e - $s" | bc)" <<'PY'
import json, math, statistics as st, sys
d = json.load(open(sys.argv[1])); sysname, t, wall = sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
ev = [e for e in d["events"] if e["kind"] == "p_ref_step"]
def med(evs, k):
    v = [e[k] for e in evs if e.get(k) is not None]
    return st.median(v) if v else None
up = [e for e in ev if "->" in e["label"] and float(e["label"].split("->")[0].split()[-1]) < float(e["label"].split("->")[1].split()[0])]
dn = [e for e in ev if e not in up]
f73 = next((e for e in ev if "Fig. 73" in e["label"]), {})
os_all = [e["overshoot_bar"] for e in ev if e.get("overshoot_bar") is not None]
f = lambda x: "-" if x is None else "%.3f" % x
print("%-9s %6.1f %7.2f | %6s %6s %6s | %6s %6s %6s | %6s %6s %6s | %6s %5.1f" % (
    sysname, t, t * 1e2 * math.radians(5.6) + 5.2,
    f(f73.get("rise_time_s")), f(f73.get("delay_s")), f(f73.get("overshoot_bar")),
    f(med(up, "rise_time_s")), f(med(dn, "rise_time_s")), f(med(ev, "delay_s")),
    f(med(ev, "overshoot_bar")), f(max(os_all) if os_all else None), f(d.get("response_time_median_s")),
    f(d.get("rms_error_bar")), wall))
PY
    else
      printf '%-10s %8s  run failed: %s\n' "$sys" "$t" "$(tail -1 "$tmp/err.txt")"
    fi
  done
done
