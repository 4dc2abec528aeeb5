#!/usr/bin/env bash
# Regenerates studies/control/reference-surrogates.json, the simplified plant's surrogates
# (M_1M 8.17, M_1A 8.18, Q_A* 8.19) for the reference pump: the 64-run DOE of Sec. 8.2.2
# (studies/doe/surrogate.json) and its 32 validation runs (surrogate-validation.json) swept into a
# throw-away database, then `vdvp fit surrogate`. The database is removed afterwards; the file
# records its name only (reference-surrogates.db) and the case ids it was fitted on.
# Usage: bash scripts/make-reference-surrogates.sh [THREADS]   (VDVP=path overrides the binary)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=${VDVP:-$root/build/cli/vdvp}
threads=${1:-2}
[ -x "$vdvp" ] || { echo "no vdvp binary at $vdvp (build it: cmake --build build --target vdvp)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
"$vdvp" -q sweep "$root/studies/doe/surrogate.json" --db reference-surrogates.db --threads "$threads"
"$vdvp" -q sweep "$root/studies/doe/surrogate-validation.json" --db reference-surrogates.db \
  --threads "$threads"
"$vdvp" fit surrogate --db reference-surrogates.db --train surrogate \
  --validate surrogate-validation --out "$root/studies/control/reference-surrogates.json"
