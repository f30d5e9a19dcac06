#!/bin/sh
# The shipped driver's check (issue 14): 5 minutes of generated US-101 traffic (generator
# seed 21, not the training data's), then `sumo-gail eval` of the shipped driver next to
# IDM + MOBIL on 10 windows, both backgrounds, 10 and 100 cars. docs/fidelity/check/ holds
# the committed result; tests/shipped_driver.rs runs this again and requires every headline
# number inside its committed 95 % interval (a few minutes on 2 cores).
#   docs/fidelity/check.sh [WORK]       (WORK: default out/fidelity/check)
set -eu
BIN=${BIN:-target/release}
WORK=${1:-out/fidelity/check}
DRIVER=${DRIVER:-route:safe:lateral:configs/policies/us101_rail_reactive.pt}
mkdir -p "$WORK"
[ -f "$WORK/conv/expert-0750am-0805am.csv" ] || {
	"$BIN/ngsim_to_sumo" generate --out "$WORK/gen" --duration 300 --seed 21 > /dev/null
	"$BIN/ngsim_to_sumo" convert "$WORK/gen/trajectories-0750am-0805am.txt" --out "$WORK/conv" > /dev/null
}
for background in replay reactive; do
	"$BIN/sumo-gail" eval --models "shipped=$DRIVER,idm-mobil" --store "$WORK/conv/expert-0750am-0805am.csv" \
		--agents 10,100 --scenes 10 --rollouts 1 --background "$background" --out "$WORK/eval_$background" --workers 2 --quiet > /dev/null
	# the headline rows: the emergent rates, the error at 20 s, the realism composite
	awk -F, 'NR == 1 || $3 ~ /^(collision_rate|collided_share|off_road_rate|hard_brake_rate|realism_composite)$/ || ($3 == "position_rmse" && $4 == "20.0")' \
		"$WORK/eval_$background/eval.csv" > "$WORK/$background.csv"
done
