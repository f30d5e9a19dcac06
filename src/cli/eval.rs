//! `sumo-gail eval`: models against the log and against each other, on the
//! same scenes of an expert-trajectory store.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::evaluation::{self, EvalConfig, Model, ModelReport, SceneResults, LOG_MODEL, SUMO_MODEL};
use sumo_gail::output::AtomicFile;
use sumo_gail::policy::{load_controller, ControllerOptions};
use sumo_gail::control::Controller;
use sumo_gail::scenario::{Background, ExpertLog, ScenarioConfig, SumoCarries, Window};

use super::interrupt::Interrupt;

#[derive(Args, Debug)]
#[command(after_help = "Models: built-in names (idm-mobil, idm, constant-velocity), policy files, TorchScript modules, fitted \
baselines (static_gaussian.json), `sumo` (the chosen cars left to SUMO's own car-following and lane-change models), \
and `log` (the store's own expert actions replayed: the data's reference row, always run first: the realism scores \
compare every model's distributions with its). Every model drives the same scenes \
(windows of the store, drawn by --seed); rollout r of scene s is seeded from --seed, s and r alone.\n\n\
Writes OUT/eval.json (the config and every metric), OUT/eval.csv (one row per model, metric and horizon, with its \
95 % bootstrap interval over scenes), and the figures, each as SVG and PNG: OUT/rmse_position, rmse_speed, \
rmse_lane_offset (every model against horizon, with its band), OUT/emergent and OUT/distributions (every model's \
distribution of each realism quantity over the log's); with several --agents, each count's in OUT/agents_K/ and \
the scaling curve in OUT/scaling; OUT/summary.md holds the headline and realism tables in Markdown.\n\n\
Ctrl-C (or SIGTERM) stops after the model driving now finishes its scene: the outputs are written from the scenes \
every model finished, with \"interrupted\": true in eval.json, and the exit code is 130 (143). A second signal stops at once.")]
pub struct EvalArgs {
    /// The models, comma separated; `label=model` names a model's rows (`bc=out/bc/policy.pt`).
    #[arg(long, value_delimiter = ',', required = true)]
    pub models: Vec<String>,
    /// The expert-trajectory store of a period (`ngsim_to_sumo convert` writes expert-*.csv).
    #[arg(long, required_unless_present = "styles")]
    pub store: Option<PathBuf>,
    /// The driving-styles experiment instead of the log: the folder `sumo-gail styles demos`
    /// wrote. Each model (GAIL, InfoGAIL and Burn-InfoGAIL policy files, a VAE driver file) takes
    /// the oval's cars over where their validation demonstrations end and is measured against the
    /// experts' own run; with each model's style recovery.
    #[arg(long, conflicts_with = "store")]
    pub styles: Option<PathBuf>,
    /// With --styles: the car takeovers per model (every validation demonstration's car, then
    /// again, until this many).
    #[arg(long, default_value_t = 1000)]
    pub takeovers: usize,
    /// With --styles: cars taken over at once (from the same moment's demonstrations, spread
    /// over the track; the other cars stay experts).
    #[arg(long, default_value_t = 20)]
    pub takeovers_at_once: usize,
    /// With --styles, internal: evaluate the models and write their raw results to this file
    /// (what a worker of `--workers` hands back), nothing else.
    #[arg(long, hide = true)]
    pub styles_part: Option<PathBuf>,
    /// The network's SUMO config (the network alone, e.g. sumo_nets/us101/us101.sumocfg).
    #[arg(long, default_value = "sumo_nets/us101/us101.sumocfg")]
    pub network: PathBuf,
    /// The vehicles around the controlled ones: `replay` (the log) or `reactive` (SUMO's drivers).
    #[arg(long, value_enum, default_value_t = BackgroundChoice::Replay)]
    pub background: BackgroundChoice,
    /// What SUMO carries of a replayed background: `all` the logged cars, or the `window`'s cars
    /// alone (the others are in the scene only: faster), or `nothing` (the controlled cars too; not
    /// for rule-based drivers, which read SUMO's route lanes). The `sumo` model runs with all. A
    /// collision is a box overlap in all three.
    #[arg(long, value_enum, default_value_t = CarriesChoice::All)]
    pub sumo_carries: CarriesChoice,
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CarriesChoice {
    All,
    Window,
    Nothing,
}

/// One model of an evaluation: the name its rows carry, what `--models` gave
/// (loaded again by the workers), and its controller (None: the log's replay,
/// or SUMO's drivers).
struct LoadedModel {
    label: String,
    spec: String,
    controller: Option<Box<dyn Controller>>,
}

type Models = Vec<LoadedModel>;

/// A `--models` entry: `label=spec` names the rows `label` (`bc=out/bc/policy.pt`);
/// a bare spec names them by itself. A '=' after a '/' belongs to a path.
pub(super) fn label_and_spec(entry: &str) -> (String, String) {
    match entry.split_once('=') {
        Some((label, spec)) if !label.is_empty() && !label.contains('/') && !spec.is_empty() => (label.to_string(), spec.to_string()),
        _ => (entry.to_string(), entry.to_string()),
    }
}

fn load_model(label: String, spec: String, options: &ControllerOptions) -> Result<LoadedModel> {
    let builtin = spec == LOG_MODEL || spec == SUMO_MODEL;
    let controller = if builtin { None } else { Some(load_controller(&spec, options).with_context(|| format!("--models: '{spec}'"))?) };
    Ok(LoadedModel { label, spec, controller })
}

/// Every model at one number of controlled cars.
struct Run {
    config: EvalConfig,
    windows: Vec<Window>,
    reports: Vec<ModelReport>,
}

/// Evaluates; the exit code is 0, or the signal's (130, 143) when a stop cut it short.
pub fn eval(args: EvalArgs) -> Result<u8> {
    if let Some(dir) = args.styles.clone() {
        return super::eval_styles::eval_styles(&args, &dir);
    }
    let started = Instant::now();
    let store = args.store.clone().expect("clap requires --store without --styles");
    let base = base_config(&args)?;
    let mut models = load_models(&args)?;
    let log = ExpertLog::load(&store).with_context(|| format!("--store '{}'", store.display()))?;
    let mut plans = Vec::new();
    for &agents in &args.agents {
        let config = EvalConfig { scenario: ScenarioConfig { agents, ..base.scenario }, ..base };
        config.validate().map_err(anyhow::Error::msg)?;
        let windows = evaluation::scenes(&log, &config);
        anyhow::ensure!(!windows.is_empty(), "--store '{}': no window of {} s with a car present throughout", store.display(), args.prime + args.horizon);
        plans.push((config, windows));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    anyhow::ensure!((1..=cores).contains(&args.workers), "--workers {}: this machine has {cores} cores, and each worker runs one SUMO on one of them", args.workers);
    check_outputs(&args, &store, &models)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating '{}'", args.out.display()))?;
    let _lock = sumo_gail::output::lock_folder(&args.out, ".sumo-gail.lock")?;
    let interrupt = Interrupt::install()?;
    let stop = || interrupt.requested().is_some();
    let mut env_config = EnvConfig::new(&args.network);
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config).with_context(|| format!("--network '{}'", args.network.display()))?;
    let total: usize = plans.iter().map(|(_, w)| models.len() * w.len() * args.rollouts).sum();
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(total as u64) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} rollouts  eta {eta}  {msg}").expect("a valid template"));
    let mut runs = Vec::new();
    for (config, windows) in plans {
        if stop() {
            break;
        }
        let reports = run_models(&mut env, &log, &windows, &config, &mut models, &bar, &args, &stop)?;
        // a stop keeps the scenes every model finished
        if reports[0].scenes > 0 {
            runs.push(Run { config, windows, reports });
        }
    }
    bar.finish_and_clear();
    let interrupted = interrupt.requested();
    if runs.is_empty() {
        let signal = interrupted.expect("only a stop leaves no run");
        say_err!("{}: stopped before any scene was finished; nothing written", signal.name());
        return Ok(signal.exit_code());
    }
    write_outputs(&args, &runs, interrupted.is_some())?;
    for run in &runs {
        print_summary(&run.reports, &run.windows, &run.config);
    }
    if let Some(signal) = interrupted {
        say_err!("{}: stopped early; the tables hold the scenes every model finished (see the counts above)", signal.name());
    }
    say!("  {} evaluations in {:.1} s -> {}", runs.len(), started.elapsed().as_secs_f64(), args.out.display());
    Ok(interrupted.map_or(0, |s| s.exit_code()))
}

/// No file eval writes is one it reads (the store, the network, a model's file).
fn check_outputs(args: &EvalArgs, store: &Path, models: &Models) -> Result<()> {
    let outputs = ["eval.json", "eval.csv", "summary.md"].map(|name| args.out.join(name));
    let outputs: Vec<(&str, &Path)> = outputs.iter().map(|p| ("an output in --out", p.as_path())).collect();
    let mut inputs: Vec<(&str, &Path)> = vec![("the --store", store), ("the --network", &args.network)];
    inputs.extend(models.iter().filter_map(|m| sumo_gail::policy::spec_file(&m.spec)).map(|f| ("a model's file", f)));
    match sumo_gail::output::clashes(&outputs, &inputs) {
        Some(refused) => bail!(refused),
        None => Ok(()),
    }
}

/// eval.json, eval.csv, summary.md and the figures (each run's in its own folder when there are several).
fn write_outputs(args: &EvalArgs, runs: &[Run], interrupted: bool) -> Result<()> {
    write_json(args, runs, interrupted)?;
    write_csv(args, runs)?;
    write_markdown(args, runs, interrupted)?;
    for run in runs {
        let dir = if runs.len() == 1 { args.out.clone() } else { args.out.join(format!("agents_{}", run.config.scenario.agents)) };
        draw_figures(&run.reports, &dir)?;
    }
    if runs.len() > 1 {
        let points: Vec<(usize, &[ModelReport])> = runs.iter().map(|r| (r.config.scenario.agents, r.reports.as_slice())).collect();
        let path = args.out.join("scaling.svg");
        evaluation::figures::scaling_chart(&points, &path).with_context(|| format!("drawing '{}'", path.display()))?;
    }
    Ok(())
}

fn base_config(args: &EvalArgs) -> Result<EvalConfig> {
    let background = match args.background {
        BackgroundChoice::Replay => Background::Replay,
        BackgroundChoice::Reactive => Background::Reactive,
    };
    let sumo_carries = match args.sumo_carries {
        CarriesChoice::All => SumoCarries::All,
        CarriesChoice::Window => SumoCarries::Window,
        CarriesChoice::Nothing => SumoCarries::Nothing,
    };
    anyhow::ensure!(!args.agents.is_empty(), "--agents: give at least one number of cars");
    let config = EvalConfig {
        scenario: ScenarioConfig { prime: args.prime, horizon: args.horizon, agents: args.agents[0], background, sumo_carries },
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
    let entries: Vec<(String, String)> = args.models.iter().map(|m| label_and_spec(m)).filter(|(_, spec)| spec != LOG_MODEL).collect();
    let mut models = vec![load_model(LOG_MODEL.into(), LOG_MODEL.into(), &options)?];
    for (label, spec) in entries {
        anyhow::ensure!(models.iter().all(|m| m.label != label), "--models: two models are named '{label}' (name them apart with label=spec)");
        models.push(load_model(label, spec, &options)?);
    }
    Ok(models)
}

#[allow(clippy::too_many_arguments)]
fn run_models(env: &mut Environment, log: &ExpertLog, windows: &[Window], config: &EvalConfig, models: &mut Models, bar: &ProgressBar, args: &EvalArgs, stop: &dyn Fn() -> bool) -> Result<Vec<ModelReport>> {
    let scenes: Vec<(usize, Window)> = windows.iter().cloned().enumerate().collect();
    let results = if args.workers > 1 {
        in_workers(args, config, &scenes, models, bar, stop)?
    } else {
        scene_results(env, log, &scenes, config, models, &mut || bar.inc(1), stop)?
    };
    let mut reports: Vec<ModelReport> = models.iter().zip(results).map(|(m, r)| evaluation::report(&m.label, r, config)).collect();
    let log_distributions = reports[0].distributions.clone();
    evaluation::score_realism(&mut reports, &log_distributions);
    Ok(reports)
}

/// Every model's results on `scenes`, in this process, scene by scene (every
/// model drives a scene before the next one starts), so that a stop leaves
/// every model with the same scenes. `stop` is asked before each model's turn
/// on a scene; a scene it interrupts is dropped for all models.
fn scene_results(env: &mut Environment, log: &ExpertLog, scenes: &[(usize, Window)], config: &EvalConfig, models: &mut Models, progress: &mut dyn FnMut(), stop: &dyn Fn() -> bool) -> Result<Vec<SceneResults>> {
    let mut out: Vec<SceneResults> = models.iter().map(|_| SceneResults::default()).collect();
    'scenes: for scene in scenes {
        let mut this_scene = Vec::with_capacity(models.len());
        for LoadedModel { label, spec, controller } in models.iter_mut() {
            if stop() {
                break 'scenes;
            }
            // a policy's feature layout decides how the environment computes the observations
            let layout = controller.as_ref().map(|c| c.feature_layout()).unwrap_or_default();
            let context = controller.as_ref().is_some_and(|c| c.wants_context());
            env.set_observation(layout, context);
            let model = match controller.as_deref_mut() {
                Some(c) => Model::Controller(c),
                None if spec.as_str() == SUMO_MODEL => Model::Sumo,
                None => Model::Log,
            };
            this_scene.push(evaluation::run_scenes(env, log, std::slice::from_ref(scene), config, model, progress).with_context(|| format!("evaluating '{label}'"))?);
        }
        for (all, one) in out.iter_mut().zip(this_scene) {
            all.merge(one);
        }
    }
    Ok(out)
}

/// What a worker's reader thread reports: a rollout finished, or the worker ended
/// (its answer line, if it wrote one, and its stderr).
enum WorkerEvent {
    Rollout,
    Ended { worker: usize, answer: Option<String>, stderr: String },
}

/// The scenes shared round-robin among `--workers` processes (`sumo-gail
/// eval-worker`, one SUMO each), their results merged per model in worker
/// order (so any number of workers gives the same numbers). A stop closes the
/// workers' stdin: each finishes the scene it is on and answers what it has.
fn in_workers(args: &EvalArgs, config: &EvalConfig, scenes: &[(usize, Window)], models: &Models, bar: &ProgressBar, stop: &dyn Fn() -> bool) -> Result<Vec<SceneResults>> {
    let exe = std::env::current_exe().context("finding this program for the eval workers")?;
    let specs: Vec<String> = models.iter().map(|m| m.spec.clone()).collect();
    let (events, received) = std::sync::mpsc::channel();
    let mut children = Vec::new();
    let mut stdins = Vec::new();
    for w in 0..args.workers {
        let share: Vec<(usize, Window)> = scenes.iter().filter(|(s, _)| s % args.workers == w).cloned().collect();
        if share.is_empty() {
            continue;
        }
        let request = WorkerRequest { store: args.store.clone().unwrap_or_default(), network: args.network.clone(), models: specs.clone(), stochastic: args.stochastic, config: *config, scenes: share };
        let mut child = std::process::Command::new(&exe)
            .arg("eval-worker")
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .context("starting an eval worker")?;
        let mut stdin = child.stdin.take().expect("a piped stdin");
        stdin.write_all((serde_json::to_string(&request)? + "\n").as_bytes()).context("sending an eval worker its scenes")?;
        stdins.push(stdin);
        read_worker(children.len(), &mut child, events.clone());
        children.push(child);
    }
    drop(events);
    let mut answers: Vec<Option<Vec<SceneResults>>> = children.iter().map(|_| None).collect();
    let mut running = children.len();
    while running > 0 {
        match received.recv_timeout(std::time::Duration::from_millis(100)) {
            Ok(WorkerEvent::Rollout) => bar.inc(1),
            Ok(WorkerEvent::Ended { worker, answer, stderr }) => {
                running -= 1;
                let status = children[worker].wait().context("waiting for an eval worker")?;
                match worker_answer(worker, status, answer, &stderr, models.len()) {
                    Ok(results) => answers[worker] = Some(results),
                    Err(e) => {
                        // the others' work is lost anyway: they stop now, not at their end
                        for other in &mut children {
                            let _ = other.kill();
                            let _ = other.wait();
                        }
                        return Err(e);
                    }
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if stop() {
            stdins.clear();
        }
    }
    let mut merged: Vec<SceneResults> = models.iter().map(|_| SceneResults::default()).collect();
    for results in answers.into_iter().flatten() {
        for (m, r) in merged.iter_mut().zip(results) {
            m.merge(r);
        }
    }
    Ok(merged)
}

/// A thread that reads worker `w`'s stdout (a "p" line per rollout, then its
/// answer) and stderr, and reports both on `events`.
fn read_worker(w: usize, child: &mut std::process::Child, events: std::sync::mpsc::Sender<WorkerEvent>) {
    use std::io::{BufRead, Read};
    let stdout = child.stdout.take().expect("a piped stdout");
    let mut stderr = child.stderr.take().expect("a piped stderr");
    std::thread::spawn(move || {
        // read at once, so that a worker that writes much to stderr never blocks on it
        let errors = std::thread::spawn(move || {
            let mut text = String::new();
            let _ = stderr.read_to_string(&mut text);
            text
        });
        let mut answer = None;
        for line in std::io::BufReader::new(stdout).lines() {
            match line {
                Ok(l) if l == WORKER_ROLLOUT_LINE => {
                    let _ = events.send(WorkerEvent::Rollout);
                }
                Ok(l) => answer = Some(l),
                Err(_) => break,
            }
        }
        let stderr = errors.join().unwrap_or_default();
        let _ = events.send(WorkerEvent::Ended { worker: w, answer, stderr });
    });
}

/// The line a worker writes after each rollout (the parent's progress bar).
const WORKER_ROLLOUT_LINE: &str = "p";

/// Worker `w`'s answer: one result per model.
fn worker_answer(w: usize, status: std::process::ExitStatus, answer: Option<String>, stderr: &str, models: usize) -> Result<Vec<SceneResults>> {
    anyhow::ensure!(status.success(), "eval worker {w} failed ({status}): {}", stderr.trim());
    let answer = answer.with_context(|| format!("eval worker {w} ended without an answer: {}", stderr.trim()))?;
    let results: Vec<SceneResults> = serde_json::from_str(&answer).with_context(|| format!("eval worker {w}'s answer"))?;
    anyhow::ensure!(results.len() == models, "eval worker {w} answered for {} models, not {models}", results.len());
    Ok(results)
}

/// `sumo-gail eval-worker`: reads one `WorkerRequest` on stdin, answers every
/// model's results as JSON on stdout. It stops after the current scene when its
/// stdin closes (the parent was interrupted, or died); signals are the parent's
/// to handle.
pub fn worker() -> Result<()> {
    Interrupt::ignore()?;
    let mut text = String::new();
    std::io::stdin().read_line(&mut text).context("reading the request")?;
    let request: WorkerRequest = serde_json::from_str(&text).context("the request")?;
    let closed = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = std::sync::Arc::clone(&closed);
    std::thread::spawn(move || {
        let _ = std::io::copy(&mut std::io::stdin(), &mut std::io::sink());
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
    });
    let options = ControllerOptions { stochastic: request.stochastic, driver_params: None };
    let mut models: Models = Vec::new();
    for spec in &request.models {
        models.push(load_model(spec.clone(), spec.clone(), &options)?);
    }
    let log = ExpertLog::load(&request.store)?;
    let mut env_config = EnvConfig::new(&request.network);
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config)?;
    let mut progress = || {
        let mut stdout = std::io::stdout().lock();
        let _ = stdout.write_all(format!("{WORKER_ROLLOUT_LINE}\n").as_bytes()).and_then(|_| stdout.flush());
    };
    let stop = || closed.load(std::sync::atomic::Ordering::SeqCst);
    let results = scene_results(&mut env, &log, &request.scenes, &request.config, &mut models, &mut progress, &stop)?;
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

fn write_json(args: &EvalArgs, runs: &[Run], interrupted: bool) -> Result<()> {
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
    let json = serde_json::json!({ "store": args.store.clone().unwrap_or_default().display().to_string(), "network": args.network.display().to_string(), "interrupted": interrupted, "runs": runs });
    let mut file = AtomicFile::create(&path).with_context(|| format!("creating '{}'", path.display()))?;
    let text = serde_json::to_string_pretty(&json)? + "\n";
    file.write_all(text.as_bytes()).and_then(|_| file.commit()).with_context(|| format!("writing '{}'", path.display()))
}

/// OUT/summary.md: every run's headline and realism tables.
fn write_markdown(args: &EvalArgs, runs: &[Run], interrupted: bool) -> Result<()> {
    let path = args.out.join("summary.md");
    let mut text = format!("Evaluation of `{}` on `{}`{}.\n\n", args.store.clone().unwrap_or_default().display(), args.network.display(), if interrupted { " (interrupted: the scenes every model finished)" } else { "" });
    for run in runs {
        text += &evaluation::summary::markdown(&run.reports, &run.config);
    }
    let mut file = AtomicFile::create(&path).with_context(|| format!("creating '{}'", path.display()))?;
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
        let i = &e.intervals;
        for (metric, v) in [("collision_rate", i.collision_rate), ("off_road_rate", i.off_road_rate), ("hard_brake_rate", i.hard_brake_rate), ("collided_share", i.collided_share)] {
            row(&r.model, metric, String::new(), v.value, number(v.low), number(v.high))?;
        }
        for (metric, v) in [
            ("off_road_share", e.off_road_share),
            ("hard_brake_share", e.hard_brake_share),
            ("collisions_per_km", e.collisions_per_km),
            ("off_road_per_km", e.off_road_per_km),
            ("hard_brakes_per_km", e.hard_brakes_per_km),
            ("struck_from_behind_share", e.struck_from_behind_share),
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

fn print_summary(reports: &[ModelReport], windows: &[Window], config: &EvalConfig) {
    say!(
        "sumo-gail eval: {} models x {} scenes{} x {} rollouts, {} controlled per scene ({} distinct cars), {:?} background",
        reports.len(),
        reports[0].scenes,
        if reports[0].scenes < windows.len() { format!(" (of {})", windows.len()) } else { String::new() },
        config.rollouts,
        config.scenario.agents,
        evaluation::controlled_cars(windows),
        config.scenario.background,
    );
    // the horizons evaluated: 5 s when the rollouts reach it, and their end
    let horizon = config.scenario.horizon;
    let shown: Vec<f64> = if horizon > 5.0 + 1e-6 { vec![5.0, horizon] } else { vec![horizon] };
    let heads: String = shown.iter().map(|h| format!(" {:>22}", format!("position RMSE {h:.1} s [m]"))).collect();
    say!("  {:<28}{heads} {:>10} {:>10} {:>10} {:>9} {:>8}", "model", "collision", "off-road", "hard brake", "collided", "realism");
    for r in reports {
        let at = |t: f64| r.horizons.iter().find(|h| (h.horizon - t).abs() < 1e-6).map(|h| h.position_rmse);
        let show = |e: Option<evaluation::Estimate>| e.map_or("-".to_string(), |e| format!("{:.2} [{:.2}, {:.2}]", e.value, e.low, e.high));
        let cells: String = shown.iter().map(|&h| format!(" {:>22}", show(at(h)))).collect();
        let e = &r.emergent;
        say!(
            "  {:<28}{cells} {:>10.4} {:>10.4} {:>10.4} {:>8.1}% {:>8.3}",
            r.model,
            e.collision_rate,
            e.off_road_rate,
            e.hard_brake_rate,
            100.0 * e.collided_share,
            r.realism.as_ref().map_or(f64::NAN, |x| x.composite)
        );
    }
}
