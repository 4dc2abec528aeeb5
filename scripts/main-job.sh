#!/usr/bin/env bash
# The main job on the built-in reference pump: the Table 2 point, the surrogate DOE of Sec. 8.2.2
# (64 runs + 32 validation runs) into the default SQLite database vdvp.db, and the surrogate fit.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p out
./build/cli/vdvp simulate studies/cases/table2.json
./build/cli/vdvp sweep studies/doe/surrogate.json --db vdvp.db
./build/cli/vdvp sweep studies/doe/surrogate-validation.json --db vdvp.db
./build/cli/vdvp fit surrogate --db vdvp.db --train surrogate --validate surrogate-validation \
  --out out/coeffs.json --parity-csv out/parity.csv
