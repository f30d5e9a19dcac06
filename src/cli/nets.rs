//! `sumo-gail nets random`: random highway scenarios (`sumo_gail::nets`),
//! each built by netconvert, with its demand and a .sumocfg.
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use sumo_gail::nets::{self, DemandLevel};

#[derive(Args)]
pub struct NetsArgs {
    #[command(subcommand)]
    command: NetsCommand,
}

#[derive(Subcommand)]
enum NetsCommand {
    /// Random highways: each seed a network of its own (2-6 lanes, curves, on- and off-ramps,
    /// loops, tapers, weaves, lane drops and gains, left exits, speed-limit changes) with demand.
    Random {
        /// The first seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// How many networks (seeds SEED, SEED+1, ...).
        #[arg(long, default_value_t = 1)]
        count: u64,
        #[arg(long, value_enum, default_value_t = DemandLevel::Moderate)]
        demand: DemandLevel,
        /// The folder: random-SEED.sumocfg, its .net.xml, .rou.xml and plain XML sources, summary.json.
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn nets(args: NetsArgs) -> Result<()> {
    let NetsCommand::Random { seed, count, demand, out } = args.command;
    anyhow::ensure!((1..=10_000).contains(&count), "--count {count}: from 1 to 10000 networks");
    let last = seed.checked_add(count - 1).context("--seed + --count passes 2^64")?;
    let mut made = Vec::new();
    for s in seed..=last {
        let g = nets::generate(s, demand, &out)?;
        say!("{}: {:.0} m, {} ({} demand, {:.0} veh/h, {:.0} % trucks), step {} s{}", g.sumocfg.display(), g.length_m, g.elements.join(", "), demand.name(), g.demand.vehicles_per_hour, 100.0 * g.demand.truck_share, g.step_length, if g.internal_links { "" } else { ", no internal links" });
        made.push(g);
    }
    let summary = out.join("summary.json");
    sumo_gail::output::write(&summary, (serde_json::to_string_pretty(&made)? + "\n").as_bytes()).with_context(|| format!("writing '{}'", summary.display()))?;
    Ok(())
}
