#!/bin/sh
# The paper's whole training schedule with the project's own commands (`make schedule`):
# BC (the shipped policy's 3 epochs), then PS-GAIL with RAIL phase 1 (configs/rail.toml:
# 1000 iterations, batch 10,000, 10 -> 50 cars) and phase 2 (configs/rail_finetune.toml:
# 200 iterations, batch 40,000, 100 cars), no early stop; then `sumo-gail eval` of the
# result next to the shipped policy on the held-out period 08:05-08:20.
#
# About 2.5 hours on 2 cores at the configs' 40 critic epochs, 1 hour at 10 (the critic bounds
# every iteration; see the README's training benchmark).
# A step that finished (WORK/<step>.done) is not run again, and an interrupted phase goes
# on from its last checkpoint (`--resume`, which repeats the uninterrupted run exactly).
# WORK/times.tsv has each step's wall time. Arguments go to both phases' `train`
# (e.g. `--set gail.critic.epochs=10`), after the data paths.
set -eu

BIN=${BIN:-target/release}
DATA=${DATA:-out/us101}
WORK=${WORK:-out/schedule}
WORKERS=${WORKERS:-2}
for f in "$DATA/demos-0750am-0805am.bin" "$DATA/expert-0805am-0820am.csv"; do
	[ -f "$f" ] || { echo "schedule: $f is missing (make ngsim-demo makes it)" >&2; exit 1; }
done
mkdir -p "$WORK"
# the run keeps its own copy of the binary: a rebuild meanwhile does not change it
[ -x "$WORK/sumo-gail" ] || cp "$BIN/sumo-gail" "$WORK/sumo-gail"
SG="$WORK/sumo-gail"
TIMES="$WORK/times.tsv"
# the data of DATA, whatever the configs' own paths say
DEMOS=$(realpath "$DATA/demos-0750am-0805am")
set -- --set "data.demonstrations=\"$DEMOS\"" \
	--set "gail.scenes.expert_store=\"$(realpath "$DATA/expert-0750am-0805am.csv")\"" \
	--set "gail.evaluation.expert_store=\"$(realpath "$DATA/expert-0805am-0820am.csv")\"" "$@"

# step NAME COMMAND...: runs it unless done, appends its wall time
step() {
	name=$1; shift
	[ -f "$WORK/$name.done" ] && return 0
	echo "schedule: $name" >&2
	start=$(date +%s)
	"$@"
	echo "$name	$(( $(date +%s) - start ))" >> "$TIMES"
	touch "$WORK/$name.done"
}

# the newest checkpoint of a phase's folder, to resume an interrupted phase from
latest() {
	ls "$1"/policy-*.pt 2>/dev/null | sort | tail -n 1
}

# train NAME CONFIG FROM: a phase from FROM's policy, or on from its own last checkpoint
train() {
	name=$1 config=$2 from=$3
	shift 3
	checkpoint=$(latest "$WORK/$name")
	if [ -n "$checkpoint" ]; then
		# iterations count on from the policy trained from (BC's epochs): the phase ends at its first + total - 1
		done_iterations=$(basename "$checkpoint" .pt | sed 's/policy-0*//')
		first=$(sed -n 2p "$WORK/$name/train_log.csv" | cut -d, -f1)
		total=$(sed -n 's/^iterations = //p' "$config" | head -n 1)
		"$SG" train --config "$config" --out "$WORK/$name.more" --overwrite --resume "$checkpoint" --workers "$WORKERS" --quiet \
			"$@" --set "gail.iterations=$(( first + total - 1 - done_iterations ))"
		# the log: the checkpoint's iterations, then the continuation's
		awk -F, -v d="$done_iterations" 'NR == 1 || $1 <= d' "$WORK/$name/train_log.csv" > "$WORK/$name/train_log.tmp"
		tail -n +2 "$WORK/$name.more/train_log.csv" >> "$WORK/$name/train_log.tmp"
		mv "$WORK/$name/train_log.tmp" "$WORK/$name/train_log.csv"
		rm "$WORK/$name.more/train_log.csv"
		for f in "$WORK/$name.more"/*; do mv "$f" "$WORK/$name/"; done
		rmdir "$WORK/$name.more"
	else
		"$SG" train --config "$config" --out "$WORK/$name" --overwrite --resume "$from" --workers "$WORKERS" --quiet "$@"
	fi
}

step bc "$SG" train --config docs/shipped_policy/bc.toml --out "$WORK/bc" --overwrite --quiet --set "data.demonstrations=\"$DEMOS\""
step rail1 train rail1 configs/rail.toml "$WORK/bc/policy.pt" "$@"
step rail2 train rail2 configs/rail_finetune.toml "$WORK/rail1/policy.pt" "$@"
step eval "$SG" eval --models "schedule=$WORK/rail2/policy.pt,shipped=configs/policies/us101_rail.pt,idm-mobil" \
	--store "$DATA/expert-0805am-0820am.csv" --agents 1,10 --out "$WORK/eval" --workers "$WORKERS" --quiet
"$SG" curves "$WORK/rail1/train_log.csv" "$WORK/rail2/train_log.csv" --out "$WORK/learning_curves.svg" \
	--title "The paper's schedule: RAIL phase 1 (1000 iterations) and phase 2 (200)"
echo "schedule: done; wall times in $TIMES, the comparison in $WORK/eval/summary.md, learning curves in $WORK/learning_curves.png" >&2
