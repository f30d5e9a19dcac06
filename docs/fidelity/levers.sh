#!/bin/sh
# Issue 14's lever experiments (`make levers`): each lever fine-tunes the same policy
# (BASE, by default the paper's full schedule's result, `make schedule`) for the same
# budget with one change to configs/rail_finetune.toml, then `sumo-gail eval` measures it
# on the held-out period 08:05-08:20 in both backgrounds at 10 and 100 cars. The rows
# go to docs/fidelity/experiments.md by hand, with what was kept.
#
# The budget (BUDGET): 40 iterations of 20,000 agent-steps at 50 cars, the critic at 10
# epochs: about 4-6 minutes a lever on 2 cores, 3 more for its evaluation.
# A lever that finished (WORK/<lever>/eval/summary.md) is not run again.
#   docs/fidelity/levers.sh [LEVER...]     (default: all of them)
set -eu

BIN=${BIN:-target/release}
DATA=${DATA:-out/us101}
FREE=${FREE:-out/us101_free}
WORK=${WORK:-out/levers}
BASE=${BASE:-out/schedule/rail2/policy.pt}
WORKERS=${WORKERS:-2}
SCENES=${SCENES:-20}
mkdir -p "$WORK"
[ -x "$WORK/sumo-gail" ] || cp "$BIN/sumo-gail" "$WORK/sumo-gail"
SG="$WORK/sumo-gail"
BUDGET="--set gail.iterations=40 --set gail.batch=20000 --set gail.agents=50 --set gail.max_agents=50 --set gail.critic.epochs=10 --set gail.checkpoint_every=40"
DEMOS=$(realpath "$DATA/demos-0750am-0805am")
STORE=$(realpath "$DATA/expert-0750am-0805am.csv")
HELD_OUT=$(realpath "$DATA/expert-0805am-0820am.csv")

# settings of each lever, on top of the budget
settings() {
	case $1 in
	control) echo "" ;;
	reactive) echo "--set gail.scenes.background=\"reactive\"" ;;
	mixed) echo "--set gail.scenes.reactive_share=0.5" ;;
	free_flow) echo "--set data.demonstrations=\"$(realpath "$FREE/demos-0750am-0805am")\" --set gail.scenes.expert_store=\"$(realpath "$FREE/expert-0750am-0805am.csv")\"" ;;
	penalty_x5) echo "--set gail.rail.penalty=10000.0" ;;
	binary_penalty) echo "--set gail.rail.smooth=false" ;;
	agents_100) echo "--set gail.agents=100 --set gail.max_agents=100 --set gail.batch=40000" ;;
	longer) echo "--set gail.iterations=120" ;;
	reactive_longer) echo "--set gail.scenes.background=\"reactive\" --set gail.iterations=120" ;;
	*) echo "levers: unknown lever $1" >&2; exit 2 ;;
	esac
}

# the lever's policy on the held-out period: both backgrounds, 10 and 100 cars
evaluate() {
	name=$1 policy=$2
	for background in replay reactive; do
		out="$WORK/$name/eval_$background"
		[ -f "$out/summary.md" ] && continue
		case $policy in *=*) models=$policy ;; *) models="$name=$policy" ;; esac
		"$SG" eval --models "$models" --store "$HELD_OUT" --agents 10,100 --scenes "$SCENES" --rollouts 1 \
			--background "$background" --out "$out" --workers "$WORKERS" --quiet
	done
}

lever() {
	name=$1
	[ -f "$WORK/$name/eval_reactive/summary.md" ] && return 0
	echo "levers: $name" >&2
	start=$(date +%s)
	if [ ! -f "$WORK/$name/policy.pt" ]; then
		# shellcheck disable=SC2046 # the settings are words
		eval "\"$SG\" train --config configs/rail_finetune.toml --out \"$WORK/$name\" --overwrite --resume \"$BASE\" --workers $WORKERS --quiet \
			--set data.demonstrations=\\\"$DEMOS\\\" --set gail.scenes.expert_store=\\\"$STORE\\\" \
			--set gail.evaluation.expert_store=\\\"$HELD_OUT\\\" $BUDGET $(settings "$name")"
	fi
	trained=$(date +%s)
	evaluate "$name" "$WORK/$name/policy.pt"
	echo "$name	$((trained - start))	$(( $(date +%s) - trained ))" >> "$WORK/times.tsv"
}

# the rows to beat: BC (trained on DATA, as the schedule's), the base, the shipped policy, IDM + MOBIL
baselines() {
	[ -f "$WORK/baselines/eval_reactive/summary.md" ] && return 0
	echo "levers: baselines" >&2
	start=$(date +%s)
	[ -f "$WORK/bc/policy.pt" ] || "$SG" train --config docs/shipped_policy/bc.toml --out "$WORK/bc" --overwrite --quiet --set "data.demonstrations=\"$DEMOS\""
	mkdir -p "$WORK/baselines"
	evaluate baselines "bc=$WORK/bc/policy.pt,base=$BASE,shipped=configs/policies/us101_rail.pt,idm-mobil"
	echo "baselines	0	$(( $(date +%s) - start ))" >> "$WORK/times.tsv"
}

if [ $# -eq 0 ]; then
	set -- baselines control reactive mixed penalty_x5 binary_penalty free_flow agents_100 longer reactive_longer
fi
for l in "$@"; do
	if [ "$l" = baselines ]; then baselines; else lever "$l"; fi
done
