//! `ngsim_to_sumo`: the NGSIM US-101 -> SUMO pipeline.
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
    /// Make NGSIM-format data by running SUMO on the US-101 network (for tests and demos; not real NGSIM).
    Generate(generate::GenerateArgs),
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Net { geometry, out } => net::write_plain_xml(&geometry, &out),
        Command::Generate(args) => generate::generate(args),
        Command::Convert(args) => convert::run(args),
    }
}
