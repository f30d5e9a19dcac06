//! `sumo-gail eval`: models against the log and against each other, on the
//! same scenes of an expert-trajectory store.
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::evaluation::{self, EvalConfig, Model, ModelReport, SceneResults, LOG_MODEL, SUMO_MODEL};
use sumo_gail::output::AtomicFile;
use sumo_gail::policy::{load_controller, ControllerOptions};
use sumo_gail::control::Controller;
use sumo_gail::scenario::{Background, ExpertLog, ScenarioConfig, Window};

#[derive(Args, Debug)]
#[command(after_help = "Models: built-in names (idm-mobil, idm, constant-velocity), policy files, TorchScript modules, fitted \
baselines (static_gaussian.json), `sumo` (the chosen cars left to SUMO's own car-following and lane-change models), \
and `log` (the store's own expert actions replayed: the data's reference row, always run first: the realism scores \
compare every model's distributions with its). Every model drives the same scenes \
(windows of the store, drawn by --seed); rollout r of scene s is seeded from --seed, s and r alone.\n\n\
Writes OUT/eval.json (the config and every metric), OUT/eval.csv (one row per model, metric and horizon, with its \
95 % bootstrap interval over scenes), and the figures OUT/rmse_position.svg, rmse_speed.svg, rmse_lane_offset.svg \
(every model against horizon, with its band), OUT/emergent.svg and OUT/distributions.svg (every model's \
distribution of each realism quantity over the log's).")]
pub struct EvalArgs {
    /// The models, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub models: Vec<String>,
    /// The expert-trajectory store of a period (`ngsim_to_sumo convert` writes expert-*.csv).
    #[arg(long)]
    pub store: PathBuf,
    /// The network's SUMO config (the network alone, e.g. sumo_nets/us101/us101.sumocfg).
    #[arg(long, default_value = "sumo_nets/us101/us101.sumocfg")]
    pub network: PathBuf,
    /// The vehicles around the controlled ones: `replay` (the log) or `reactive` (SUMO's drivers).
    #[arg(long, value_enum, default_value_t = BackgroundChoice::Replay)]
    pub background: BackgroundChoice,
    /// Controlled cars per scene; several (comma separated) evaluate each and draw the scaling curve.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub agents: Vec<usize>,
    #[arg(long, default_value_t = 20)]
    pub scenes: usize,
    #[arg(long, default_value_t = 3)]
    pub rollouts: usize,
    /// Seconds of control after the takeover.
    #[arg(long, default_value_t = 20.0)]
    pub horizon: f64,
    /// Seconds of log replayed before the takeover.
    #[arg(long, default_value_t = 5.0)]
    pub prime: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bootstrap resamples for the intervals.
    #[arg(long, default_value_t = 1000)]
    pub bootstrap: usize,
    /// Sample the learned policies' actions instead of taking their means.
    #[arg(long)]
    pub stochastic: bool,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub quiet: bool,
    /// Worker processes that share the scenes (each runs its own SUMO; the numbers do not change).
    #[arg(long, default_value_t = 1)]
    pub workers: usize,
}

/// What an `eval-worker` process is asked: the scenes it runs, for every model.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct WorkerRequest {
    store: PathBuf,
    network: PathBuf,
    models: Vec<String>,
    stochastic: bool,
    config: EvalConfig,
    scenes: Vec<(usize, Window)>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum BackgroundChoice {
    Replay,
    Reactive,
}

/// The models of one evaluation: their names and controllers (None: the log's replay, or SUMO's drivers).
type Models = Vec<(String, Option<Box<dyn Controller>>)>;

/// Every model at one number of controlled cars.
struct Run {
    config: EvalConfig,
    windows: Vec<Window>,
    reports: Vec<ModelReport>,
}

pub fn eval(args: EvalArgs) -> Result<()> {
    let started = Instant::now();
    let base = base_config(&args)?;
    let mut models = load_models(&args)?;
    let log = ExpertLog::load(&args.store).with_context(|| format!("--store '{}'", args.store.display()))?;
    let mut plans = Vec::new();
    for &agents in &args.agents {
        let config = EvalConfig { scenario: ScenarioConfig { agents, ..base.scenario }, ..base };
        config.validate().map_err(anyhow::Error::msg)?;
        let windows = evaluation::scenes(&log, &config);
        anyhow::ensure!(!windows.is_empty(), "--store '{}': no window of {} s with a car present throughout", args.store.display(), args.prime + args.horizon);
        plans.push((config, windows));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    anyhow::ensure!((1..=cores).contains(&args.workers), "--workers {}: this machine has {cores} cores, and each worker runs one SUMO on one of them", args.workers);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating '{}'", args.out.display()))?;
    let mut env_config = EnvConfig::new(&args.network);
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config).with_context(|| format!("--network '{}'", args.network.display()))?;
    let total: usize = plans.iter().map(|(_, w)| models.len() * w.len() * args.rollouts).sum();
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(total as u64) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} rollouts  eta {eta}  {msg}").expect("a valid template"));
    let mut runs = Vec::new();
    for (config, windows) in plans {
        let reports = run_models(&mut env, &log, &windows, &config, &mut models, &bar, &args)?;
        runs.push(Run { config, windows, reports });
    }
    bar.finish_and_clear();
    write_json(&args, &runs)?;
    write_csv(&args, &runs)?;
    for run in &runs {
        let dir = if runs.len() == 1 { args.out.clone() } else { args.out.join(format!("agents_{}", run.config.scenario.agents)) };
        draw_figures(&run.reports, &dir)?;
    }
    if runs.len() > 1 {
        let points: Vec<(usize, &[ModelReport])> = runs.iter().map(|r| (r.config.scenario.agents, r.reports.as_slice())).collect();
        let path = args.out.join("scaling.svg");
        evaluation::figures::scaling_chart(&points, &path).with_context(|| format!("drawing '{}'", path.display()))?;
    }
    for run in &runs {
        print_summary(&run.reports, &run.windows, &run.config, &args);
    }
    println!("  {} evaluations in {:.1} s -> {}", runs.len(), started.elapsed().as_secs_f64(), args.out.display());
    Ok(())
}

fn base_config(args: &EvalArgs) -> Result<EvalConfig> {
    let background = match args.background {
        BackgroundChoice::Replay => Background::Replay,
        BackgroundChoice::Reactive => Background::Reactive,
    };
    anyhow::ensure!(!args.agents.is_empty(), "--agents: give at least one number of cars");
    let config = EvalConfig {
        scenario: ScenarioConfig { prime: args.prime, horizon: args.horizon, agents: args.agents[0], background },
        scenes: args.scenes,
        rollouts: args.rollouts,
        seed: args.seed,
        bootstrap: args.bootstrap,
    };
    config.validate().map_err(anyhow::Error::msg)?;
    Ok(config)
}

/// Every model loads before anything runs (a bad name fails at once); the
/// log's own replay comes first: it is the reference of the realism scores.
fn load_models(args: &EvalArgs) -> Result<Models> {
    let options = ControllerOptions { stochastic: args.stochastic, driver_params: None };
    let names: Vec<String> = std::iter::once(LOG_MODEL.to_string()).chain(args.models.iter().filter(|m| *m != LOG_MODEL).cloned()).collect();
    names
        .into_iter()
        .map(|name| {
            let builtin = name == LOG_MODEL || name == SUMO_MODEL;
            let controller = if builtin { None } else { Some(load_controller(&name, &options).with_context(|| format!("--models: '{name}'"))?) };
            Ok((name, controller))
        })
        .collect()
}

fn run_models(env: &mut Environment, log: &ExpertLog, windows: &[Window], config: &EvalConfig, models: &mut Models, bar: &ProgressBar, args: &EvalArgs) -> Result<Vec<ModelReport>> {
    let scenes: Vec<(usize, Window)> = windows.iter().cloned().enumerate().collect();
    let results = if args.workers > 1 {
        in_workers(args, config, &scenes, models, bar)?
    } else {
        scene_results(env, log, &scenes, config, models, &mut || bar.inc(1))?
    };
    let mut reports: Vec<ModelReport> = models.iter().zip(results).map(|((name, _), r)| evaluation::report(name, r, config)).collect();
    let log_distributions = reports[0].distributions.clone();
    evaluation::score_realism(&mut reports, &log_distributions);
    Ok(reports)
}

/// Every model's results on `scenes`, in this process.
fn scene_results(env: &mut Environment, log: &ExpertLog, scenes: &[(usize, Window)], config: &EvalConfig, models: &mut Models, progress: &mut dyn FnMut()) -> Result<Vec<SceneResults>> {
    let mut out = Vec::new();
    for (name, controller) in models.iter_mut() {
        // a policy's feature layout decides how the environment computes the observations
        let layout = controller.as_ref().map(|c| c.feature_layout()).unwrap_or_default();
        let context = controller.as_ref().is_some_and(|c| c.wants_context());
        env.set_observation(layout, context);
        let model = match controller.as_deref_mut() {
            Some(c) => Model::Controller(c),
            None if name == SUMO_MODEL => Model::Sumo,
            None => Model::Log,
        };
        out.push(evaluation::run_scenes(env, log, scenes, config, model, progress).with_context(|| format!("evaluating '{name}'"))?);
    }
    Ok(out)
}

/// The scenes shared round-robin among `--workers` processes (`sumo-gail
/// eval-worker`, one SUMO each), their results merged per model.
fn in_workers(args: &EvalArgs, config: &EvalConfig, scenes: &[(usize, Window)], models: &Models, bar: &ProgressBar) -> Result<Vec<SceneResults>> {
    let exe = std::env::current_exe().context("finding this program for the eval workers")?;
    let names: Vec<String> = models.iter().map(|(n, _)| n.clone()).collect();
    let mut children = Vec::new();
    for w in 0..args.workers {
        let share: Vec<(usize, Window)> = scenes.iter().filter(|(s, _)| s % args.workers == w).cloned().collect();
        if share.is_empty() {
            continue;
        }
        let request = WorkerRequest { store: args.store.clone(), network: args.network.clone(), models: names.clone(), stochastic: args.stochastic, config: *config, scenes: share.clone() };
        let mut child = std::process::Command::new(&exe)
            .arg("eval-worker")
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .context("starting an eval worker")?;
        let mut stdin = child.stdin.take().expect("a piped stdin");
        stdin.write_all((serde_json::to_string(&request)? + "\n").as_bytes()).context("sending an eval worker its scenes")?;
        drop(stdin);
        children.push((child, share.len()));
    }
    let mut merged: Vec<SceneResults> = names.iter().map(|_| SceneResults::default()).collect();
    let mut waiting = children.into_iter().enumerate();
    while let Some((w, (child, n))) = waiting.next() {
        let answer = worker_answer(w, child, merged.len());
        let results = match answer {
            Ok(results) => results,
            Err(e) => {
                // the others' work is lost anyway: they stop now, not at their end
                for (_, (mut other, _)) in waiting {
                    let _ = other.kill();
                    let _ = other.wait();
                }
                return Err(e);
            }
        };
        for (m, r) in merged.iter_mut().zip(results) {
            m.merge(r);
        }
        bar.inc((n * names.len() * config.rollouts) as u64);
    }
    Ok(merged)
}

/// Waits for worker `w` and reads its answer: one result per model.
fn worker_answer(w: usize, child: std::process::Child, models: usize) -> Result<Vec<SceneResults>> {
    let out = child.wait_with_output().context("waiting for an eval worker")?;
    anyhow::ensure!(out.status.success(), "eval worker {w} failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim());
    let results: Vec<SceneResults> = serde_json::from_slice(&out.stdout).with_context(|| format!("eval worker {w}'s answer"))?;
    anyhow::ensure!(results.len() == models, "eval worker {w} answered for {} models, not {models}", results.len());
    Ok(results)
}

/// `sumo-gail eval-worker`: reads one `WorkerRequest` on stdin, answers every model's results as JSON on stdout.
pub fn worker() -> Result<()> {
    let mut text = String::new();
    std::io::stdin().read_line(&mut text).context("reading the request")?;
    let request: WorkerRequest = serde_json::from_str(&text).context("the request")?;
    let options = ControllerOptions { stochastic: request.stochastic, driver_params: None };
    let mut models: Models = Vec::new();
    for name in &request.models {
        let builtin = name == LOG_MODEL || name == SUMO_MODEL;
        models.push((name.clone(), if builtin { None } else { Some(load_controller(name, &options)?) }));
    }
    let log = ExpertLog::load(&request.store)?;
    let mut env_config = EnvConfig::new(&request.network);
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config)?;
    let results = scene_results(&mut env, &log, &request.scenes, &request.config, &mut models, &mut || {})?;
    let mut stdout = std::io::stdout().lock();
    stdout.write_all((serde_json::to_string(&results)? + "\n").as_bytes())?;
    stdout.flush()?;
    Ok(())
}

fn draw_figures(reports: &[ModelReport], dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating '{}'", dir.display()))?;
    let drawn = |path: PathBuf, r: std::io::Result<()>| r.with_context(|| format!("drawing '{}'", path.display()));
    for channel in evaluation::figures::Channel::ALL {
        let path = dir.join(format!("{}.svg", channel.file_stem()));
        drawn(path.clone(), evaluation::figures::rmse_chart(reports, channel, &path))?;
    }
    let path = dir.join("emergent.svg");
    drawn(path.clone(), evaluation::figures::emergent_chart(reports, &path))?;
    let path = dir.join("distributions.svg");
    drawn(path.clone(), evaluation::figures::distributions_chart(reports, &path))
}

fn write_json(args: &EvalArgs, runs: &[Run]) -> Result<()> {
    let path = args.out.join("eval.json");
    let runs: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            serde_json::json!({
                "agents": r.config.scenario.agents,
                "config": r.config,
                "scenes": r.windows.iter().map(|w| serde_json::json!({"start_frame": w.start, "controlled": w.controlled})).collect::<Vec<_>>(),
                "models": r.reports,
            })
        })
        .collect();
    let json = serde_json::json!({ "store": args.store.display().to_string(), "network": args.network.display().to_string(), "runs": runs });
    let mut file = AtomicFile::create(&path).with_context(|| format!("creating '{}'", path.display()))?;
    let text = serde_json::to_string_pretty(&json)? + "\n";
    file.write_all(text.as_bytes()).and_then(|_| file.commit()).with_context(|| format!("writing '{}'", path.display()))
}

fn write_csv(args: &EvalArgs, runs: &[Run]) -> Result<()> {
    let path = args.out.join("eval.csv");
    let file = AtomicFile::create(&path).with_context(|| format!("creating '{}'", path.display()))?;
    let mut out = csv::Writer::from_writer(file);
    out.write_record(["agents", "model", "metric", "horizon_s", "value", "low", "high"])?;
    let number = |v: f64| if v.is_finite() { format!("{v:.6}") } else { String::new() };
    for run in runs {
        write_rows(&mut out, run.config.scenario.agents, &run.reports, &number)?;
    }
    let file = out.into_inner().map_err(|e| anyhow::anyhow!("writing '{}': {}", path.display(), e.error()))?;
    file.commit().with_context(|| format!("writing '{}'", path.display()))
}

/// One run's rows of the tidy table.
fn write_rows(out: &mut csv::Writer<AtomicFile>, agents: usize, reports: &[ModelReport], number: &dyn Fn(f64) -> String) -> Result<()> {
    let agents = agents.to_string();
    let mut row = |model: &str, metric: &str, horizon: String, value: f64, low: String, high: String| out.write_record([agents.clone(), model.to_string(), metric.to_string(), horizon, number(value), low, high]);
    for r in reports {
        for h in &r.horizons {
            for (metric, e) in [("position_rmse", h.position_rmse), ("speed_rmse", h.speed_rmse), ("lane_offset_rmse", h.lane_offset_rmse)] {
                row(&r.model, metric, format!("{:.1}", h.horizon), e.value, number(e.low), number(e.high))?;
            }
            row(&r.model, "position_mean_abs_legacy", format!("{:.1}", h.horizon), h.position_mean_abs_legacy, String::new(), String::new())?;
        }
        let e = &r.emergent;
        for (metric, v) in [
            ("collision_rate", e.collision_rate),
            ("off_road_rate", e.off_road_rate),
            ("hard_brake_rate", e.hard_brake_rate),
            ("collided_share", e.collided_share),
            ("off_road_share", e.off_road_share),
            ("hard_brake_share", e.hard_brake_share),
            ("collisions_per_km", e.collisions_per_km),
            ("off_road_per_km", e.off_road_per_km),
            ("hard_brakes_per_km", e.hard_brakes_per_km),
        ] {
            row(&r.model, metric, String::new(), v, String::new(), String::new())?;
        }
        if let Some(realism) = &r.realism {
            for q in &realism.quantities {
                for (metric, v) in [("js", q.jensen_shannon), ("kl", q.kl_log_model), ("likelihood", q.likelihood)] {
                    row(&r.model, &format!("{}_{metric}", q.name), String::new(), v, String::new(), String::new())?;
                }
            }
            for (metric, v) in [("realism_kinematic", realism.kinematic), ("realism_interactive", realism.interactive), ("realism_map", realism.map), ("realism_composite", realism.composite)] {
                row(&r.model, metric, String::new(), v, String::new(), String::new())?;
            }
        }
    }
    Ok(())
}

fn print_summary(reports: &[ModelReport], windows: &[Window], config: &EvalConfig, _args: &EvalArgs) {
    println!(
        "sumo-gail eval: {} models x {} scenes x {} rollouts, {} controlled per scene ({} distinct cars), {:?} background",
        reports.len(),
        windows.len(),
        config.rollouts,
        config.scenario.agents,
        evaluation::controlled_cars(windows),
        config.scenario.background,
    );
    println!("  {:<28} {:>22} {:>22} {:>10} {:>10} {:>10} {:>9} {:>8}", "model", "position RMSE 5 s [m]", "position RMSE 20 s [m]", "collision", "off-road", "hard brake", "collided", "realism");
    for r in reports {
        let at = |t: f64| r.horizons.iter().find(|h| (h.horizon - t).abs() < 1e-6).or(r.horizons.last()).map(|h| h.position_rmse);
        let show = |e: Option<evaluation::Estimate>| e.map_or("-".to_string(), |e| format!("{:.2} [{:.2}, {:.2}]", e.value, e.low, e.high));
        let e = &r.emergent;
        println!(
            "  {:<28} {:>22} {:>22} {:>10.4} {:>10.4} {:>10.4} {:>8.1}% {:>8.3}",
            r.model,
            show(at(5.0)),
            show(at(config.scenario.horizon)),
            e.collision_rate,
            e.off_road_rate,
            e.hard_brake_rate,
            100.0 * e.collided_share,
            r.realism.as_ref().map_or(f64::NAN, |x| x.composite)
        );
    }
}
