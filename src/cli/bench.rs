//! `sumo-gail bench`: coupled agent-steps per second for several numbers of
//! controlled vehicles, each next to SUMO stepping the same scenario alone,
//! measured in the same run (the ratio is what counts on a noisy machine).
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use sumo_gail::control::{Controller, DriverParams, IdmController, IdmMobilController, IdmParams};
use sumo_gail::env::{EnvConfig, Environment, Selection, StepTimings};
use sumo_gail::sumo::{LaunchOptions, Simulation};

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
}

pub fn bench(mut args: BenchArgs) -> Result<()> {
    let mut default_ks = vec![1, 10, 50, 100];
    if args.train {
        anyhow::ensure!(args.train_iterations >= 1, "--train-iterations must be at least 1");
        default_ks = super::bench_train::bench_train(&args.train_data, args.train_iterations, args.train_workers, &args.train_set)?;
        println!();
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

fn bench_in_pool(args: &BenchArgs) -> Result<()> {
    println!(
        "# sumo-gail bench: {} ({} timed steps after {:.0} s warm-up, best of {}, {} thread(s))",
        args.config.display(),
        args.steps,
        args.warmup,
        args.repeat.max(1),
        args.threads
    );
    let mut rows = Vec::new();
    for &k in &args.ks {
        let mut best: Option<Row> = None;
        let mut best_alone = (f64::INFINITY, 0.0);
        // Alternate the two so that a disturbance hits both alike.
        for _ in 0..args.repeat.max(1) {
            let alone = sumo_alone(args)?;
            if alone.0 < best_alone.0 {
                best_alone = alone;
            }
            let (coupled_ms, agents, timings) = coupled(args, k, false)?;
            if best.as_ref().map_or(true, |b| coupled_ms < b.coupled_ms) {
                best = Some(Row { k, sumo_ms: 0.0, sumo_vehicles: 0.0, coupled_ms, agents, timings, controller: "idm" });
            }
        }
        let mut row = best.expect("at least one repetition");
        (row.sumo_ms, row.sumo_vehicles) = best_alone;
        rows.push(row);
    }
    // IDM + MOBIL at the largest K: its driving context (neighbouring lanes,
    // route, curves) and its decisions, next to IDM's row and SUMO alone
    if let Some(&k) = args.ks.iter().max() {
        let mut best: Option<Row> = None;
        for _ in 0..args.repeat.max(1) {
            let (coupled_ms, agents, timings) = coupled(args, k, true)?;
            if best.as_ref().map_or(true, |b| coupled_ms < b.coupled_ms) {
                best = Some(Row { k, sumo_ms: 0.0, sumo_vehicles: 0.0, coupled_ms, agents, timings, controller: "idm-mobil" });
            }
        }
        let idm = rows.iter().find(|r| r.k == k).expect("the row of the same K");
        let mut row = best.expect("at least one repetition");
        (row.sumo_ms, row.sumo_vehicles) = (idm.sumo_ms, idm.sumo_vehicles);
        rows.push(row);
    }
    println!();
    println!("| K | controller | vehicles | SUMO alone ms/step | coupled ms/step | coupled / alone | mean agents | agent-steps/s |");
    println!("|---:|---|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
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
    println!();
    println!("Coupled step split (ms/step): control write, SUMO step, state read, scene, features, bookkeeping, controller");
    println!("| K | controller | control | SUMO step | read | scene | features (+ context) | bookkeeping | controller |");
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        let t = &r.timings;
        let per = |d: Duration| d.as_secs_f64() * 1000.0 / t.steps.max(1) as f64;
        let env_total = per(t.control) + per(t.sumo_step) + per(t.read) + per(t.scene) + per(t.observe) + per(t.bookkeeping);
        println!(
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
    Ok(())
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

/// The whole coupled step with K vehicles under IDM, or IDM + MOBIL (topped up as they leave).
fn coupled(args: &BenchArgs, k: usize, mobil: bool) -> Result<(f64, f64, StepTimings)> {
    let mut config = EnvConfig::new(&args.config);
    config.seed = args.seed;
    config.selection = Selection::Count(k);
    config.takeover_departing = true;
    config.warmup = args.warmup;
    config.quiet_sumo = true;
    let mut controller: Box<dyn Controller> = if mobil {
        Box::new(IdmMobilController::new(DriverParams::default().idm, DriverParams::default().mobil))
    } else {
        // the coupling's own cost: IDM on the 66 features alone
        Box::new(PlainIdm(IdmController::new(IdmParams::default())))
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
