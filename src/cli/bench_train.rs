//! `sumo-gail bench --train`: a few adversarial training iterations at the
//! paper's two batch settings on the generated US-101 data, split into where
//! the time goes, next to the coupled step's rate for the same number of cars
//! measured in the same run.
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use sumo_gail::train::gail::{self, IterationLog};
use sumo_gail::train::TrainConfig;

/// The paper's two phases: (label, config, cars).
const SETTINGS: [(&str, &str, usize); 2] = [("phase 1: batch 10,000, 10 cars", "configs/psgail.toml", 10), ("phase 2: batch 40,000, 100 cars", "configs/psgail_finetune.toml", 100)];

/// Runs `iterations` iterations of each setting with `workers` rollout workers
/// on the data in `data` (`make ngsim-demo`'s out/us101); prints the split.
/// Returns the cars of each setting, for the coupled benchmark that follows.
pub fn bench_train(data: &Path, iterations: usize, workers: usize, extra: &[String]) -> Result<Vec<usize>> {
    let demos = data.join("demos-0750am-0805am");
    let store = data.join("expert-0750am-0805am.csv");
    for f in [demos.with_extension("bin"), store.clone()] {
        anyhow::ensure!(f.is_file(), "{} is missing (make ngsim-demo makes it)", f.display());
    }
    let absolute = |p: &Path| -> Result<PathBuf> { p.canonicalize().with_context(|| format!("'{}'", p.display())) };
    let overrides = |cars: usize| -> Result<Vec<String>> {
        let mut o = vec![
            format!("data.demonstrations=\"{}\"", absolute(&demos.with_extension("bin"))?.with_extension("").display()),
            format!("gail.scenes.expert_store=\"{}\"", absolute(&store)?.display()),
            format!("gail.iterations={iterations}"),
            format!("gail.agents={cars}"),
            format!("gail.max_agents={cars}"),
            "gail.checkpoint_every=0".into(),
            "gail.evaluation.every=0".into(),
        ];
        o.extend(extra.iter().cloned());
        Ok(o)
    };
    if !extra.is_empty() {
        say!("# with {}", extra.join(", "));
    }
    say!("# sumo-gail bench --train: {iterations} iterations per setting, {workers} rollout worker(s); seconds per iteration, the mean of all but the first (iteration: wall time between finished iterations; with workers the critic trains beside the next rollouts)");
    say!();
    say!("| setting | iteration | rollouts (wall) | scene start + priming | SUMO step | control | read + scene | features | policy + loop | transport + wait | critic scoring | GAE | value fit | TRPO gradient + CG | line search | critic training | agent-steps/s in rollouts |");
    say!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut cars = Vec::new();
    for (label, config, k) in SETTINGS {
        let config = TrainConfig::load_with(Path::new(config), &overrides(k)?)?;
        let out = std::env::temp_dir().join(format!("sumo-gail-bench-train-{}-{k}", std::process::id()));
        std::fs::create_dir_all(&out).with_context(|| format!("creating '{}'", out.display()))?;
        // wall time between finished iterations: the critic of one trains beside the next one's rollouts
        let mut finished = Vec::new();
        let (_, logs) = gail::train(&config, &out, None, workers, || false, |_| finished.push(std::time::Instant::now())).with_context(|| format!("training ({label})"))?;
        let _ = std::fs::remove_dir_all(&out);
        let walls: Vec<f64> = finished.windows(2).map(|w| (w[1] - w[0]).as_secs_f64()).collect();
        print_row(label, &logs, &walls);
        cars.push(k);
    }
    say!();
    say!("Episode parts are summed over the episodes and divided by the workers (they run side by side); transport + wait is the rest of the rollouts' wall time.");
    Ok(cars)
}

fn print_row(label: &str, logs: &[IterationLog], walls: &[f64]) {
    let timed: Vec<&IterationLog> = if logs.len() > 1 { logs[1..].iter().collect() } else { logs.iter().collect() };
    let n = timed.len().max(1) as f64;
    let mean = |f: &dyn Fn(&IterationLog) -> f64| timed.iter().map(|l| f(l)).sum::<f64>() / n;
    let per_worker = |f: &dyn Fn(&sumo_gail::train::rollout::RolloutTimings) -> f64| mean(&|l: &IterationLog| f(&l.split.episodes) / l.split.parallelism.max(1) as f64);
    let rollout = mean(&|l| l.rollout_seconds);
    let busy = per_worker(&|t| t.total);
    // the first iterations' gaps include starting the workers; with a single iteration there is none
    let iteration = if walls.is_empty() { mean(&|l| l.rollout_seconds + l.critic_seconds + l.policy_seconds) } else { walls.iter().sum::<f64>() / walls.len() as f64 };
    let samples = mean(&|l| l.samples as f64);
    say!(
        "| {label} | {iteration:.2} | {rollout:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} |",
        per_worker(&|t| t.start),
        per_worker(&|t| t.sumo),
        per_worker(&|t| t.control),
        per_worker(&|t| t.read),
        per_worker(&|t| t.features),
        per_worker(&|t| t.policy_and_loop),
        (rollout - busy).max(0.0),
        mean(&|l| l.split.scoring),
        mean(&|l| l.split.gae),
        mean(&|l| l.split.value_fit),
        mean(&|l| l.split.cg),
        mean(&|l| l.split.line_search),
        mean(&|l| l.split.critic),
        samples / rollout.max(1e-9)
    );
}
