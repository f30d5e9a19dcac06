//! Command-line front end (binary only): argument parsing and the commands.
use anyhow::Result;
use clap::{Parser, Subcommand};

mod bench;
mod fcd;
mod run;
mod train;

#[derive(Parser)]
#[command(name = "sumo-gail", version, about = "Learned human drivers inside SUMO: drop them into a scenario, benchmark the coupling")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a SUMO scenario closed-loop with some or all vehicles driven by a controller.
    Run(run::RunArgs),
    /// Measure coupled agent-steps per second against SUMO stepping alone, in one run.
    Bench(bench::BenchArgs),
    /// Train a driving policy from demonstrations (see configs/).
    Train(train::TrainArgs),
    /// A rollout worker process of `train --workers N` (started by the trainer, not by hand).
    #[command(hide = true)]
    RolloutWorker {
        #[arg(long)]
        config: std::path::PathBuf,
    },
}

pub fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Run(args) => run::run(args),
        Command::Bench(args) => bench::bench(args),
        Command::Train(args) => train::train(args),
        Command::RolloutWorker { config } => train::rollout_worker(config),
    }
}
