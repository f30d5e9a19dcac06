//! `sumo-gail eval --styles DIR`: the driving-styles experiment's models
//! take the oval's cars over where their validation demonstrations end
//! (`evaluation::styles`); writes OUT/styles-eval.json, OUT/styles-eval.csv,
//! OUT/summary.md and the figure OUT/rmse_speed_position.{svg,png}.
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::control::Style;
use sumo_gail::evaluation::figures::speed_and_position_chart;
use sumo_gail::evaluation::styles::{expert_truth, plan, report, run_model, style_recovery, StyleData, StyleEvalConfig, StyleModel, StyleRecovery};
use sumo_gail::evaluation::{ModelReport, SceneResults};

use super::eval::{label_and_spec, EvalArgs};
use super::interrupt::Interrupt;

/// The horizons the summary's table shows, s (the longest is the run's).
const TABLE_HORIZONS: [f64; 4] = [1.0, 2.0, 5.0, 10.0];

struct Evaluated {
    label: String,
    kind: &'static str,
    report: ModelReport,
    recovery: Option<StyleRecovery>,
}

pub fn eval_styles(args: &EvalArgs, dir: &Path) -> Result<u8> {
    let started = Instant::now();
    let data = StyleData::open(dir).with_context(|| format!("--styles '{}'", dir.display()))?;
    let config = StyleEvalConfig { horizon: (args.horizon / 0.1).round() as usize, rollouts: args.takeovers, per_episode: args.takeovers_at_once, stochastic: args.stochastic, bootstrap: args.bootstrap };
    config.validate().map_err(anyhow::Error::msg)?;
    let mut models = Vec::new();
    for entry in &args.models {
        let (label, spec) = label_and_spec(entry);
        anyhow::ensure!(models.iter().all(|(l, _)| *l != label), "--models: two models are named '{label}' (name them apart with label=file)");
        let model = StyleModel::load(Path::new(&spec)).with_context(|| format!("--models: '{spec}'"))?;
        models.push((label, model));
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating '{}'", args.out.display()))?;
    // a worker (--styles-part) writes its part under its parent's lock
    let _lock = if args.styles_part.is_none() { Some(sumo_gail::output::lock_folder(&args.out, ".sumo-gail.lock")?) } else { None };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    anyhow::ensure!((1..=cores).contains(&args.workers), "--workers {}: this machine has {cores} cores, and each worker runs one SUMO on one of them", args.workers);
    let interrupt = Interrupt::install()?;
    let stop = || interrupt.requested().is_some();
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new((models.len() * config.rollouts) as u64) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} takeovers  eta {eta}  {msg}").expect("a valid template"));
    let results = if args.workers > 1 && args.styles_part.is_none() {
        in_workers(args, models.len(), &bar)?
    } else {
        let episodes = plan(&data.validation, config.per_episode, config.rollouts);
        let sumocfg = &data.report.sumocfg;
        let (mut env, _) = sumo_gail::style_demos::open_oval(sumocfg, data.report.seed).with_context(|| format!("the oval '{}' (from {}/styles-summary.json)", sumocfg.display(), dir.display()))?;
        let until = data.validation.iter().map(|d| d.last_time).fold(0.0, f64::max) + args.horizon + 0.5;
        let truth = expert_truth(&mut env, data.report.seed, until).context("the experts' own run of the oval")?;
        let mut results = Vec::new();
        for (label, model) in &models {
            bar.set_message(label.clone());
            results.push(run_model(&mut env, &data, &truth, &episodes, model, &config, &mut |n| bar.inc(n as u64), &stop).with_context(|| format!("model '{label}'"))?);
            if stop() {
                break;
            }
        }
        results
    };
    bar.finish_and_clear();
    if let Some(part) = &args.styles_part {
        let text = serde_json::to_string(&results).expect("results serialise");
        return sumo_gail::output::write(part, text.as_bytes()).with_context(|| format!("writing '{}'", part.display())).map(|_| 0);
    }
    let evaluated: Vec<Evaluated> = models.iter().zip(results).map(|((label, model), results)| Evaluated { label: label.clone(), kind: model.kind(), report: report(label, results, &config, data.report.seed), recovery: style_recovery(model, &data) }).collect();
    let interrupted = interrupt.requested();
    let seconds = started.elapsed().as_secs_f64();
    write_outputs(args, &evaluated, &config, seconds, interrupted.is_some())?;
    say_part!("{}", summary(&evaluated, &config, seconds));
    if let Some(signal) = interrupted {
        say_err!("{}: stopped early; the outputs hold the takeovers finished (see the counts)", signal.name());
        return Ok(signal.exit_code());
    }
    Ok(0)
}

/// Runs the models in `args.workers` processes (models dealt round-robin,
/// each process with its own SUMO), each writing its models' raw results;
/// returns them in the models' order. A worker that fails fails the run,
/// with its last words.
fn in_workers(args: &EvalArgs, count: usize, bar: &ProgressBar) -> Result<Vec<SceneResults>> {
    let exe = std::env::current_exe().context("this program's path (to start the workers)")?;
    let workers = args.workers.min(count).max(1);
    let mut children = Vec::new();
    for w in 0..workers {
        let mine: Vec<usize> = (w..count).step_by(workers).collect();
        let part = args.out.join(format!(".styles-part-{w}.json"));
        let models: Vec<String> = mine.iter().map(|&i| args.models[i].clone()).collect();
        let mut command = std::process::Command::new(&exe);
        command.arg("eval").arg("--styles").arg(args.styles.as_deref().expect("--styles")).arg("--models").arg(models.join(","));
        command.args(["--takeovers", &args.takeovers.to_string(), "--takeovers-at-once", &args.takeovers_at_once.to_string(), "--horizon", &args.horizon.to_string(), "--bootstrap", &args.bootstrap.to_string(), "--quiet", "--workers", "1"]);
        if args.stochastic {
            command.arg("--stochastic");
        }
        command.arg("--out").arg(&args.out).arg("--styles-part").arg(&part).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped());
        let child = command.spawn().with_context(|| format!("starting a worker ({})", exe.display()))?;
        children.push((mine, part, child));
    }
    bar.set_message(format!("{workers} workers"));
    let mut results: Vec<Option<SceneResults>> = (0..count).map(|_| None).collect();
    for (mine, part, child) in children {
        let output = child.wait_with_output().context("waiting for a worker")?;
        let stderr = String::from_utf8_lossy(&output.stderr);
        anyhow::ensure!(output.status.success(), "an evaluation worker ({}) failed ({}): {}", mine.iter().map(|&i| args.models[i].as_str()).collect::<Vec<_>>().join(", "), output.status, stderr.lines().rev().take(5).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n"));
        let text = std::fs::read_to_string(&part).with_context(|| format!("reading '{}'", part.display()))?;
        let _ = std::fs::remove_file(&part);
        let parts: Vec<SceneResults> = serde_json::from_str(&text).with_context(|| format!("'{}'", part.display()))?;
        anyhow::ensure!(parts.len() == mine.len(), "a worker answered {} models for {}", parts.len(), mine.len());
        for (i, r) in mine.into_iter().zip(parts) {
            bar.inc(args.takeovers as u64);
            results[i] = Some(r);
        }
    }
    Ok(results.into_iter().map(|r| r.expect("every model answered")).collect())
}

/// The RMSE row nearest `seconds` (None past the horizon).
fn at(report: &ModelReport, seconds: f64) -> Option<&sumo_gail::evaluation::HorizonRow> {
    report.horizons.iter().find(|h| (h.horizon - seconds).abs() < 0.05)
}

/// The Markdown summary: RMSE of speed and position at 1, 2, 5, 10 s and
/// the horizon, the emergent rates, and each model's style recovery.
fn summary(models: &[Evaluated], config: &StyleEvalConfig, seconds: f64) -> String {
    let longest = config.horizon as f64 * 0.1;
    let horizons: Vec<f64> = TABLE_HORIZONS.iter().copied().filter(|h| *h < longest - 0.05).chain([longest]).collect();
    let heads: Vec<String> = horizons.iter().map(|h| format!("{h:.0} s")).collect();
    let mut s = String::new();
    let _ = writeln!(s, "\n| model | takeovers | RMSE speed [m/s] at {} | RMSE position [m] at {} | off road / step | collision / step | cars collided | style recovery |", heads.join(" / "), heads.join(" / "));
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for m in models {
        let cell = |f: &dyn Fn(&sumo_gail::evaluation::HorizonRow) -> f64| horizons.iter().map(|h| at(&m.report, *h).map_or("-".to_string(), |r| format!("{:.2}", f(r)))).collect::<Vec<_>>().join(" / ");
        let e = &m.report.emergent;
        let recovery = m.recovery.as_ref().map_or("- (no code)".to_string(), |r| format!("{:.1} %", 100.0 * r.accuracy));
        let _ = writeln!(s, "| {} ({}) | {} | {} | {} | {:.4} | {:.4} | {:.1} % | {} |", m.label, m.kind, m.report.rollouts, cell(&|r| r.speed_rmse.value), cell(&|r| r.position_rmse.value), e.off_road_rate, e.collision_rate, 100.0 * e.collided_share, recovery);
    }
    for m in models {
        if let Some(r) = &m.recovery {
            let _ = writeln!(s, "\n{} ({}): style recovered from the code (rows true, columns predicted: {})", m.label, m.kind, Style::ALL.map(Style::name).join(", "));
            for (style, row) in Style::ALL.iter().zip(r.confusion) {
                let _ = writeln!(s, "    {:<11}{}", style.name(), row.map(|c| format!("{c:>6}")).join(""));
            }
        }
    }
    let _ = writeln!(s, "\n{} models, {} takeovers each of {longest:.0} s, {} at once, in {seconds:.0} s", models.len(), config.rollouts, config.per_episode);
    s
}

fn write_outputs(args: &EvalArgs, models: &[Evaluated], config: &StyleEvalConfig, seconds: f64, interrupted: bool) -> Result<()> {
    let out = &args.out;
    let json = serde_json::json!({
        "styles": args.styles.as_deref().unwrap_or(Path::new("")).display().to_string(),
        "horizon_steps": config.horizon,
        "takeovers": config.rollouts,
        "takeovers_at_once": config.per_episode,
        "stochastic": config.stochastic,
        "interrupted": interrupted,
        "wall_seconds": seconds,
        "models": models.iter().map(|m| serde_json::json!({ "label": m.label, "kind": m.kind, "report": m.report, "style_recovery": m.recovery })).collect::<Vec<_>>(),
    });
    let write = |name: &str, text: String| {
        let path = out.join(name);
        sumo_gail::output::write(&path, text.as_bytes()).with_context(|| format!("writing '{}'", path.display()))
    };
    write("styles-eval.json", serde_json::to_string_pretty(&json).expect("serialises") + "\n")?;
    let mut csv = String::from("model,kind,horizon_s,speed_rmse,speed_low,speed_high,position_rmse,position_low,position_high,samples\n");
    for m in models {
        for h in &m.report.horizons {
            let _ = writeln!(csv, "{},{},{:.1},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}", m.label, m.kind, h.horizon, h.speed_rmse.value, h.speed_rmse.low, h.speed_rmse.high, h.position_rmse.value, h.position_rmse.low, h.position_rmse.high, h.samples);
        }
    }
    write("styles-eval.csv", csv)?;
    write("summary.md", summary(models, config, seconds))?;
    let reports: Vec<ModelReport> = models.iter().map(|m| m.report.clone()).collect();
    let path = out.join("rmse_speed_position.svg");
    speed_and_position_chart(&reports, &path).with_context(|| format!("drawing '{}'", path.display()))
}
