//! `ngsim_to_sumo`: the NGSIM US-101 -> SUMO pipeline.
// the terminal's printing macros (`say!`, `say_err!`): a closed pipe stops no command
#[macro_use]
extern crate sumo_gail;

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

mod convert;
mod generate;
mod net;

#[derive(Parser)]
#[command(name = "ngsim_to_sumo", version, about = "NGSIM US-101 trajectories -> SUMO network, demand, expert trajectories, demonstrations")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write the plain-XML sources of the US-101 network from the CAD centre lines (then run netconvert on them).
    Net {
        /// Folder with centerlines101.txt.
        #[arg(long, default_value = "sumo_nets/us101/geometry")]
        geometry: PathBuf,
        /// Folder for us101.nod.xml / .edg.xml / .con.xml / .netccfg.
        #[arg(long, default_value = "sumo_nets/us101")]
        out: PathBuf,
    },
    /// Convert NGSIM trajectory files into SUMO demand, expert-trajectory stores and .sumocfg files, per period.
    Convert(convert::ConvertArgs),
    /// Replay an expert-trajectory store in SUMO and extract the demonstration dataset (features, expert actions).
    Demos {
        /// The expert-trajectory store (expert-<period>.csv from `convert`).
        store: PathBuf,
        /// The network alone, as a .sumocfg at 0.1 s.
        #[arg(long, default_value = "sumo_nets/us101/us101.sumocfg")]
        network: PathBuf,
        /// Output path without extension: writes <out>.bin and <out>.json.
        #[arg(long)]
        out: PathBuf,
    },
    /// Make NGSIM-format data by running SUMO on the US-101 network (for tests and demos; not real NGSIM).
    Generate(generate::GenerateArgs),
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            say_err!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Net { geometry, out } => net::write_plain_xml(&geometry, &out),
        Command::Generate(args) => generate::generate(args),
        Command::Convert(args) => convert::run(args),
        Command::Demos { store, network, out } => {
            let started = std::time::Instant::now();
            let (bin, json) = (out.with_extension("bin"), out.with_extension("json"));
            if let Some(refused) = sumo_gail::output::clashes(&[("--out's .bin", &bin), ("--out's .json", &json)], &[("the store", &store), ("the --network", &network)]) {
                anyhow::bail!(refused);
            }
            let meta = sumo_gail::demonstrations::extract(&store, &network, &out)?;
            let seconds = started.elapsed().as_secs_f64();
            say!(
                "{} demonstration samples of {} cars from {} frames in {seconds:.1} s ({:.1} ms per frame) -> {}.bin/.json; skipped {} samples without {} frames of history, {} placements no lane could carry; {} expert actions outside the action box clipped into it",
                meta.records,
                meta.vehicles.len(),
                meta.frames,
                1000.0 * seconds / meta.frames.max(1) as f64,
                out.display(),
                meta.skipped_history,
                sumo_gail::demonstrations::HISTORY_FRAMES,
                meta.not_placed,
                meta.actions_clipped
            );
            Ok(())
        }
    }
}
