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
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        count: u64,
        #[arg(long, value_enum, default_value_t = DemandLevel::Moderate)]
        demand: DemandLevel,
        /// The folder: random-SEED.sumocfg, its .net.xml, .rou.xml and plain XML sources, summary.json.
        #[arg(long)]
        out: PathBuf,
    },
    /// Drivers on generated networks: every network x demand x controlled share x model as a
    /// sweep (each cell a SUMO run in its own process; `--resume`d when run again), then the
    /// tables by model, demand and network element (report.md).
    Check {
        /// How many networks per demand level.
        #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..))]
        networks: u64,
        /// The first network's seed. Seeds from 1000 are for measuring; below are the ones
        /// the drivers were developed on (the tests use some of them).
        #[arg(long, default_value_t = 1000)]
        first_seed: u64,
        /// The models, `name=spec` (a `--policy` spec), comma separated.
        #[arg(long, value_delimiter = ',', default_value = "idm-mobil=idm-mobil,shipped=route:safe:lateral:configs/policies/us101_rail_reactive.pt,raw=configs/policies/us101_rail_reactive.pt,envelopes-idm=route:safe:lateral:idm,envelopes-cv=route:safe:lateral:constant-velocity")]
        models: Vec<String>,
        /// The controlled shares, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "0.3,1")]
        fractions: Vec<f64>,
        #[arg(long, value_enum, value_delimiter = ',', default_value = "free,moderate,congested")]
        demands: Vec<DemandLevel>,
        /// Policy steps (0.1 s) per run.
        #[arg(long, default_value_t = 1500, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        steps: usize,
        /// Runs at once.
        #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        jobs: usize,
        /// The folder: nets/, plan.toml, sweep/ (the results), report.md.
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn nets(args: NetsArgs) -> Result<()> {
    match args.command {
        NetsCommand::Random { seed, count, demand, out } => random(seed, count, demand, &out),
        NetsCommand::Check { networks, first_seed, models, fractions, demands, steps, jobs, out } => check(&Check { networks, first_seed, models, fractions, demands, steps, jobs }, &out),
    }
}

fn random(seed: u64, count: u64, demand: DemandLevel, out: &std::path::Path) -> Result<()> {
    anyhow::ensure!((1..=10_000).contains(&count), "--count {count}: from 1 to 10000 networks");
    let last = seed.checked_add(count - 1).context("--seed + --count passes 2^64")?;
    let mut made = Vec::new();
    for s in seed..=last {
        let g = nets::generate(s, demand, out)?;
        say!("{}: {:.0} m, {} ({} demand, {:.0} veh/h, {:.0} % trucks), step {} s{}", g.sumocfg.display(), g.length_m, g.elements.join(", "), demand.name(), g.demand.vehicles_per_hour, 100.0 * g.demand.truck_share, g.step_length, if g.internal_links { "" } else { ", no internal links" });
        made.push(g);
    }
    let summary = out.join("summary.json");
    sumo_gail::output::write(&summary, (serde_json::to_string_pretty(&made)? + "\n").as_bytes()).with_context(|| format!("writing '{}'", summary.display()))?;
    Ok(())
}

/// What a check runs.
struct Check {
    networks: u64,
    first_seed: u64,
    models: Vec<String>,
    fractions: Vec<f64>,
    demands: Vec<DemandLevel>,
    steps: usize,
    jobs: usize,
}

fn check(c: &Check, out: &std::path::Path) -> Result<()> {
    use sumo_gail::sweep::networks::{self, CheckModel, CheckNetwork};
    anyhow::ensure!(c.fractions.iter().all(|f| (0.0..=1.0).contains(f)), "--fractions: each a share from 0 to 1");
    let models: Vec<CheckModel> = c.models.iter().map(|m| match m.split_once('=') {
        Some((name, driver)) => CheckModel { name: name.into(), driver: driver.into() },
        None => CheckModel { name: m.clone(), driver: m.clone() },
    }).collect();
    let mut list = Vec::new();
    for &demand in &c.demands {
        for seed in c.first_seed..c.first_seed.saturating_add(c.networks) {
            let g = nets::generate(seed, demand, &out.join("nets").join(demand.name()))?;
            list.push(CheckNetwork { name: format!("{}-{seed}", demand.name()), sumocfg: g.sumocfg, demand: demand.name().into(), elements: g.elements.iter().map(|e| e.to_string()).collect() });
        }
    }
    let write = |name: &str, text: &str| sumo_gail::output::write(&out.join(name), text.as_bytes()).with_context(|| format!("writing '{}'", out.join(name).display()));
    write("networks.json", &(serde_json::to_string_pretty(&list)? + "\n"))?;
    write("plan.toml", &networks::plan("networks-check", &models, &list, &c.fractions, c.steps))?;
    say!("{} networks x {} shares x {} models: {} runs", list.len(), c.fractions.len(), models.len(), list.len() * c.fractions.len() * models.len());
    let status = std::process::Command::new(std::env::current_exe()?)
        .arg("sweep").arg(out.join("plan.toml")).arg("--out").arg(out.join("sweep")).arg("--jobs").arg(c.jobs.to_string()).arg("--retry-failed")
        .status().context("running the sweep")?;
    anyhow::ensure!(status.success(), "the check's sweep stopped ({status}); run the check again to resume it");
    let (records, _) = sumo_gail::sweep::results::read_existing(&out.join("sweep/results.jsonl"))?;
    let text = format!("# Networks check\n\n{} generated networks (seeds {}-{} at each demand level: {}), {} policy steps each, controlled shares {:?}.\n{}", list.len(), c.first_seed, c.first_seed + c.networks.max(1) - 1, c.demands.iter().map(|d| d.name()).collect::<Vec<_>>().join(", "), c.steps, c.fractions, networks::report(&records, &list));
    write("report.md", &text)?;
    say_part!("{text}");
    Ok(())
}
