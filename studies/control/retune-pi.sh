#!/usr/bin/env bash
# Re-derives the shipped PI systems' gains by the text's tuning procedure (Sec. 8.2.3;
# `vdvp analyze pi-tune`, control/pi_tuning.hpp): least predicted response time with gain margin
# >= 6 dB and phase margin >= 45 deg at every operating point of the cycle each system is run on.
# Run it after the surrogates or the pump change (the gains depend on both). The text's own gains
# (8.20: kp 5, ki 10 /s) stay in pi-20hz-text.json, pi-60hz-text.json and pi-moog-text.json.
#   bash studies/control/retune-pi.sh [path/to/vdvp]     (from the repository root)
set -euo pipefail
VDVP=${1:-build/cli/vdvp}
for s in pi-20hz pi-60hz; do
  "$VDVP" analyze pi-tune studies/control/$s.json --cycle studies/cycles/transmission.csv \
    --write studies/control/$s.json
done
"$VDVP" analyze pi-tune studies/control/pi-moog.json --cycle studies/cycles/speed-sweep.csv \
  --write studies/control/pi-moog.json
