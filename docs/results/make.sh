#!/bin/sh
# docs/results.md from scratch (`make results`): every model of the paper's
# comparisons trained by `sumo-gail train` on the first generated US-101 period
# (07:50-08:05), then evaluated by `sumo-gail eval` on the held-out periods
# (08:05-08:20, 08:20-08:35) in the replay and the reactive background.
#
# The schedule is the session scale by default (about 80 minutes on 2 cores);
# SCALE=paper runs the paper's (1000 adversarial iterations, the reference's
# critic schedule; a day here). Every knob below can be set from the environment.
# A step that finished (WORK/<step>.done) is not run again: an interrupted
# `make results` continues where it stopped (remove WORK to start afresh).
set -eu

BIN=${BIN:-target/release}
DATA=${DATA:-out/us101}
WORK=${WORK:-out/results}
WORKERS=${WORKERS:-2}
SCALE=${SCALE:-session}
if [ "$SCALE" = paper ]; then
	BC_EPOCHS=${BC_EPOCHS:-20}; BC_GRU_EPOCHS=${BC_GRU_EPOCHS:-20}
	GAIL_ITERATIONS=${GAIL_ITERATIONS:-1000}; GAIL_BATCH=${GAIL_BATCH:-10000}
	PSGAIL_ITERATIONS=${PSGAIL_ITERATIONS:-1000}; CRITIC_EPOCHS=${CRITIC_EPOCHS:-40}
	SCENES=${SCENES:-100}; ROLLOUTS=${ROLLOUTS:-5}; SCALING_SCENES=${SCALING_SCENES:-20}
else
	BC_EPOCHS=${BC_EPOCHS:-20}; BC_GRU_EPOCHS=${BC_GRU_EPOCHS:-5}
	GAIL_ITERATIONS=${GAIL_ITERATIONS:-20}; GAIL_BATCH=${GAIL_BATCH:-5000}
	PSGAIL_ITERATIONS=${PSGAIL_ITERATIONS:-60}; CRITIC_EPOCHS=${CRITIC_EPOCHS:-30}
	SCENES=${SCENES:-20}; ROLLOUTS=${ROLLOUTS:-3}; SCALING_SCENES=${SCALING_SCENES:-5}
fi
# the agent curriculum (10 -> 50 cars, +10 five times over the run) keeps its shape at any length
CURRICULUM_EVERY=$(( (PSGAIL_ITERATIONS + 4) / 5 ))
AGENTS=${AGENTS:-1,10,25,50,100}
PAGE=${PAGE:-docs/results.md}
FIGURES=${FIGURES:-docs/results}

for f in "$DATA/demos-0750am-0805am.bin" "$DATA/expert-0805am-0820am.csv" "$DATA/expert-0820am-0835am.csv"; do
	[ -f "$f" ] || { echo "results: $f is missing (make ngsim-demo makes it)" >&2; exit 1; }
done
mkdir -p "$WORK" "$FIGURES"
TIMES="$WORK/times.tsv"
touch "$TIMES"

# step NAME COMMAND...: runs it, notes its wall time, and keeps its terminal summary
step() {
	name=$1; shift
	if [ -f "$WORK/$name.done" ]; then echo "== $name: done before"; return; fi
	echo "== $name: $*"
	start=$(date +%s.%N)
	if ! "$@" > "$WORK/$name.log" 2>&1; then
		tail -n 30 "$WORK/$name.log" >&2; echo "results: step $name failed (log: $WORK/$name.log)" >&2; exit 1
	fi
	grep -v '^[[:space:]]*$' "$WORK/$name.log" | tail -n 20
	end=$(date +%s.%N)
	# a step run again (its .done removed) replaces its earlier time
	awk -F'\t' -v n="$name" '$1 != n' "$TIMES" > "$TIMES.tmp" && mv "$TIMES.tmp" "$TIMES"
	awk -v n="$name" -v a="$start" -v b="$end" 'BEGIN { printf "%s\t%.0f\n", n, b - a }' >> "$TIMES"
	touch "$WORK/$name.done"
}

train() {
	name=$1; shift
	[ -f "$WORK/train_$name.done" ] || rm -rf "${WORK:?}/$name"
	step "train_$name" "$BIN/sumo-gail" train --out "$WORK/$name" --quiet "$@"
}

SG=$BIN/sumo-gail
demos=$(realpath "$DATA/demos-0750am-0805am")
store=$(realpath "$DATA/expert-0750am-0805am.csv")
held_out=$(realpath "$DATA/expert-0805am-0820am.csv")
data="--set data.demonstrations=\"$demos\""
scenes="--set gail.scenes.expert_store=\"$store\" --set gail.evaluation.expert_store=\"$held_out\" --set gail.critic.epochs=$CRITIC_EPOCHS"

train static_gaussian --config configs/static_gaussian.toml $data
train mixture_regression --config configs/mixture_regression.toml $data
train bc_mlp --config configs/bc.toml $data --set bc.epochs=$BC_EPOCHS
train bc_gru --config configs/bc_gru.toml $data --set bc.epochs=$BC_GRU_EPOCHS
# the adversarial models start from their BC policy (as the shipped policy did)
train gail_mlp --config configs/gail.toml $data $scenes --resume "$WORK/bc_mlp/policy.pt" --workers "$WORKERS" \
	--set gail.iterations=$GAIL_ITERATIONS --set gail.batch=$GAIL_BATCH
train gail_gru --config configs/gail.toml $data $scenes --resume "$WORK/bc_gru/policy.pt" --workers "$WORKERS" \
	--set gail.iterations=$GAIL_ITERATIONS --set gail.batch=$GAIL_BATCH --set policy.architecture=gru --set 'policy.hidden=[]' --set policy.gru_units=64
for method in psgail rail; do
	train $method --config configs/$method.toml $data $scenes --resume "$WORK/bc_mlp/policy.pt" --workers "$WORKERS" \
		--set gail.iterations=$PSGAIL_ITERATIONS --set gail.curriculum_every=$CURRICULUM_EVERY
done

single="constant-velocity,idm-mobil,sumo,static-gaussian=$WORK/static_gaussian/static_gaussian.json"
single="$single,mixture-regression=$WORK/mixture_regression/mixture_regression.json"
single="$single,bc-mlp=$WORK/bc_mlp/policy.pt,bc-gru=$WORK/bc_gru/policy.pt,gail-mlp=$WORK/gail_mlp/policy.pt"
single="$single,gail-gru=$WORK/gail_gru/policy.pt,ps-gail=$WORK/psgail/policy.pt,rail=$WORK/rail/policy.pt"
# the shipped driver (README, "The shipped policy"): not trained here
SHIPPED=${SHIPPED:-route:safe:lateral:configs/policies/us101_rail_reactive.pt}
single="$single,shipped=$SHIPPED"
multi="idm-mobil,bc-mlp=$WORK/bc_mlp/policy.pt,gail-mlp=$WORK/gail_mlp/policy.pt,ps-gail=$WORK/psgail/policy.pt,rail=$WORK/rail/policy.pt,shipped=$SHIPPED"

evaluate() {
	name=$1; shift
	[ -f "$WORK/eval_$name.done" ] || rm -rf "${WORK:?}/$name"
	step "eval_$name" "$SG" eval --out "$WORK/$name" --workers "$WORKERS" --quiet --seed 1 "$@"
}
for period in 0805am-0820am 0820am-0835am; do
	for background in replay reactive; do
		evaluate "single_${period}_$background" --models "$single" --store "$DATA/expert-$period.csv" \
			--background $background --scenes "$SCENES" --rollouts "$ROLLOUTS"
	done
done
for background in replay reactive; do
	evaluate "multi_$background" --models "$multi" --store "$DATA/expert-0805am-0820am.csv" --background $background \
		--agents "$AGENTS" --scenes "$SCALING_SCENES" --rollouts 1
done

# the page: the committed introduction and discussion around the tables of this run
# the figures people look at (PNG; the SVGs and the rest stay in WORK): per single-agent run the
# position RMSE, the emergent bars and the distributions; per multi-agent run the scaling curve
figure() { mkdir -p "$FIGURES/$1"; cp "$WORK/$1/$2.png" "$FIGURES/$1/$(echo "$2" | tr / _).png"; }
for run in single_0805am-0820am_replay single_0805am-0820am_reactive; do
	for f in rmse_position emergent distributions; do figure $run $f; done
done
for run in multi_replay multi_reactive; do
	figure $run scaling; figure $run agents_100/emergent
done
{
	cat docs/results/intro.md
	printf '\n## How this page was made\n\n`make results` (`docs/results/make.sh`), scale `%s`, on %s (%s cores), %s.\n\n' \
		"$SCALE" "$(uname -n)" "$(nproc)" "$(date -u +%Y-%m-%d)"
	printf '| step | wall time [s] |\n|---|---|\n'
	awk -F'\t' '{ printf "| %s | %s |\n", $1, $2; total += $2 } END { printf "| **all** | **%d** (%.1f min) |\n", total, total / 60 }' "$TIMES"
	printf '\nTraining schedule: BC %s epochs (GRU %s), GAIL %s iterations of %s agent-steps from BC, PS-GAIL and RAIL %s iterations of 10,000 agent-steps (curriculum 10 -> 50 cars, +10 every %s) from BC MLP; the critic %s epochs per iteration (each a batch of samples drawn from the batch and its replay memory).\n' \
		"$BC_EPOCHS" "$BC_GRU_EPOCHS" "$GAIL_ITERATIONS" "$GAIL_BATCH" "$PSGAIL_ITERATIONS" "$CURRICULUM_EVERY" "$CRITIC_EPOCHS"
	for run in single_0805am-0820am_replay single_0805am-0820am_reactive single_0820am-0835am_replay single_0820am-0835am_reactive; do
		printf '\n## Single agent: %s\n\n' "$run"
		if [ -f "$FIGURES/$run/rmse_position.png" ]; then
			printf '![position RMSE](results/%s/rmse_position.png)\n\nAlso: [emergent metrics](results/%s/emergent.png), [distributions](results/%s/distributions.png).\n\n' "$run" "$run" "$run"
		fi
		sed 1,2d "$WORK/$run/summary.md"
	done
	for run in multi_replay multi_reactive; do
		printf '\n## Multi-agent: %s\n\n![scaling](results/%s/scaling.png)\n\nAlso: [emergent metrics at 100 cars](results/%s/agents_100_emergent.png).\n\n' "$run" "$run" "$run"
		sed 1,2d "$WORK/$run/summary.md"
	done
	cat docs/results/discussion.md
	# the driving-styles section, when `make styles-results` has made it
	if [ -f docs/results/styles.md ]; then printf '\n'; cat docs/results/styles.md; fi
} > "$PAGE.tmp"
mv "$PAGE.tmp" "$PAGE"
echo "results: $PAGE"
