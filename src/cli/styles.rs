//! `sumo-gail styles`: the driving-styles experiment (issue 16). `styles demos`
//! drives the oval's experts and writes the training and validation
//! demonstrations with a summary per style.
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use sumo_gail::control::Style;
use sumo_gail::evaluation::styles::nearest_centroid;
use sumo_gail::style_demos::{generate, StyleDemoConfig};
use sumo_gail::train::vae::{demonstration_sequences, DriverVae, VaeConfig};
use tch::{Kind, Tensor};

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
    /// Train the VAE driver baseline on DIR/styles-train and report its validation bound and how
    /// well its code recovers the style (a nearest-centroid classifier, codes of the training
    /// demonstrations to the validation ones).
    Vae {
        /// The folder `styles demos` wrote.
        #[arg(long)]
        demos: PathBuf,
        #[arg(long, default_value_t = 40)]
        epochs: usize,
        #[arg(long, default_value_t = 64)]
        batch: i64,
        #[arg(long, default_value_t = 1)]
        seed: i64,
        /// Weight of the code's KL divergence in the bound (1: the ELBO; less keeps more of the
        /// demonstration in the code).
        #[arg(long, default_value_t = 1.0)]
        kl_weight: f64,
        /// Write the trained VAE driver here (what `sumo-gail eval --styles` loads).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

pub fn styles(args: StylesArgs) -> Result<()> {
    match args.command {
        StylesCommand::Demos { out, config, seed, train, validation, length, warmup } => {
            anyhow::ensure!(train >= 1 && validation >= 1 && length >= 1, "--train, --validation and --length must be 1 or more");
            let c = StyleDemoConfig { sumocfg: config, seed, warmup_steps: warmup, train, validation, length };
            let report = generate(&c, &out).with_context(|| format!("the style demonstrations from '{}'", c.sumocfg.display()))?;
            say!("{} cars, {:.0} s simulated: {train} training and {validation} validation demonstrations of {length} steps in {}", report.cars, report.simulated_seconds, out.display());
            say!("  {:<11} {:>6} {:>11} {:>16} {:>11}", "style", "demos", "speed m/s", "following gap s", "|accel|");
            for (style, s) in &report.train {
                say!("  {:<11} {:>6} {:>11.2} {:>16.2} {:>11.3}", style, s.demonstrations, s.mean_speed, s.following_time_gap, s.mean_accel_abs);
            }
            Ok(())
        }
        StylesCommand::Vae { demos, epochs, batch, seed, kl_weight, out } => vae(&demos, epochs, batch, seed, kl_weight, out.as_deref()),
    }
}

fn vae(dir: &std::path::Path, epochs: usize, batch: i64, seed: i64, kl_weight: f64, out: Option<&std::path::Path>) -> Result<()> {
    anyhow::ensure!(epochs >= 1 && batch >= 1, "--epochs and --batch must be 1 or more");
    anyhow::ensure!(kl_weight.is_finite() && kl_weight >= 0.0, "--kl-weight must be 0 or more");
    if let Some(path) = out {
        let inputs = ["styles-train.bin", "styles-train.json", "styles-validation.bin", "styles-validation.json"].map(|n| dir.join(n));
        let inputs: Vec<(&str, &std::path::Path)> = inputs.iter().map(|p| ("a demonstrations file", p.as_path())).collect();
        if let Some(refused) = sumo_gail::output::clashes(&[("--out", path)], &inputs) {
            anyhow::bail!(refused);
        }
    }
    let load = |name: &str| demonstration_sequences(&dir.join(name)).with_context(|| format!("the demonstrations '{}'", dir.join(name).display()));
    let (train_obs, train_actions, train_ids) = load("styles-train")?;
    let (val_obs, val_actions, val_ids) = load("styles-validation")?;
    let mut vae = DriverVae::for_features(VaeConfig { kl_weight, ..VaeConfig::default() }, &train_obs, seed)?;
    let started = std::time::Instant::now();
    let before = vae.bound(&val_obs, &val_actions);
    let n = train_obs.size()[0];
    for epoch in 1..=epochs {
        let order = Tensor::randperm(n, (Kind::Int64, tch::Device::Cpu));
        let mut start = 0;
        while start < n {
            let take = order.narrow(0, start, batch.min(n - start));
            vae.train_step(&train_obs.index_select(0, &take), &train_actions.index_select(0, &take));
            start += batch;
        }
        if epoch % 10 == 0 || epoch == epochs {
            let b = vae.bound(&val_obs, &val_actions);
            say!("epoch {epoch:>4}: validation NLL {:.3} nats a step, KL {:.4}", b.nll, b.kl);
        }
    }
    let after = vae.bound(&val_obs, &val_actions);
    let labelled = |codes: &Tensor, ids: &[String]| -> Result<Vec<(Vec<f64>, Style)>> {
        ids.iter().enumerate().map(|(i, id)| Ok((Vec::<f64>::from(&codes.get(i as i64).to_kind(Kind::Double)), Style::of_id(id).with_context(|| format!("'{id}' names no style"))?))).collect()
    };
    let recovery = nearest_centroid(&labelled(&vae.code(&train_obs, &train_actions), &train_ids)?, &labelled(&vae.code(&val_obs, &val_actions), &val_ids)?);
    say!("VAE: validation NLL {:.3} -> {:.3} nats a step in {epochs} epochs ({:.0} s); its code recovers the style of {:.1} % of the validation demonstrations", before.nll, after.nll, started.elapsed().as_secs_f64(), 100.0 * recovery.accuracy);
    say!("  confusion (rows true, columns predicted): {}", Style::ALL.map(Style::name).join(", "));
    for (style, row) in Style::ALL.iter().zip(recovery.confusion) {
        say!("  {:<11} {}", style.name(), row.map(|c| format!("{c:>5}")).join(""));
    }
    if let Some(path) = out {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).with_context(|| format!("creating '{}'", parent.display()))?;
        }
        vae.save(path).with_context(|| format!("writing the VAE driver '{}'", path.display()))?;
        say!("  VAE driver written to {}", path.display());
    }
    Ok(())
}
