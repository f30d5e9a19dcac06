#!/bin/sh
# The candidates' rows for the fidelity targets (docs/fidelity/experiments.md): `sumo-gail
# eval` on the held-out 08:05-08:20 of congested (DATA) and free-flow (FREE) traffic, both
# backgrounds, 10 and 100 cars, SCENES windows, next to the data, BC and IDM + MOBIL; then the
# test networks (docs/fidelity/networks.sh). Every argument is `name=policy.pt`.
#   docs/fidelity/final.sh fidelity=configs/policies/us101_fidelity.pt [...]
set -eu
BIN=${BIN:-target/release}
DATA=${DATA:-out/us101}
FREE=${FREE:-out/us101_free}
WORK=${WORK:-out/fidelity}
SCENES=${SCENES:-50}
WORKERS=${WORKERS:-2}
BC=${BC:-out/levers/bc/policy.pt}
models="bc=$BC,idm-mobil"
for m in "$@"; do models="$models,$m"; done
for traffic in congested free_flow; do
	case $traffic in congested) store=$DATA ;; *) store=$FREE ;; esac
	for background in replay reactive; do
		out="$WORK/$traffic/eval_$background"
		[ -f "$out/summary.md" ] && continue
		"$BIN/sumo-gail" eval --models "$models" --store "$store/expert-0805am-0820am.csv" --agents 10,100 \
			--scenes "$SCENES" --rollouts 1 --background "$background" --out "$out" --workers "$WORKERS" --quiet > /dev/null
	done
done
docs/fidelity/table.sh "$WORK"
echo
WORK="$WORK/networks" BIN="$BIN" docs/fidelity/networks.sh "bc=$BC" idm-mobil "$@"
