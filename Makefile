# sumo-gail: everything a fresh Debian bookworm machine (as root) needs, then the jobs.
#   make demo    the shipped learned driver in SUMO (installs the Debian packages first)
#   make demo-gif   the README's animation of that run (docs/demo.gif)
#   make test    the whole test suite, against the real SUMO
#   make check-golden   the golden digests alone (tests/golden: same seed, same bits on every machine)
#   make bench   coupled agent-steps/s vs SUMO alone on the congested US-101-like scene
#   make bench-peers   the same, then the peer programs of ../shared/peers on the same scene
#   make nets    regenerate the committed networks with netconvert
#   make networks-check   the drivers on 100 generated highways x 3 demands x 2 shares (report in out/networks-check)
#   make ngsim-demo   the NGSIM pipeline on generated NGSIM-format data (45 min of traffic)
#   make levers   issue 14's lever experiments (docs/fidelity/experiments.md)
#   make sweep-example   the README's sweep (docs/sweeps.md): report and figures in docs/sweeps/
#   make results   docs/results.md: every model trained and evaluated (about an hour; SCALE=paper for the paper's schedule)
#   make styles-results   docs/results.md's "Driving styles": the oval's four models trained and evaluated (about 15 min)

# xvfb + xauth: the GUI tests' virtual display; fonts-dejavu-core: render's time stamp
DEBIAN_PACKAGES := sumo sumo-tools libclang-dev libtorch-dev libopenblas0-pthread build-essential pkg-config xvfb xauth fonts-dejavu-core
export SUMO_HOME ?= /usr/share/sumo
CARGO ?= cargo
OUT ?= out

PEERS ?= ../shared/peers
PEERS_RUN ?= /tmp/sumo-gail-peers

.PHONY: deps build demo demo-gif us101-demo-demand test check-golden record-golden bench bench-peers nets networks-check ngsim-demo ngsim-free results styles-results schedule levers sweep-example clean

# Installs only what is missing, so the second run costs nothing.
deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages:$$missing"; \
		apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$missing; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "cargo (Rust >= 1.80) is needed: https://rustup.rs"; exit 1; }

build: deps
	$(CARGO) build --release --workspace

# The shipped driver (the learned RAIL policy, trained on generated US-101 data,
# inside the route, safe-speed and lateral envelopes) drives a third of the cars of 5
# minutes of US-101 traffic; SUMO's drivers the rest and react to them. A car
# that collides is handed back to SUMO.
DRIVER ?= route:safe:lateral:configs/policies/us101_rail_reactive.pt
demo: build
	mkdir -p $(OUT)
	./target/release/sumo-gail run sumo_nets/us101/demo/us101-0805am-0820am.sumocfg --policy $(DRIVER) \
		--control-fraction 0.33 --end-on-collision --seed 42 --fcd-out $(OUT)/us101_fcd.csv --metrics-out $(OUT)/us101_metrics.json
	@echo "trajectories: $(OUT)/us101_fcd.csv   metrics: $(OUT)/us101_metrics.json"

# The README's picture (docs/demo.gif): 30 s of `make demo`'s scene, the road shown level.
demo-gif: demo
	./target/release/sumo-gail render $(OUT)/us101_fcd.csv --net sumo_nets/us101/us101.net.xml --out docs/demo.gif \
		--from 40 --to 70 --fps 5 --centre 300,260 --view-width 260 --size 800x260 --rotate 41

# The demo's demand: the first 5 minutes of the second period (08:05-08:20; the shipped
# policy trained on the first) from the generator, through the NGSIM pipeline, with the
# generator's bottleneck (bottleneck.add.xml, committed) keeping the traffic congested.
us101-demo-demand: build
	./target/release/ngsim_to_sumo generate --out target/demo_gen --duration 1200 --seed 7
	rm -f sumo_nets/us101/demo/*.rou.xml sumo_nets/us101/demo/*.sumocfg
	./target/release/ngsim_to_sumo convert target/demo_gen/trajectories-0805am-0820am.txt --out sumo_nets/us101/demo
	rm sumo_nets/us101/demo/expert-0805am-0820am.csv
	sed -i -e 's|<end value="900"/>|<end value="300"/>|' \
		-e 's|\(<route-files value="[^"]*"/>\)|\1\n        <additional-files value="bottleneck.add.xml"/>|' sumo_nets/us101/demo/us101-0805am-0820am.sumocfg

# nextest runs every test in its own process (libsumo holds one simulation per
# process); plain cargo test works too, the tests serialise themselves.
test: deps
	@if $(CARGO) nextest --version >/dev/null 2>&1; then \
		$(CARGO) nextest run --workspace --no-fail-fast; \
	else \
		$(CARGO) test --workspace --no-fail-fast --lib --bins --tests; \
	fi
	$(CARGO) test --workspace --doc

# The golden digests (tests/golden/cases.toml): the recorded outputs of a few fixed
# commands, the same on every x86-64 machine. record-golden writes them from this machine.
check-golden: deps
	$(CARGO) build --workspace --bins
	$(CARGO) test -p ngsim_to_sumo --test golden

record-golden: deps
	$(CARGO) build --workspace --bins
	GOLDEN_RECORD=1 $(CARGO) test -p ngsim_to_sumo --test golden

bench: build
	./target/release/sumo-gail bench

# The same scene under the peer programs (a Python libsumo env, highway-env), in the
# same run, so that the ratios are measured on one machine state.
bench-peers: build
	rm -rf $(PEERS_RUN) && cp -r $(PEERS) $(PEERS_RUN) && chmod -R u+w $(PEERS_RUN)
	cd $(PEERS_RUN) && ./setup.sh
	./target/release/sumo-gail bench
	cd $(PEERS_RUN) && .venv/bin/python py_libsumo_env.py && .venv/bin/python highway_env_bench.py --ks 1,10,50

# The results page: trains every model on the first generated period, evaluates them on the
# held-out ones (docs/results/make.sh; its knobs are environment variables).
results: build
	@[ -f $(OUT)/us101/demos-0750am-0805am.bin ] || $(MAKE) ngsim-demo
	DATA=$(OUT)/us101 WORK=$(OUT)/results docs/results/make.sh

# The driving-styles experiment: demonstrations on the oval, BC, GAIL, InfoGAIL, Burn-InfoGAIL,
# the VAE driver, and their takeover evaluation (docs/results/styles.sh; TAKEOVERS=1000 per model).
styles-results: build
	OUT=$(OUT) docs/results/styles.sh

# The paper's whole training schedule (BC, RAIL phase 1 and 2, no early stop) and its
# evaluation next to the shipped policy (docs/schedule.sh; 2.5 hours, 1 at 10 critic epochs:
# SCHEDULE_ARGS="--set gail.critic.epochs=10"; resumable).
schedule: build
	@[ -f $(OUT)/us101/demos-0750am-0805am.bin ] || $(MAKE) ngsim-demo
	DATA=$(OUT)/us101 WORK=$(OUT)/schedule docs/schedule.sh $(SCHEDULE_ARGS)

# Issue 14's lever experiments (docs/fidelity/levers.sh: each lever fine-tunes the schedule's
# policy and its trainer state for the same budget and is evaluated in both backgrounds; about
# an hour, plus the schedule's hour when out/schedule has none), then their tables
# (docs/fidelity/table.sh) for docs/fidelity/experiments.md.
levers: build
	@[ -f $(OUT)/us101/demos-0750am-0805am.bin ] || $(MAKE) ngsim-demo
	@[ -f $(OUT)/us101_free/demos-0750am-0805am.bin ] || $(MAKE) ngsim-free
	@[ -f $(OUT)/schedule/rail2/policy.pt ] || $(MAKE) schedule SCHEDULE_ARGS="--set gail.critic.epochs=10 --set gail.trpo.fvp_subsample=0.2"
	DATA=$(OUT)/us101 FREE=$(OUT)/us101_free WORK=$(OUT)/levers BASE=$(OUT)/schedule/rail2/policy.pt docs/fidelity/levers.sh
	docs/fidelity/table.sh $(OUT)/levers

# Free-flow US-101 traffic (45 % of the demand, no queue), through the same pipeline.
ngsim-free: build
	./target/release/ngsim_to_sumo generate --out $(OUT)/ngsim_free_generated --demand 0.45 --seed 11
	./target/release/ngsim_to_sumo convert $(OUT)/ngsim_free_generated/trajectories-*.txt --out $(OUT)/us101_free
	./target/release/ngsim_to_sumo demos $(OUT)/us101_free/expert-0750am-0805am.csv --out $(OUT)/us101_free/demos-0750am-0805am

ngsim-demo: build
	./target/release/ngsim_to_sumo generate --out $(OUT)/ngsim_generated
	./target/release/ngsim_to_sumo convert $(OUT)/ngsim_generated/trajectories-*.txt --out $(OUT)/us101
	./target/release/ngsim_to_sumo demos $(OUT)/us101/expert-0750am-0805am.csv --out $(OUT)/us101/demos-0750am-0805am

nets:
	$(CARGO) run --release -p ngsim_to_sumo -- net --geometry sumo_nets/us101/geometry --out sumo_nets/us101
	cd sumo_nets/us101 && netconvert -c us101.netccfg
	cd sumo_nets/synthetic && netconvert -c synthetic.netccfg
	cd sumo_nets/us101_like && netconvert -c us101_like.netccfg
	cd sumo_nets/highway_cases && for n in merge_end offramp cloverleaf lane_drop; do netconvert -c $$n.netccfg; done
	cd sumo_nets/urban_grid && netgenerate -c urban_grid.netgcfg
	cd sumo_nets/oval && netconvert -c oval.netccfg

# The drivers on generated highways (sumo-gail nets check): 100 networks of the measuring
# seeds (from 1000; the tests use seeds below) x 3 demand levels x 30 % and 100 % control
# x IDM + MOBIL, the shipped driver, the raw policy and the envelopes around IDM and around
# constant velocity, 90 s each; the report by model, demand and network element in
# $(OUT)/networks-check (about 70 min on 2 cores; resumable: run it again after a stop).
networks-check: build
	./target/release/sumo-gail nets check --networks 100 --steps 900 --jobs 2 --out $(OUT)/networks-check

# The README's sweep example (docs/sweeps.md): 72 cells of US-101 with an automated ego car,
# the learned drivers' share and the demand varied; its report and figures in docs/sweeps/
# (about a minute on 2 cores). Resumable: run it again after a stop.
sweep-example: build
	./target/release/sumo-gail sweep configs/sweeps/us101-share-demand.toml --jobs 2 --out $(OUT)/sweeps/us101-share-demand \
		$$([ -f $(OUT)/sweeps/us101-share-demand/results.jsonl ] && echo --resume)
	./target/release/sumo-gail sweep report $(OUT)/sweeps/us101-share-demand/results.jsonl --top 8 --out docs/sweeps/us101-share-demand

clean:
	$(CARGO) clean
	rm -rf $(OUT)
