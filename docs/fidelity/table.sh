#!/bin/sh
# The experiment log's tables from the levers' evaluations (docs/fidelity/levers.sh; or
# docs/fidelity/final.sh's, a folder per traffic):
# per background and car count, each model's collision / step, cars collided, off-road /
# step, hard brake / step (each with its 95 % interval over scenes), the share of collision
# steps struck from behind, position RMSE at 20 s and the realism composite, read from WORK/<lever>/eval_<background>/eval.csv.
#   docs/fidelity/table.sh [WORK]
set -eu
WORK=${1:-out/levers}
# a levers folder (its baselines give the log row once) or another (the log row of each folder)
levers=0
[ -d "$WORK/baselines" ] && levers=1
# the folders of evaluations: the baselines first
folders() {
	[ "$levers" = 1 ] && echo "$WORK/baselines"
	for d in "$WORK"/*/; do
		d=${d%/}
		[ "$d" = "$WORK/baselines" ] || echo "$d"
	done
}
for background in replay reactive; do
	for agents in 10 100; do
		echo
		echo "**$background background, $agents cars**"
		echo
		echo "| model | collision / step | cars collided | struck from behind | off-road / step | hard brake / step | position RMSE 20 s [m] | realism |"
		echo "|---|---|---|---|---|---|---|---|"
		for d in $(folders); do
			f="$d/eval_$background/eval.csv"
			[ -f "$f" ] || continue
			lever=$(basename "$(dirname "$(dirname "$f")")")
			awk -F, -v agents="$agents" -v lever="$lever" -v levers="$levers" '
				function rate(v) { return v == 0 ? "0" : (v < 0.001 ? sprintf("%.1e", v) : sprintf("%.4f", v)) }
				function ci(v, lo, hi) { return hi == 0 ? rate(v) : rate(v) " (" rate(lo) "-" rate(hi) ")" }
				$1 == agents {
					m = $2
					if (!(m in seen)) { seen[m] = 1; order[++n] = m }
					if ($3 == "collision_rate") col[m] = ci($5, $6, $7)
					if ($3 == "collided_share") share[m] = ($7 == 0 ? "0.0 %" : sprintf("%.1f %% (%.1f-%.1f)", 100 * $5, 100 * $6, 100 * $7))
					if ($3 == "off_road_rate") off[m] = ci($5, $6, $7)
					if ($3 == "hard_brake_rate") brake[m] = ci($5, $6, $7)
					if ($3 == "position_rmse" && $4 == "20.0") rmse[m] = sprintf("%.2f (%.2f-%.2f)", $5, $6, $7)
					if ($3 == "realism_composite") real[m] = sprintf("%.3f", $5)
					if ($3 == "struck_from_behind_share") struck[m] = sprintf("%.0f %%", 100 * $5)
				}
				END {
					for (i = 1; i <= n; i++) {
						m = order[i]
						# in a levers folder the log row once, from the baselines
						if (m == "log" && levers && lever != "baselines") continue
						# a row is its model; a folder of several models names itself too
						label = levers && (lever == m || lever == "baselines") ? m : lever ": " m
						printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", label, col[m], share[m], struck[m], off[m], brake[m], rmse[m], real[m]
					}
				}' "$f"
		done
	done
done
