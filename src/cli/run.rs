//! `sumo-gail run`: closed loop on a SUMO config.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::control::{self, Controller};
use sumo_gail::env::{EnvConfig, Environment, RunMetrics, Selection, StepResult};
use sumo_gail::policy::{GaussianPolicy, PolicyController, TorchScriptController};

use super::fcd::FcdWriter;

#[derive(Args, Debug)]
#[command(after_help = "Without a --control-* flag every vehicle is controlled. \
Vehicles that enter later are taken over too (a --control-count is topped up) unless --initial-only is given.")]
pub struct RunArgs {
    /// The SUMO scenario (.sumocfg). Its step length must be 0.1 s or 0.1 s divided by a whole number.
    pub config: PathBuf,

    /// What drives the chosen vehicles: a policy file (`sumo-gail train` writes them) or `idm`
    /// (IDM speed + lane centering, no lane changes).
    #[arg(long, default_value = "idm")]
    pub policy: String,

    /// Sample actions from the policy's Gaussian instead of acting with its mean (seeded by --seed).
    #[arg(long)]
    pub stochastic: bool,

    /// Number of 0.1 s policy steps to run (default: until the config's end time or the last vehicle leaves).
    #[arg(long)]
    pub steps: Option<usize>,

    /// Seed for SUMO and for choosing vehicles; the same seed gives the same run, bit for bit.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,

    /// Control this many vehicles, chosen at random among those on the road.
    #[arg(long, group = "selection")]
    pub control_count: Option<usize>,

    /// Control each vehicle with this probability (0..1).
    #[arg(long, group = "selection")]
    pub control_fraction: Option<f64>,

    /// Control exactly these vehicle ids (comma separated).
    #[arg(long, group = "selection", value_delimiter = ',')]
    pub control_ids: Option<Vec<String>>,

    /// Control every vehicle of this SUMO vType id.
    #[arg(long, group = "selection")]
    pub control_type: Option<String>,

    /// Only take over vehicles present when control starts, none that enter later.
    #[arg(long)]
    pub initial_only: bool,

    /// Seconds SUMO runs on its own before control starts.
    #[arg(long, default_value_t = 0.0)]
    pub warmup: f64,

    /// Give a vehicle back to SUMO when it collides.
    #[arg(long)]
    pub end_on_collision: bool,

    /// Give a vehicle back to SUMO when it goes off road.
    #[arg(long)]
    pub end_on_off_road: bool,

    /// Write every vehicle's trajectory as CSV with SUMO's FCD columns (`;`-separated, as xml2csv writes them).
    #[arg(long)]
    pub fcd_out: Option<PathBuf>,

    /// Write the run's metrics as JSON (controlled_vehicles, collisions, off_road, hard_brakes, mean_speed, rates, ...).
    #[arg(long)]
    pub metrics_out: Option<PathBuf>,

    /// Extra option passed to SUMO as is (repeatable), e.g. --sumo-arg=--time-to-teleport --sumo-arg=-1.
    #[arg(long = "sumo-arg", allow_hyphen_values = true)]
    pub sumo_args: Vec<String>,

    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl RunArgs {
    fn selection(&self) -> Result<Selection> {
        Ok(if let Some(n) = self.control_count {
            Selection::Count(n)
        } else if let Some(f) = self.control_fraction {
            if !(0.0..=1.0).contains(&f) {
                bail!("--control-fraction {f} is not within [0, 1]");
            }
            Selection::Fraction(f)
        } else if let Some(ids) = &self.control_ids {
            Selection::Ids(ids.clone())
        } else if let Some(t) = &self.control_type {
            Selection::VehicleType(t.clone())
        } else {
            Selection::All
        })
    }
}

pub fn run(args: RunArgs) -> Result<()> {
    let mut controller = controller(&args)?;
    let mut config = EnvConfig::new(&args.config);
    config.seed = args.seed;
    config.selection = args.selection()?;
    config.takeover_departing = !args.initial_only;
    config.warmup = args.warmup;
    config.end_on_collision = args.end_on_collision;
    config.end_on_off_road = args.end_on_off_road;
    config.sumo_args = args.sumo_args.clone();

    let started = Instant::now();
    let (mut env, first) = Environment::open(config).with_context(|| format!("starting '{}'", args.config.display()))?;
    controller.reset(args.seed);
    let mut fcd = args.fcd_out.as_deref().map(FcdWriter::create).transpose()?;
    let mut metrics = RunMetrics::default();
    metrics.record(&first);
    if let Some(f) = fcd.as_mut() {
        f.write_scene(&mut env)?;
    }

    let total = match args.steps {
        Some(n) => Some(n as u64),
        None => env.end_time()?.map(|end| ((end - env.time()) / 0.1).round().max(0.0) as u64),
    };
    let bar = progress_bar(total, args.quiet);
    let mut last = first;
    let mut step = 0usize;
    loop {
        if args.steps.is_some_and(|n| step >= n) || (args.steps.is_none() && env.is_finished()?) {
            break;
        }
        let acting: Vec<_> = last.agents.iter().filter(|a| !a.done).collect();
        let actions = controller.act(&acting).context("controller")?;
        last = env.step(&actions).with_context(|| format!("step {} (t = {:.1} s)", step + 1, env.time()))?;
        metrics.record(&last);
        if let Some(f) = fcd.as_mut() {
            f.write_scene(&mut env)?;
        }
        step += 1;
        bar.inc(1);
        if step % 50 == 0 {
            bar.set_message(format!("{} controlled, {} collisions", env.agents().len(), metrics.collisions));
        }
    }
    bar.finish_and_clear();
    if let Some(f) = fcd {
        f.finish()?;
    }
    let unmatched = env.unmatched_ids();
    if !unmatched.is_empty() {
        eprintln!("warning: these --control-ids never appeared in the network: {}", unmatched.join(", "));
    }
    if let Some(path) = &args.metrics_out {
        let mut json = serde_json::to_value(&metrics)?;
        json["config"] = serde_json::Value::String(args.config.display().to_string());
        json["policy"] = serde_json::Value::String(controller.name().to_string());
        json["seed"] = serde_json::Value::from(args.seed);
        json["unmatched_ids"] = serde_json::Value::from(unmatched);
        std::fs::write(path, serde_json::to_string_pretty(&json)? + "\n")
            .with_context(|| format!("writing metrics to '{}'", path.display()))?;
    }
    print_summary(&metrics, &last, started.elapsed().as_secs_f64(), controller.as_ref());
    Ok(())
}

/// `--policy`: a policy file if there is one at that path, else a built-in controller.
fn controller(args: &RunArgs) -> Result<Box<dyn Controller>> {
    let path = std::path::Path::new(&args.policy);
    if path.is_file() || args.policy.ends_with(".pt") {
        // A sumo-gail policy file, or else a TorchScript module (see src/policy/torchscript.rs).
        return match GaussianPolicy::load(path) {
            Ok(policy) => Ok(Box::new(PolicyController::new(policy, args.stochastic, args.policy.clone()))),
            Err(own) => match TorchScriptController::load(path) {
                Ok(module) => Ok(Box::new(module)),
                Err(ts) => Err(anyhow::anyhow!("loading --policy: {own}; as TorchScript: {ts}")),
            },
        };
    }
    control::builtin(&args.policy).context("choosing the controller (--policy)")
}

fn progress_bar(total: Option<u64>, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    match total {
        Some(n) => {
            let bar = ProgressBar::new(n);
            bar.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
                    .expect("valid template"),
            );
            bar
        }
        None => ProgressBar::new_spinner(),
    }
}

fn print_summary(m: &RunMetrics, last: &StepResult, wall: f64, controller: &dyn Controller) {
    println!("sumo-gail run: {} steps ({:.1} s simulated, until t = {:.1} s) in {:.2} s wall", m.steps, m.simulated_seconds, last.time, wall);
    println!("  controller            {}", controller.name());
    println!("  vehicles controlled   {}", m.controlled_vehicles);
    println!("  agent steps           {}", m.agent_steps);
    println!("  collisions            {} ({:.4} of agent steps)", m.collisions, m.collision_rate);
    println!("  off-road              {} ({:.4} of agent steps)", m.off_road, m.off_road_rate);
    println!("  hard brakes           {} ({:.4} of agent steps)", m.hard_brakes, m.hard_brake_rate);
    println!("  left the network      {}", m.left_network);
    println!("  mean speed            {:.2} m/s", m.mean_speed);
}
