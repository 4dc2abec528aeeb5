#!/usr/bin/env bash
# The main job on the built-in reference pump: the Table 2 point, the surrogate DOE of Sec. 8.2.2
# (64 runs + 32 validation runs) into the default SQLite database vdvp.db, the surrogate fit, and
# the control systems over the shipped duty cycle, and the valve sizing on the fitted surrogates.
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
# The PI system carries the gains of the text's tuning procedure for the calibrated chamber
# (vdvp analyze pi-tune; 8.20's own gains limit-cycle there, studies/control/README.md), so it
# passes vdvp duty's sustained-oscillation check.
./build/cli/vdvp analyze baseline
./build/cli/vdvp duty studies/control/pi-20hz.json --cycle studies/cycles/transmission.csv \
  --timeseries out/duty-pi-20hz.csv
# Valve sizing (issue 10) on the surrogates this job just fitted: the shipped reference study with
# its system's surrogates replaced by out/coeffs.json; nominal and robust answers beside the
# dissertation's, the trade-off curves into out/sizing/, every case into vdvp.db (a re-run reads them).
python3 - "$PWD" <<'PY'
import json, os, sys
root = sys.argv[1]
ctl = os.path.join(root, "studies/control")
s = json.load(open(os.path.join(ctl, "pi-20hz.json")))
s["name"] = "pi-20hz-fitted"
s["pump"]["file"] = os.path.join(ctl, s["pump"]["file"])
s["surrogates"] = os.path.join(root, "out/coeffs.json")
s["valve"] = os.path.join(ctl, s["valve"])
json.dump(s, open(os.path.join(root, "out/pi-20hz-fitted.json"), "w"), indent=1)
st = json.load(open(os.path.join(root, "studies/sizing/reference.json")))
st["name"] = "reference-fitted"
st["system"] = os.path.join(root, "out/pi-20hz-fitted.json")
st["cycle"] = os.path.join(root, "studies/cycles/transmission.csv")
json.dump(st, open(os.path.join(root, "out/sizing-reference.json"), "w"), indent=1)
PY
mkdir -p out/sizing
./build/cli/vdvp size-valve out/sizing-reference.json --db vdvp.db --curves-dir out/sizing
# The report of everything above (model, surrogates, Sec. 7.4 analysis, baseline / PI / FBLZ over
# the duty cycle, provenance): vdvp report prints the path of the page it wrote.
./build/cli/vdvp report --db vdvp.db --out out/report --sizing out/sizing
