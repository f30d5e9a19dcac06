//! `sumo-gail train`: a policy from demonstrations.
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::train::{bc, gail, TrainConfig};

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Training config (TOML; see configs/).
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder: policy.pt and train_log.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from this policy file (a checkpoint or a finished run; e.g. the
    /// fine-tuning phase of PS-GAIL resumes the first phase's policy).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Rollout worker processes (each owns one SUMO simulation); 0 or 1 runs rollouts in this process.
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
    /// Stop after this many seconds (the policy so far is written).
    #[arg(long)]
    pub max_wall_time: Option<f64>,
    #[arg(long)]
    pub quiet: bool,
}

/// `sumo-gail rollout-worker`: the child process side of `train --workers`.
pub fn rollout_worker(config: PathBuf) -> Result<()> {
    let config = TrainConfig::load(&config)?;
    sumo_gail::train::rollout::serve(&config)?;
    Ok(())
}

pub fn train(args: TrainArgs) -> Result<()> {
    let config = TrainConfig::load(&args.config)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let log_path = args.out.join("train_log.csv");
    let mut log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let limit = args.max_wall_time.map(Duration::from_secs_f64);
    let (policy, lines) = match config.method.as_str() {
        "bc" => {
            writeln!(log, "epoch,samples,train_nll,holdout_nll,seconds")?;
            let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(config.bc.epochs as u64) };
            bar.set_style(ProgressStyle::with_template("{bar:40} epoch {pos}/{len} {msg}").expect("valid template"));
            let result = bc::train(&config, args.resume.as_deref(), limit, |l| {
                let _ = writeln!(log, "{},{},{:.5},{:.5},{:.2}", l.epoch, l.samples, l.train_nll, l.holdout_nll, l.seconds);
                bar.set_position(l.epoch as u64);
                bar.set_message(format!("held-out NLL {:.4}", l.holdout_nll));
            })?;
            bar.finish_and_clear();
            result
        }
        "gail" | "ps-gail" | "rail" => {
            let iterations = config.gail.as_ref().map_or(0, |g| g.iterations);
            let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(iterations as u64) };
            bar.set_style(ProgressStyle::with_template("{bar:40} iteration {pos}/{len} {msg}").expect("valid template"));
            writeln!(log, "iteration,samples,agents,rollout_s,critic_s,policy_s,critic_loss,kl,mean_reward,collision_rate,off_road_rate,hard_brake_rate,position_error")?;
            let result = gail::train(&config, &args.out, args.resume.as_deref(), args.workers, limit, |l| {
                let _ = writeln!(
                    log,
                    "{},{},{},{:.3},{:.3},{:.3},{:.5},{:.6},{:.4},{:.5},{:.5},{:.5},{:.3}",
                    l.iteration, l.samples, l.agents, l.rollout_seconds, l.critic_seconds, l.policy_seconds, l.critic_loss, l.kl, l.mean_reward, l.collision_rate, l.off_road_rate, l.hard_brake_rate, l.position_error
                );
                bar.set_position(l.iteration as u64);
                bar.set_message(format!("reward {:.3} kl {:.4}", l.mean_reward, l.kl));
            })?;
            bar.finish_and_clear();
            let (policy, lines) = result;
            let path = args.out.join("policy.pt");
            policy.save(&path)?;
            let last = lines.last().map(|l| l.iteration).unwrap_or(0);
            println!("sumo-gail train ({}): {last} iterations; policy {}", config.method, path.display());
            return Ok(());
        }
        other => bail!("{}: unknown method '{other}' (bc, gail, ps-gail, rail)", args.config.display()),
    };
    let path = args.out.join("policy.pt");
    policy.save(&path)?;
    let (first, last) = (&lines[0], lines.last().expect("a log line"));
    println!(
        "sumo-gail train ({}): {} epochs in {:.1} s, held-out NLL {:.4} -> {:.4}; policy {}",
        config.method,
        last.epoch,
        last.seconds,
        first.holdout_nll,
        last.holdout_nll,
        path.display()
    );
    Ok(())
}
