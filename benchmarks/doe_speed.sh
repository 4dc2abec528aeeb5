#!/usr/bin/env bash
# Speed of the 64 + 32 surrogate DOE (studies/doe/surrogate.json and surrogate-validation.json)
# with two vdvp binaries side by side on the same machine: REPS repetitions (default 3) of each,
# alternating old and new, every run into a fresh temporary database with 2 threads. Prints the
# wall time of every run, the median and mean per binary, the speed-up (old / new, medians), and
# compares every output column of the two binaries' exports: the largest relative difference
# per output (1e-9 absolute where a value is near zero). Outputs are checked against TOL
# (default 0.02: the 2 % by which the defaults must match a 100x tighter run, issue 11).
#   bash benchmarks/doe_speed.sh OLD/build/cli/vdvp NEW/build/cli/vdvp [REPS]
#   (old: /work/wt-int/build/cli/vdvp, today's main). Env: TOL, THREADS (2), KEEP=1 keeps the
#   work directory, OLD_SRC=the old binary's source tree (its studies/ are swept by it).
# Exit 0 when every output agrees within TOL, 1 otherwise.
set -euo pipefail
old=$(realpath "$1") new=$(realpath "$2") reps=${3:-3}
tol=${TOL:-0.02} threads=${THREADS:-2}
src=$(cd "$(dirname "$0")/.." && pwd)
old_src=${OLD_SRC:-$src}  # the old binary's own studies/ (its pump file may lack newer keys)
dir=$(mktemp -d "${TMPDIR:-/tmp}/doe_speed.XXXXXX")
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$dir"' EXIT
studies=(surrogate surrogate-validation)

# One repetition: both studies into a fresh database; prints the wall seconds.
run_doe() {
  local bin=$1 db=$2 tree=${3:-$src} t0 t1 rc
  rm -f "$db"
  t0=$(date +%s.%N)
  for s in "${studies[@]}"; do
    rc=0
    (cd "$dir" && "$bin" sweep "$tree/studies/doe/$s.json" --db "$db" --threads "$threads" \
      --quiet) || rc=$?
    # 3 = the sweep finished but some cases failed: their outputs are compared like the rest.
    if [[ $rc != 0 && $rc != 3 ]]; then echo "$bin sweep $s: exit $rc" >&2; exit 1; fi
  done
  t1=$(date +%s.%N)
  echo "$t0 $t1" | awk '{printf "%.2f", $2 - $1}'
}

echo "old: $old"
echo "new: $new"
echo "64 + 32 surrogate DOE, $threads threads, $reps repetitions each, alternating (load: $(cut -d' ' -f1-3 /proc/loadavg))"
declare -a t_old t_new
for ((r = 1; r <= reps; ++r)); do
  t_old[r]=$(run_doe "$old" "$dir/old-$r.db" "$old_src")
  echo "  rep $r old: ${t_old[r]} s"
  t_new[r]=$(run_doe "$new" "$dir/new-$r.db")
  echo "  rep $r new: ${t_new[r]} s"
done
summary() { printf '%s\n' "$@" | sort -g | awk '{x[NR] = $1; s += $1}
  END {m = NR % 2 ? x[(NR + 1) / 2] : (x[NR / 2] + x[NR / 2 + 1]) / 2; printf "%.2f %.2f", m, s / NR}'; }
read -r med_old mean_old <<<"$(summary "${t_old[@]}")"
read -r med_new mean_new <<<"$(summary "${t_new[@]}")"
echo "wall old: median $med_old s, mean $mean_old s ($(printf '%s ' "${t_old[@]}")s)"
echo "wall new: median $med_new s, mean $mean_new s ($(printf '%s ' "${t_new[@]}")s)"
awk -v a="$med_old" -v b="$med_new" -v c="$mean_old" -v d="$mean_new" \
  'BEGIN {printf "speed-up old/new: %.2fx (medians), %.2fx (means)\n", a / b, c / d}'

# Outputs of the last repetition of each binary (every repetition computes the same numbers).
status=0
for s in "${studies[@]}"; do
  for who in old new; do
    bin=${!who}
    "$bin" export --db "$dir/$who-$reps.db" --study "$s" --out "$dir/$who-$s.csv"
  done
  echo "== outputs of study $s (max relative difference new vs old, TOL $tol)"
  # Matched by column name and row order (both exports list the cases by index).
  awk -F, -v tol="$tol" '
    /^#/ { next }
    FNR == NR {
      if (!oh) { oh = 1; for (i = 1; i <= NF; ++i) oname[i] = $i; on = NF; next }
      ++orow; for (i = 1; i <= NF; ++i) ov[orow, oname[i]] = $i; next
    }
    !nh { nh = 1; for (i = 1; i <= NF; ++i) { nname[i] = $i; innew[$i] = 1 }; nn = NF; next }
    {
      ++nrow
      for (i = 1; i <= nn; ++i) {
        c = nname[i]
        if (c ~ /wall_time|attempts|^error$|run_id|started|finished/) continue
        if (!((nrow, c) in ov)) { missing[c]++; continue }
        a = ov[nrow, c]; total[c]++
        if (a == $i) { same[c]++; continue }
        if (a !~ /^-?[0-9.]/ || $i !~ /^-?[0-9.]/) { text[c]++; continue }
        d = a - $i; if (d < 0) d = -d
        m = a < 0 ? -a : a
        r = d / (m > 1e-3 ? m : 1e-3)
        if (r > worst[c]) worst[c] = r
      }
    }
    END {
      bad = (orow != nrow)
      if (bad) printf "  ROW COUNTS DIFFER: old %d, new %d\n", orow, nrow
      for (i = 1; i <= nn; ++i) {
        c = nname[i]; if (!(c in total)) continue
        printf "  %-26s %3d/%3d bit-identical, max rel diff %.3g%s\n", c, same[c] + 0, total[c],
          worst[c] + 0, (c in text) ? ", TEXT DIFFERS" : ""
        if (worst[c] > tol || (c in text)) bad = 1
      }
      for (i = 1; i <= on; ++i) if (!(oname[i] in innew)) printf "  (column %s only in old)\n", oname[i]
      for (c in missing) printf "  (column %s only in new)\n", c
      exit bad
    }' "$dir/old-$s.csv" "$dir/new-$s.csv" || status=1
done
[[ ${KEEP:-0} == 1 ]] && echo "work files in $dir"
exit $status
