#!/usr/bin/env bash
# Results unchanged across a refactor: runs the 64 + 32 surrogate DOE with two vdvp binaries
# (e.g. a build of main before the change and one after) and compares every exported output:
# the largest relative difference per column (1e-9 absolute where a value is near zero), the
# count of bit-identical values, and the solver statistics of every case.
#   bash benchmarks/compare_doe.sh OLD/build/cli/vdvp NEW/build/cli/vdvp [WORKDIR]
# Exit 0 when every output agrees to 1e-6 relative, 1 otherwise.
set -euo pipefail
old=$1 new=$2 dir=${3:-$(mktemp -d)}
src=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$dir"
for who in old new; do
  bin=${!who}
  rm -f "$dir/$who.db"
  for s in surrogate surrogate-validation; do
    "$bin" sweep "$src/studies/doe/$s.json" --db "$dir/$who.db" --quiet
    "$bin" export --db "$dir/$who.db" --study "$s" --out "$dir/$who-$s.csv"
    "$bin" cases --db "$dir/$who.db" --study "$s" --format json |
      awk '/"key"/ {k=$2} /"(steps|rhs_evals|jac_evals|failures)"/ {print k, $1, $2}' |
      tr -d '",' >"$dir/$who-$s.solver"
  done
done
status=0
for s in surrogate surrogate-validation; do
  echo "== study $s"
  paste -d'\n' "$dir/old-$s.csv" "$dir/new-$s.csv" | awk -F, '
    NR == 1 { for (i = 1; i <= NF; ++i) name[i] = $i; n = NF; next }
    NR == 2 { next }
    NR % 2 == 1 { for (i = 1; i <= NF; ++i) a[i] = $i; next }
    {
      for (i = 1; i <= n; ++i) {
        c = name[i]
        if (c == "wall_time_s" || c == "attempts" || c == "error") continue
        if (a[i] == $i) { same[c]++; total[c]++; continue }
        total[c]++
        if (a[i] !~ /^-?[0-9.]/) { text[c]++; continue }
        d = a[i] - $i; if (d < 0) d = -d
        m = $i < 0 ? -$i : $i
        r = d / (m > 1e-3 ? m : 1e-3)  # 1e-6 relative, or 1e-9 absolute near zero
        if (r > worst[c]) worst[c] = r
      }
    }
    END {
      bad = 0
      for (i = 1; i <= n; ++i) {
        c = name[i]; if (!(c in total)) continue
        printf "  %-26s %3d/%3d bit-identical, max rel diff %.3g%s\n", c, same[c], total[c], worst[c], (c in text) ? ", TEXT DIFFERS" : ""
        if (worst[c] > 1e-6 || (c in text)) bad = 1
      }
      exit bad
    }' || status=1
  if cmp -s "$dir/old-$s.solver" "$dir/new-$s.solver"; then
    echo "  solver statistics: identical for every case ($(wc -l <"$dir/new-$s.solver") counters)"
  else
    echo "  solver statistics differ:"
    diff "$dir/old-$s.solver" "$dir/new-$s.solver" | head -20
  fi
done
echo "work files in $dir"
exit $status
