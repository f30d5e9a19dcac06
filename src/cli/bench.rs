//! `sumo-gail bench`: coupled agent-steps per second for several numbers of
//! controlled vehicles, each next to SUMO stepping the same scenario alone,
//! measured in the same run (the ratio is what counts on a noisy machine).
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use sumo_gail::control::{Controller, DriverParams, IdmController, IdmMobilController, IdmParams};
use sumo_gail::env::{EnvConfig, Environment, Selection, StepTimings};
use sumo_gail::features::FEATURE_COUNT;
use sumo_gail::policy::{GaussianPolicy, PolicyController, PolicyNet};
use sumo_gail::sumo::{LaunchOptions, Simulation};
use tch::Tensor;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Dense scenario to measure (default: the congested US-101-like benchmark scene, about 190 vehicles).
    #[arg(long, default_value = "sumo_nets/us101_like/us101_like.sumocfg")]
    pub config: PathBuf,

    /// Numbers of controlled vehicles to measure (comma separated; default 1,10,50,100, or with
    /// --train the training settings' 10,100).
    #[arg(long, value_delimiter = ',')]
    pub ks: Vec<usize>,

    /// Timed 0.1 s steps per measurement.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,

    /// Seconds SUMO runs alone before timing (the scene fills up).
    #[arg(long, default_value_t = 60.0)]
    pub warmup: f64,

    /// Measure each configuration this many times and keep the fastest (the
    /// machine is shared: the minimum is the least disturbed run).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,

    /// Worker threads for feature extraction (1 = one core).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,

    /// Any whole number from 0 to 18446744073709551615.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,

    /// First the training benchmark: a few PS-GAIL iterations at the paper's two batch
    /// settings (10,000 with 10 cars, 40,000 with 100) on the generated US-101 data, split by
    /// part; then the coupled step at the same numbers of cars (unless --ks is given).
    #[arg(long)]
    pub train: bool,

    /// The training benchmark's data (`make ngsim-demo` writes it).
    #[arg(long, default_value = "out/us101")]
    pub train_data: PathBuf,

    /// Iterations per training setting (the first is not averaged: it starts the workers).
    #[arg(long, default_value_t = 4)]
    pub train_iterations: usize,

    /// Rollout workers of the training benchmark.
    #[arg(long, default_value_t = 2)]
    pub train_workers: usize,

    /// A config value for both training settings, as `train --set` takes it
    /// (e.g. gail.trpo.fvp_subsample=0.2); repeatable.
    #[arg(long = "train-set", value_name = "KEY=VALUE")]
    pub train_set: Vec<String>,

    /// The learned policy of the inference rows (its network in plain Rust, and in libtorch).
    #[arg(long, default_value = "configs/policies/us101_rail_reactive.pt")]
    pub policy: PathBuf,
}

pub fn bench(mut args: BenchArgs) -> Result<()> {
    let mut default_ks = vec![1, 10, 50, 100];
    if args.train {
        anyhow::ensure!(args.train_iterations >= 1, "--train-iterations must be at least 1");
        default_ks = super::bench_train::bench_train(&args.train_data, args.train_iterations, args.train_workers, &args.train_set)?;
        say!();
    }
    if args.ks.is_empty() {
        args.ks = default_ks;
    }
    if args.steps == 0 || args.repeat == 0 || args.threads == 0 || args.ks.is_empty() {
        anyhow::bail!("--steps, --repeat and --threads must be at least 1, and --ks must name at least one count");
    }
    if !(args.warmup.is_finite() && args.warmup >= 0.0) {
        anyhow::bail!("--warmup {} is not a number of seconds of 0 or more", args.warmup);
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.max(1)).build()?;
    pool.install(|| bench_in_pool(&args))
}

struct Row {
    k: usize,
    sumo_ms: f64,
    sumo_vehicles: f64,
    coupled_ms: f64,
    agents: f64,
    timings: StepTimings,
    controller: &'static str,
}

/// Which controller a coupled measurement drives with.
#[derive(Clone, Copy, PartialEq)]
enum Driver {
    /// IDM from the 66 features alone: the coupling's own cost.
    Idm,
    IdmMobil,
    /// The learned policy through the plain-Rust network (`run`'s).
    Policy,
    /// The same policy through libtorch (what `run` used before).
    TorchPolicy,
}

impl Driver {
    fn name(self) -> &'static str {
        match self {
            Driver::Idm => "idm",
            Driver::IdmMobil => "idm-mobil",
            Driver::Policy => "policy (plain Rust)",
            Driver::TorchPolicy => "policy (libtorch)",
        }
    }
}

fn bench_in_pool(args: &BenchArgs) -> Result<()> {
    say!(
        "# sumo-gail bench: {} ({} timed steps after {:.0} s warm-up, best of {}, {} thread(s))",
        args.config.display(),
        args.steps,
        args.warmup,
        args.repeat.max(1),
        args.threads
    );
    let mut rows = Vec::new();
    for &k in &args.ks {
        let drivers = [Driver::Idm, Driver::Policy, Driver::TorchPolicy];
        let mut best: Vec<Option<Row>> = drivers.iter().map(|_| None).collect();
        let mut best_alone = (f64::INFINITY, 0.0);
        // Alternate them so that a disturbance hits all alike.
        for _ in 0..args.repeat.max(1) {
            let alone = sumo_alone(args)?;
            if alone.0 < best_alone.0 {
                best_alone = alone;
            }
            for (slot, &driver) in best.iter_mut().zip(&drivers) {
                let (coupled_ms, agents, timings) = coupled(args, k, driver)?;
                if slot.as_ref().map_or(true, |b| coupled_ms < b.coupled_ms) {
                    *slot = Some(Row { k, sumo_ms: best_alone.0, sumo_vehicles: best_alone.1, coupled_ms, agents, timings, controller: driver.name() });
                }
            }
        }
        for row in best.into_iter().flatten() {
            rows.push(Row { sumo_ms: best_alone.0, sumo_vehicles: best_alone.1, ..row });
        }
    }
    // IDM + MOBIL at the largest K: its driving context (neighbouring lanes,
    // route, curves) and its decisions, next to IDM's row and SUMO alone
    if let Some(&k) = args.ks.iter().max() {
        let mut best: Option<Row> = None;
        for _ in 0..args.repeat.max(1) {
            let (coupled_ms, agents, timings) = coupled(args, k, Driver::IdmMobil)?;
            if best.as_ref().map_or(true, |b| coupled_ms < b.coupled_ms) {
                best = Some(Row { k, sumo_ms: 0.0, sumo_vehicles: 0.0, coupled_ms, agents, timings, controller: "idm-mobil" });
            }
        }
        let idm = rows.iter().find(|r| r.k == k).expect("the row of the same K");
        let mut row = best.expect("at least one repetition");
        (row.sumo_ms, row.sumo_vehicles) = (idm.sumo_ms, idm.sumo_vehicles);
        rows.push(row);
    }
    print_rows(&rows);
    inference_table(args)
}

/// The coupled rows and their split, as Markdown tables.
fn print_rows(rows: &[Row]) {
    say!();
    say!("| K | controller | vehicles | SUMO alone ms/step | coupled ms/step | coupled / alone | mean agents | agent-steps/s |");
    say!("|---:|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        say!(
            "| {} | {} | {:.1} | {:.3} | {:.3} | {:.2} | {:.1} | {:.0} |",
            r.k,
            r.controller,
            r.sumo_vehicles,
            r.sumo_ms,
            r.coupled_ms,
            r.coupled_ms / r.sumo_ms,
            r.agents,
            r.agents * 1000.0 / r.coupled_ms
        );
    }
    say!();
    say!("Coupled step split (ms/step): control write, SUMO step, state read, scene, features, bookkeeping, controller");
    say!("| K | controller | control | SUMO step | read | scene | features (+ context) | bookkeeping | controller |");
    say!("|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let t = &r.timings;
        let per = |d: Duration| d.as_secs_f64() * 1000.0 / t.steps.max(1) as f64;
        let env_total = per(t.control) + per(t.sumo_step) + per(t.read) + per(t.scene) + per(t.observe) + per(t.bookkeeping);
        say!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.k,
            r.controller,
            per(t.control),
            per(t.sumo_step),
            per(t.read),
            per(t.scene),
            per(t.observe),
            per(t.bookkeeping),
            (r.coupled_ms - env_total).max(0.0)
        );
    }
}

/// The policy's forward pass alone, plain Rust against libtorch, on the same
/// observations (the bench scene's, K cars at once): microseconds per call.
fn inference_table(args: &BenchArgs) -> Result<()> {
    let policy = GaussianPolicy::load(&args.policy).with_context(|| format!("the inference rows' policy '{}'", args.policy.display()))?;
    let mut net = PolicyNet::of(&policy);
    let observations = scene_observations(args, 100)?;
    say!();
    say!("Policy forward pass ({}, {}): microseconds per call for K cars", args.policy.display(), policy.meta().architecture);
    say!("| K | plain Rust us | libtorch us | libtorch / plain Rust |");
    say!("|---:|---:|---:|---:|");
    for k in [1usize, 10, 100] {
        let obs: Vec<[f32; FEATURE_COUNT]> = observations.iter().cycle().take(k).copied().collect();
        let flat: Vec<f32> = obs.iter().flatten().copied().collect();
        let tensor = Tensor::of_slice(&flat).view([k as i64, FEATURE_COUNT as i64]);
        let calls = (20_000 / k).max(200);
        let (mut rust, mut torch) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..args.repeat.max(1) {
            let t = Instant::now();
            for _ in 0..calls {
                std::hint::black_box(net.means(&obs, &[], &mut []));
            }
            rust = rust.min(t.elapsed().as_secs_f64() * 1e6 / calls as f64);
            let t = Instant::now();
            for _ in 0..calls {
                std::hint::black_box(tch::no_grad(|| unit_means(&policy, &tensor)));
            }
            torch = torch.min(t.elapsed().as_secs_f64() * 1e6 / calls as f64);
        }
        say!("| {k} | {rust:.1} | {torch:.1} | {:.2} |", torch / rust);
    }
    Ok(())
}

/// Up to `n` observations of cars on the bench scene after its warm-up.
fn scene_observations(args: &BenchArgs, n: usize) -> Result<Vec<[f32; FEATURE_COUNT]>> {
    let mut config = EnvConfig::new(&args.config);
    config.seed = args.seed;
    config.selection = Selection::Count(n);
    config.warmup = args.warmup;
    config.quiet_sumo = true;
    let (env, first) = Environment::open(config)?;
    let observations: Vec<[f32; FEATURE_COUNT]> = first.agents.iter().map(|a| a.observation.features.map(|f| f as f32)).collect();
    env.close()?;
    anyhow::ensure!(!observations.is_empty(), "no car on '{}' after the warm-up", args.config.display());
    Ok(observations)
}

/// libtorch's mean actions of a batch, as `run` computed them before the plain-Rust network.
fn unit_means(policy: &GaussianPolicy, obs: &Tensor) -> Vec<f32> {
    Vec::<f32>::from(&policy.step(obs, None).0.flatten(0, -1))
}

/// The policy through libtorch, as a controller (mean actions; feed-forward policies).
struct TorchPolicy(GaussianPolicy);

impl Controller for TorchPolicy {
    fn name(&self) -> &str {
        "policy (libtorch)"
    }

    fn feature_layout(&self) -> sumo_gail::features::FeatureLayout {
        self.0.feature_layout()
    }

    fn act(&mut self, agents: &[&sumo_gail::env::AgentStep]) -> Result<Vec<sumo_gail::dynamics::Action>, sumo_gail::control::ControlError> {
        let flat: Vec<f32> = agents.iter().flat_map(|a| a.observation.features.map(|f| f as f32)).collect();
        let units = tch::no_grad(|| unit_means(&self.0, &Tensor::of_slice(&flat).view([agents.len() as i64, FEATURE_COUNT as i64])));
        Ok(units.chunks_exact(2).map(|u| self.0.from_unit([u[0] as f64, u[1] as f64])).collect())
    }
}

/// SUMO's own step of the scenario with nothing controlled: ms per step and mean vehicles.
fn sumo_alone(args: &BenchArgs) -> Result<(f64, f64)> {
    let mut sim = Simulation::open(&LaunchOptions::new(&args.config).seed(args.seed).quiet(true))
        .with_context(|| format!("opening '{}'", args.config.display()))?;
    let dt = sim.step_length()?;
    for _ in 0..(args.warmup / dt).round() as usize {
        sim.step()?;
    }
    let per_policy_step = (0.1 / dt).round().max(1.0) as usize;
    let mut records = Vec::new();
    let mut vehicles = 0usize;
    let mut elapsed = Duration::ZERO;
    for _ in 0..args.steps {
        let t = Instant::now();
        for _ in 0..per_policy_step {
            sim.step()?;
        }
        elapsed += t.elapsed();
        sim.read_vehicles(&mut records)?;
        vehicles += records.len();
    }
    sim.close().map_err(|(_, e)| e)?;
    Ok((elapsed.as_secs_f64() * 1000.0 / args.steps as f64, vehicles as f64 / args.steps as f64))
}

/// The whole coupled step with K vehicles under `driver` (topped up as they leave).
fn coupled(args: &BenchArgs, k: usize, driver: Driver) -> Result<(f64, f64, StepTimings)> {
    let mut config = EnvConfig::new(&args.config);
    config.seed = args.seed;
    config.selection = Selection::Count(k);
    config.takeover_departing = true;
    config.warmup = args.warmup;
    config.quiet_sumo = true;
    let load = || GaussianPolicy::load(&args.policy).with_context(|| format!("the policy '{}'", args.policy.display()));
    let mut controller: Box<dyn Controller> = match driver {
        Driver::IdmMobil => Box::new(IdmMobilController::new(DriverParams::default().idm, DriverParams::default().mobil)),
        Driver::Idm => Box::new(PlainIdm(IdmController::new(IdmParams::default()))),
        Driver::Policy => Box::new(PolicyController::new(load()?, false, "policy".into())),
        Driver::TorchPolicy => Box::new(TorchPolicy(load()?)),
    };
    config.driving_context = controller.wants_context();
    config.feature_layout = controller.feature_layout();
    let (mut env, first) = Environment::open(config)?;
    let mut last = first;
    env.take_timings();
    let mut agent_steps = 0usize;
    let started = Instant::now();
    for _ in 0..args.steps {
        let acting: Vec<_> = last.agents.iter().filter(|a| !a.done).collect();
        agent_steps += acting.len();
        let actions = controller.act(&acting)?;
        last = env.step(&actions)?;
    }
    let elapsed = started.elapsed();
    let timings = env.take_timings();
    Ok((elapsed.as_secs_f64() * 1000.0 / args.steps as f64, agent_steps as f64 / args.steps as f64, timings))
}

/// IDM from the features alone (no driving context), as the coupling's
/// benchmarks have always measured it.
struct PlainIdm(IdmController);

impl Controller for PlainIdm {
    fn name(&self) -> &str {
        "idm (features only)"
    }

    fn act(&mut self, agents: &[&sumo_gail::env::AgentStep]) -> Result<Vec<sumo_gail::dynamics::Action>, sumo_gail::control::ControlError> {
        Ok(agents.iter().map(|a| self.0.action(a)).collect())
    }
}
