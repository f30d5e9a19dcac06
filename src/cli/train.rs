//! `sumo-gail train`: a policy from demonstrations.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::train::{bc, gail, Method, TrainConfig};

use super::interrupt::Interrupt;

#[derive(Args, Debug)]
#[command(after_help = "Ctrl-C (or SIGTERM) stops after the current epoch or iteration: policy.pt is written from the \
last one finished and the exit code is 130 (143). A second signal stops at once.")]
pub struct TrainArgs {
    /// Training config (TOML; see configs/). Its seed may be any whole number from 0 to 18446744073709551615.
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder: policy.pt, train_log.csv and checkpoints. It must not hold an earlier run (see --overwrite).
    #[arg(long)]
    pub out: PathBuf,
    /// Delete an earlier run's files in --out (train_log.csv, policy*.pt, trainer*.pt/json, workers/) first.
    #[arg(long)]
    pub overwrite: bool,
    /// Continue from this policy file (a checkpoint or a finished run; e.g. the
    /// fine-tuning phase of PS-GAIL resumes the first phase's policy).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Rollout worker processes (each owns one SUMO simulation), at most one per core; 0 or 1
    /// runs rollouts in this process.
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
    /// Stop after this many seconds (the policy so far is written).
    #[arg(long)]
    pub max_wall_time: Option<f64>,
    /// Override one value of the config: `--set gail.iterations=100 --set gail.scenes.background=reactive`
    /// (the value is TOML; a bare word is a string; a path is relative to the config file, as in it).
    /// Checked as the file is; the summary line repeats them.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    #[arg(long)]
    pub quiet: bool,
}

/// `sumo-gail rollout-worker`: the child process side of `train --workers`.
pub fn rollout_worker(config: PathBuf, overrides: &[String]) -> Result<()> {
    // Ctrl-C reaches the whole process group: the trainer decides when workers stop.
    Interrupt::ignore()?;
    let config = TrainConfig::load_with(&config, overrides)?;
    sumo_gail::train::rollout::serve(&config)?;
    Ok(())
}

pub fn train(args: TrainArgs) -> Result<u8> {
    let config = TrainConfig::load_with(&args.config, &args.overrides)?;
    check_args(&args, &config)?;
    let created = !args.out.exists();
    let lock = prepare_out(&args)?;
    let result = run_training(&args, &config);
    if result.is_err() {
        forget_failed_start(&args.out, created);
    }
    drop(lock);
    result
}

/// A run that failed before its first epoch or iteration leaves nothing that
/// would make the next attempt refuse the folder.
fn forget_failed_start(out: &Path, created: bool) {
    let log = out.join("train_log.csv");
    if std::fs::read_to_string(&log).is_ok_and(|t| t.lines().count() <= 1) {
        let _ = std::fs::remove_file(&log);
    }
    if created {
        // only if empty but for the lock this run made
        let _ = std::fs::remove_file(out.join(LOCK));
        let _ = std::fs::remove_dir(out);
    }
}

fn run_training(args: &TrainArgs, config: &TrainConfig) -> Result<u8> {
    let interrupt = Interrupt::install()?;
    let started = Instant::now();
    let limit = args.max_wall_time.map(Duration::from_secs_f64);
    let stop = || interrupt.requested().is_some() || limit.is_some_and(|t| started.elapsed() >= t);
    let log_path = args.out.join("train_log.csv");
    let mut log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    // one write per line: a reader (or a crash) never sees half a line
    let mut line = |text: String| log.write_all(text.as_bytes()).with_context(|| format!("writing {}", log_path.display()));
    if config.method == Method::StaticGaussian {
        let (gaussian, train_nll, holdout_nll) = sumo_gail::train::baseline::fit_static_gaussian(config)?;
        line(format!("samples,train_nll,holdout_nll,seconds\n{},{train_nll:.5},{holdout_nll:.5},{:.2}\n", gaussian.samples, started.elapsed().as_secs_f64()))?;
        let path = args.out.join("static_gaussian.json");
        gaussian.save(&path).with_context(|| format!("writing {}", path.display()))?;
        say!(
            "sumo-gail train (static-gaussian): {} actions, mean ({:.3} m/s², {:.4} rad/s), held-out NLL {holdout_nll:.4}; model {}",
            gaussian.samples,
            gaussian.mean[0],
            gaussian.mean[1],
            path.display()
        );
        return Ok(0);
    }
    if config.method == Method::MixtureRegression {
        let (model, rmse) = sumo_gail::train::baseline::fit_mixture_regression(config)?;
        line(format!("samples,features,holdout_accel_rmse,holdout_turn_rate_rmse,seconds\n{},{},{:.5},{:.6},{:.2}\n", model.samples, model.features.len(), rmse[0], rmse[1], started.elapsed().as_secs_f64()))?;
        let path = args.out.join("mixture_regression.json");
        model.save(&path).with_context(|| format!("writing {}", path.display()))?;
        let names: Vec<&str> = model.features.iter().map(|&i| sumo_gail::features::FEATURE_NAMES[i]).collect();
        say!(
            "sumo-gail train (mixture-regression): {} components on {} actions, features [{}], held-out RMSE {:.3} m/s², {:.4} rad/s; model {}",
            model.mixture.weights.len(),
            model.samples,
            names.join(", "),
            rmse[0],
            rmse[1],
            path.display()
        );
        return Ok(0);
    }
    let (policy, summary) = if config.method == Method::Bc {
        line("epoch,samples,train_nll,holdout_nll,seconds\n".into())?;
        let bar = bar(args.quiet, config.bc.epochs, "{bar:40} epoch {pos}/{len} {msg}");
        let mut failed = None;
        let (policy, lines) = bc::train(config, args.resume.as_deref(), stop, |l| {
            if let Err(e) = line(format!("{},{},{:.5},{:.5},{:.2}\n", l.epoch, l.samples, l.train_nll, l.holdout_nll, l.seconds)) {
                failed.get_or_insert(e);
            }
            bar.set_position(l.epoch as u64);
            bar.set_message(format!("held-out NLL {:.4}", l.holdout_nll));
        })?;
        bar.finish_and_clear();
        if let Some(e) = failed {
            return Err(e);
        }
        let (first, last) = (&lines[0], lines.last().expect("a log line"));
        (policy, format!("{} epochs in {:.1} s, held-out NLL {:.4} -> {:.4}", last.epoch, last.seconds, first.holdout_nll, last.holdout_nll))
    } else {
        let iterations = config.gail.as_ref().map_or(0, |g| g.iterations);
        let bar = bar(args.quiet, iterations, "{bar:40} iteration {pos}/{len} {msg}");
        line(format!("{}\n", gail::IterationLog::CSV_HEADER))?;
        if let Some(resume) = args.resume.as_deref() {
            let restored = gail::has_trainer_state(resume);
            if !args.quiet || !restored {
                say_err!("{}", if restored { format!("resuming {} with its trainer state (critic, value baseline, reward scale, replay memory)", resume.display()) } else { format!("resuming {}: no trainer state beside it, so the critic and the value baseline start afresh", resume.display()) });
            }
        }
        let mut failed = None;
        let (policy, lines) = gail::train(config, &args.out, args.resume.as_deref(), args.workers, stop, |l| {
            let text = l.csv_row();
            if let Err(e) = line(text) {
                failed.get_or_insert(e);
            }
            bar.inc(1);
            bar.set_message(format!("reward {:.3} kl {:.4} value EV {:.2}", l.mean_reward, l.kl, l.value_ev_before));
        })?;
        bar.finish_and_clear();
        if let Some(e) = failed {
            return Err(e);
        }
        // a resumed run numbers its iterations on from the file's
        let summary = match (lines.first(), lines.last()) {
            (Some(first), Some(last)) => format!("{} iterations ({}-{}) in {:.1} s", lines.len(), first.iteration, last.iteration, started.elapsed().as_secs_f64()),
            _ => "no iteration".to_string(),
        };
        (policy, summary)
    };
    let path = args.out.join("policy.pt");
    policy.save(&path)?;
    let interrupted = interrupt.requested();
    if let Some(signal) = interrupted {
        say_err!("{}: stopped after the last finished {}", signal.name(), if config.method == Method::Bc { "epoch" } else { "iteration" });
    }
    let overrides = if config.overrides.is_empty() { String::new() } else { format!(" (with {})", config.overrides.join(", ")) };
    say!("sumo-gail train ({}{overrides}): {summary}; policy {}", config.method.name(), path.display());
    Ok(interrupted.map_or(0, |s| s.exit_code()))
}

fn bar(quiet: bool, len: usize, template: &str) -> ProgressBar {
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(len as u64) };
    bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
    bar
}

/// No file a training writes into --out is one it reads (the config, the
/// demonstrations, --resume: resuming from --out's own policy.pt is what
/// --overwrite's check refuses).
fn check_outputs(args: &TrainArgs, config: &TrainConfig) -> Result<()> {
    let outputs = ["train_log.csv", "static_gaussian.json", "mixture_regression.json"].map(|n| args.out.join(n));
    let outputs: Vec<(&str, &Path)> = outputs.iter().map(|p| ("an output in --out", p.as_path())).collect();
    let demos = &config.data.demonstrations;
    let (bin, json) = (demos.with_extension("bin"), demos.with_extension("json"));
    let inputs = [("the --config", args.config.as_path()), ("the demonstrations", bin.as_path()), ("the demonstrations' metadata", json.as_path())];
    match sumo_gail::output::clashes(&outputs, &inputs) {
        Some(refused) => bail!(refused),
        None => Ok(()),
    }
}

/// The flags' values, checked before anything runs.
fn check_args(args: &TrainArgs, config: &TrainConfig) -> Result<()> {
    check_outputs(args, config)?;
    if let Some(t) = args.max_wall_time {
        if !(t.is_finite() && t > 0.0) {
            bail!("--max-wall-time {t} is not a number of seconds above 0");
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if args.workers > cores {
        bail!(
            "--workers {}: this machine has {cores} cores and each worker runs one SUMO simulation on one of them; use --workers {cores} or fewer",
            args.workers
        );
    }
    if let Some(resume) = &args.resume {
        // loaded here too, so that a bad file is refused before the output folder is touched
        sumo_gail::train::resumable(config, resume)?;
    }
    Ok(())
}

/// The files an earlier run left in `out`.
fn earlier_run(out: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(out) else { return Vec::new() };
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let trainer_state = name.starts_with("trainer") && (name.ends_with(".pt") || name.ends_with(".json"));
            name == "train_log.csv" || name == "workers" || name == "static_gaussian.json" || name == "mixture_regression.json" || (name.starts_with("policy") && name.ends_with(".pt")) || trainer_state
        })
        .collect();
    found.sort();
    found
}

/// The lock a training holds on its --out.
const LOCK: &str = ".sumo-gail.lock";

/// Creates and locks the output folder; one that holds an earlier run is
/// refused, or emptied of that run with --overwrite.
fn prepare_out(args: &TrainArgs) -> Result<sumo_gail::output::FolderLock> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let lock = sumo_gail::output::lock_folder(&args.out, LOCK)?;
    let found = earlier_run(&args.out);
    if found.is_empty() {
        return Ok(lock);
    }
    let names: Vec<String> = found.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy().into_owned()).collect();
    if !args.overwrite {
        bail!(
            "--out '{}' holds an earlier run ({}): its checkpoints would mix with this run's. Choose a new folder, or pass --overwrite to delete them first",
            args.out.display(),
            names.join(", ")
        );
    }
    if let Some(resume) = &args.resume {
        let resume = sumo_gail::output::resolved(resume);
        let state = gail::trainer_state_files(&resume).map(|(t, m)| [sumo_gail::output::resolved(&t), sumo_gail::output::resolved(&m)]);
        if found.iter().map(|p| sumo_gail::output::resolved(p)).any(|p| p == resume || state.as_ref().is_some_and(|s| s.contains(&p))) {
            bail!("--overwrite would delete the --resume file '{}' or its trainer state: copy them elsewhere first", resume.display());
        }
    }
    for p in &found {
        let removed = if p.is_dir() { std::fs::remove_dir_all(p) } else { std::fs::remove_file(p) };
        removed.with_context(|| format!("deleting {}", p.display()))?;
    }
    Ok(lock)
}

#[derive(Args, Debug)]
pub struct CurvesArgs {
    /// The training logs (`train_log.csv` of each phase, in order: a phase resumed from the one before follows it).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// The figure to write (SVG; a PNG beside it).
    #[arg(long)]
    pub out: PathBuf,
    /// The figure's title.
    #[arg(long, default_value = "PS-GAIL + RAIL learning curves")]
    pub title: String,
}

/// `sumo-gail curves`: the learning curves of one or more phases.
pub fn curves(args: CurvesArgs) -> Result<()> {
    use sumo_gail::train::curves::{draw, TrainLog};
    let logs = args.logs.iter().map(|p| TrainLog::read(p)).collect::<Result<Vec<_>, _>>()?;
    let out = if args.out.extension().is_some_and(|e| e == "png") { args.out.with_extension("svg") } else { args.out.clone() };
    let png = out.with_extension("png");
    let inputs: Vec<(&str, &Path)> = args.logs.iter().map(|l| ("a training log", l.as_path())).collect();
    if let Some(refused) = sumo_gail::output::clashes(&[("--out", &out), ("--out's PNG", &png)], &inputs) {
        bail!(refused);
    }
    draw(&logs, &args.title, &out)?;
    let iterations: usize = logs.iter().map(|l| l.iterations().len()).sum();
    say!("learning curves of {iterations} iterations in {} log(s): {} and {}", logs.len(), out.display(), out.with_extension("png").display());
    Ok(())
}
