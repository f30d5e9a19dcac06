//! `sumo-gail train`: a policy from demonstrations.
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::train::{bc, TrainConfig};

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Training config (TOML; see configs/).
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder: policy.pt and train_log.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many seconds (the policy so far is written).
    #[arg(long)]
    pub max_wall_time: Option<f64>,
    #[arg(long)]
    pub quiet: bool,
}

pub fn train(args: TrainArgs) -> Result<()> {
    let config = TrainConfig::load(&args.config)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let log_path = args.out.join("train_log.csv");
    let mut log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    writeln!(log, "epoch,samples,train_nll,holdout_nll,seconds")?;
    let limit = args.max_wall_time.map(Duration::from_secs_f64);
    let (policy, lines) = match config.method.as_str() {
        "bc" => {
            let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(config.bc.epochs as u64) };
            bar.set_style(ProgressStyle::with_template("{bar:40} epoch {pos}/{len} {msg}").expect("valid template"));
            let result = bc::train(&config, limit, |l| {
                let _ = writeln!(log, "{},{},{:.5},{:.5},{:.2}", l.epoch, l.samples, l.train_nll, l.holdout_nll, l.seconds);
                bar.set_position(l.epoch as u64);
                bar.set_message(format!("held-out NLL {:.4}", l.holdout_nll));
            })?;
            bar.finish_and_clear();
            result
        }
        other => bail!("{}: method '{other}' is not available yet (bc is)", args.config.display()),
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
