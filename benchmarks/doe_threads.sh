#!/usr/bin/env bash
# Surrogate DOE benchmark (issue: batch engine): the 64 + 32 full-model runs of Sec. 8.2.2 at 1 and
# 2 threads into fresh databases; prints wall times, the speed-up and whether the results match.
# Run after scripts/build.sh: bash benchmarks/doe_threads.sh
set -euo pipefail
cd "$(dirname "$0")/.."
vdvp=./build/cli/vdvp
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
declare -A wall
for n in 1 2; do
  start=$(date +%s.%N)
  $vdvp sweep studies/doe/surrogate.json --db "$tmp/t$n.db" --threads "$n" --quiet
  $vdvp sweep studies/doe/surrogate-validation.json --db "$tmp/t$n.db" --threads "$n" --quiet
  end=$(date +%s.%N)
  wall[$n]=$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')
  $vdvp export --db "$tmp/t$n.db" --study surrogate --out "$tmp/e$n.csv"
  printf 'threads %d: %.2f s for 96 runs\n' "$n" "${wall[$n]}"
done
printf 'speed-up: %.2fx\n' "$(awk -v a="${wall[1]}" -v b="${wall[2]}" 'BEGIN { print a / b }')"
# Identical results except the measured wall time column.
col=$(head -1 "$tmp/e1.csv" | tr ',' '\n' | grep -n '^wall_time_s$' | cut -d: -f1)
if cmp -s <(cut -d, -f"$col" --complement "$tmp/e1.csv") <(cut -d, -f"$col" --complement "$tmp/e2.csv"); then
  echo "results identical for 1 and 2 threads"
else
  echo "results DIFFER between 1 and 2 threads"; exit 1
fi
