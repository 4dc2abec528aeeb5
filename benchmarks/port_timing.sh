#!/usr/bin/env bash
# The port-timing search of studies/pumps/README.md ("Port timing and the text's moments").
# Usage: bash benchmarks/port_timing.sh [VDVP] [GRID]   (GRID quick | small | full, default full)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vdvp=${1:-$root/build/cli/vdvp}
grid=${2:-full}
[ -x "$vdvp" ] || { echo "no vdvp binary at $vdvp" >&2; exit 1; }
exec python3 "$root/benchmarks/port_timing.py" "$vdvp" --grid "$grid" --jobs 2 \
  --out "port_timing-$grid.csv"
