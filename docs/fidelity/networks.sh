#!/bin/sh
# The fidelity targets on the test networks of the any-SUMO-highway issue (ramps, a
# cloverleaf loop, a lane drop) and the US-101 demo scene: each model drives a third of
# the cars (`sumo-gail run --control-fraction 0.33`), SUMO's drivers the rest, over SEEDS
# seeds; per network and model, the rates summed over the seeds' runs (a Markdown table).
#   docs/fidelity/networks.sh name=policy.pt [name=policy.pt | idm-mobil ...]
set -eu
BIN=${BIN:-target/release}
SEEDS=${SEEDS:-1 2 3}
WORK=${WORK:-out/networks}
mkdir -p "$WORK"
echo "| network | model | controlled cars | collision / step | cars collided | off-road / step | hard brake / step |"
echo "|---|---|---|---|---|---|---|"
for net in highway_cases/merge_end highway_cases/offramp highway_cases/cloverleaf highway_cases/lane_drop us101/demo/us101-0805am-0820am; do
	for model in "$@"; do
		case $model in *=*) name=${model%%=*} policy=${model#*=} ;; *) name=$model policy=$model ;; esac
		for seed in $SEEDS; do
			out="$WORK/$(basename "$net")-$name-$seed.json"
			[ -f "$out" ] || "$BIN/sumo-gail" run "sumo_nets/$net.sumocfg" --policy "$policy" --control-fraction 0.33 \
				--seed "$seed" --metrics-out "$out" --quiet > /dev/null
		done
		# sums over the seeds: steps, events, cars
		cat "$WORK/$(basename "$net")-$name"-*.json | tr -d ' \n' | sed 's/}{/}\n{/g; s/$/\n/' | awk -v net="$(basename "$net")" -v name="$name" '
			function field(k,   r) { if (match($0, "\"" k "\":[0-9.e+-]+")) { r = substr($0, RSTART, RLENGTH); sub(/.*:/, "", r); return r + 0 } return 0 }
			function rate(v) { return v == 0 ? "0" : (v < 0.001 ? sprintf("%.1e", v) : sprintf("%.4f", v)) }
			NF { steps += field("agent_steps"); col += field("collision_steps"); off += field("off_road_steps"); brake += field("hard_brake_steps"); cars += field("controlled_vehicles"); hit += field("colliding_vehicles") }
			END { printf "| %s | %s | %d | %s | %.1f %% | %s | %s |\n", net, name, cars, rate(col / steps), 100 * hit / cars, rate(off / steps), rate(brake / steps) }'
	done
done
