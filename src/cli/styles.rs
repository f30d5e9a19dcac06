//! `sumo-gail styles`: the driving-styles experiment (issue 16). `styles demos`
//! drives the oval's experts and writes the training and validation
//! demonstrations with a summary per style.
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use sumo_gail::style_demos::{generate, StyleDemoConfig};

#[derive(Args)]
pub struct StylesArgs {
    #[command(subcommand)]
    command: StylesCommand,
}

#[derive(Subcommand)]
enum StylesCommand {
    /// Drive the oval's experts (four styles of IDM + MOBIL) and write demonstrations: OUT/styles-train.{bin,json}, OUT/styles-validation.{bin,json}, OUT/styles-summary.json.
    Demos {
        #[arg(long)]
        out: PathBuf,
        /// The oval with its experts.
        #[arg(long, default_value = "sumo_nets/oval/oval.sumocfg")]
        config: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Training demonstrations.
        #[arg(long, default_value_t = 960)]
        train: usize,
        /// Validation demonstrations.
        #[arg(long, default_value_t = 480)]
        validation: usize,
        /// 0.1 s steps per demonstration.
        #[arg(long, default_value_t = 50)]
        length: usize,
        /// 0.1 s steps the experts drive before recording.
        #[arg(long, default_value_t = 600)]
        warmup: usize,
    },
}

pub fn styles(args: StylesArgs) -> Result<()> {
    match args.command {
        StylesCommand::Demos { out, config, seed, train, validation, length, warmup } => {
            anyhow::ensure!(train >= 1 && validation >= 1 && length >= 1, "--train, --validation and --length must be 1 or more");
            let c = StyleDemoConfig { sumocfg: config, seed, warmup_steps: warmup, train, validation, length };
            let report = generate(&c, &out).with_context(|| format!("the style demonstrations from '{}'", c.sumocfg.display()))?;
            println!("{} cars, {:.0} s simulated: {train} training and {validation} validation demonstrations of {length} steps in {}", report.cars, report.simulated_seconds, out.display());
            println!("  {:<11} {:>6} {:>11} {:>16} {:>11}", "style", "demos", "speed m/s", "following gap s", "|accel|");
            for (style, s) in &report.train {
                println!("  {:<11} {:>6} {:>11.2} {:>16.2} {:>11.3}", style, s.demonstrations, s.mean_speed, s.following_time_gap, s.mean_accel_abs);
            }
            Ok(())
        }
    }
}
