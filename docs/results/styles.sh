#!/bin/bash
# The driving-styles experiment (the paper's "Disentangling Driving Styles"):
# the oval's demonstrations, BC, GAIL, InfoGAIL, Burn-InfoGAIL and the VAE
# driver trained on them, and their evaluation (`sumo-gail eval --styles`).
# Writes docs/results/styles.md and its figure and puts that section into
# docs/results.md (docs/results/make.sh includes it too). `make styles-results`.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-out}
WORK=$OUT/styles
SG=${SG:-./target/release/sumo-gail}
TAKEOVERS=${TAKEOVERS:-1000}
FIGURES=docs/results/styles
SECTION=docs/results/styles.md
mkdir -p "$WORK" "$FIGURES"
TIMES=$WORK/times.tsv
step() {
	local name=$1 start
	shift
	start=$(date +%s)
	"$@"
	printf '%s\t%s\n' "$name" "$(($(date +%s) - start))" >> "$TIMES"
}
DEMOS=$(realpath -m "$WORK")/styles-train

# --compose: only make the page again from the last run's outputs (after editing its texts)
if [ "${1:-}" != --compose ]; then
	: > "$TIMES"
	step demonstrations $SG styles demos --out "$WORK"
	step train_bc $SG train --config configs/styles/bc.toml --out "$WORK/bc" --overwrite --set "data.demonstrations=$DEMOS" --quiet
	for m in gail info_gail burn_info_gail; do
		step "train_$m" $SG train --config "configs/styles/$m.toml" --out "$WORK/$m" --overwrite --workers 2 --resume "$WORK/bc/policy.pt" --set "data.demonstrations=$DEMOS" --quiet
	done
	step train_vae $SG styles vae --demos "$WORK" --kl-weight 0.02 --out "$WORK/vae/vae.pt"
	step evaluation $SG eval --styles "$WORK" --takeovers "$TAKEOVERS" --workers 2 --out "$WORK/eval" --quiet \
		--models "GAIL=$WORK/gail/policy.pt,InfoGAIL=$WORK/info_gail/policy.pt,Burn-InfoGAIL=$WORK/burn_info_gail/policy.pt,VAE=$WORK/vae/vae.pt"
fi
cp "$WORK/eval/rmse_speed_position.png" "$FIGURES/rmse_speed_position.png"

{
	printf '## Driving styles\n\n'
	cat docs/results/styles_intro.md
	printf '\n![speed and position RMSE after the takeover](results/styles/rmse_speed_position.png)\n'
	cat "$WORK/eval/summary.md"
	printf '\n`make styles-results` (`docs/results/styles.sh`) on %s (%s cores), %s:\n\n| step | wall time [s] |\n|---|---|\n' "$(uname -n)" "$(nproc)" "$(date -u +%Y-%m-%d)"
	awk -F'\t' '{ printf "| %s | %s |\n", $1, $2; total += $2 } END { printf "| **all** | **%d** (%.1f min) |\n", total, total / 60 }' "$TIMES"
	printf '\n'
	cat docs/results/styles_discussion.md
} > "$SECTION.tmp"
mv "$SECTION.tmp" "$SECTION"

# docs/results.md: this section in place of the one there, or at the end
PAGE=docs/results.md
awk -v section="$SECTION" '
	/^## Driving styles/ { while ((getline line < section) > 0) print line; skipping = 1; next }
	skipping && /^## / { skipping = 0 }
	!skipping { print }
' "$PAGE" > "$PAGE.tmp"
grep -q '^## Driving styles' "$PAGE.tmp" || { printf '\n' >> "$PAGE.tmp"; cat "$SECTION" >> "$PAGE.tmp"; }
mv "$PAGE.tmp" "$PAGE"
echo "styles results: $SECTION (and $PAGE)"
