#!/usr/bin/env bash
# The main job on the built-in reference pump: the Table 2 point, the surrogate DOE of Sec. 8.2.2
# (64 runs + 32 validation runs) into the default SQLite database vdvp.db, the surrogate fit, and
# the control systems over the shipped duty cycle.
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
# The control systems of Ch. 7-9: the Sec. 7.4 analysis of today's valve block, then the PI
# system on the simplified plant over the shipped duty cycle (metrics per event and per cycle).
# The text's PI gains (8.20) limit-cycle on the calibrated plant after large steps (see
# studies/control/README.md): --allow-oscillation reports the oscillation instead of exit 3.
./build/cli/vdvp analyze baseline
./build/cli/vdvp duty studies/control/pi-20hz.json --cycle studies/cycles/transmission.csv \
  --allow-oscillation --timeseries out/duty-pi-20hz.csv
# The report of everything above (model, surrogates, Sec. 7.4 analysis, baseline / PI / FBLZ over
# the duty cycle, provenance): vdvp report prints the path of the page it wrote.
./build/cli/vdvp report --db vdvp.db --out out/report
