//! `ngsim_to_sumo convert`: NGSIM trajectory files -> per period a SUMO demand
//! file, an expert-trajectory store and a .sumocfg, plus a summary.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use sumo_gail::env::road_of_network;
use sumo_gail::ngsim::convert::{convert, ExpertTrack, Summary};
use sumo_gail::ngsim::demand::write_demand;
use sumo_gail::ngsim::expert::write_store;
use sumo_gail::ngsim::rts::RtsParams;
use sumo_gail::ngsim::smoothing::Smoother;
use sumo_gail::ngsim::us101::PERIODS;

#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// NGSIM trajectory files, in either published layout (detected per file).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The US-101 network.
    #[arg(long, default_value = "sumo_nets/us101/us101.net.xml")]
    pub net: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// How positions are smoothed: `rts` (the model-based smoother) or `sema`
    /// (the symmetric moving average of published pipelines, for comparison).
    #[arg(long, value_enum, default_value_t = SmootherChoice::Rts)]
    pub smoother: SmootherChoice,
    /// The RTS smoother's measurement noise: standard deviation of a position, m.
    #[arg(long, default_value_t = RtsParams::default().position_sigma)]
    pub position_sigma: f64,
    /// The RTS smoother's jerk spectral density, m^2/s^5 (higher: accelerations change faster).
    #[arg(long, default_value_t = RtsParams::default().jerk_density)]
    pub jerk_density: f64,
    /// The RTS smoother's turn-rate change spectral density, rad^2/s^3 (higher: turns start and end faster).
    #[arg(long, default_value_t = RtsParams::default().turn_density)]
    pub turn_density: f64,
    /// The RTS smoother's model of the tracker's wandering sideways error: its
    /// standard deviation, m (0: position errors are white).
    #[arg(long, default_value_t = RtsParams::default().sideways_sigma)]
    pub sideways_sigma: f64,
    /// The correlation time of that error, s.
    #[arg(long, default_value_t = RtsParams::default().sideways_seconds)]
    pub sideways_seconds: f64,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum SmootherChoice {
    Rts,
    Sema,
}

impl ConvertArgs {
    /// The smoother asked for, its numbers validated.
    fn smoother(&self) -> Result<Smoother> {
        Ok(match self.smoother {
            SmootherChoice::Sema => Smoother::Sema,
            SmootherChoice::Rts => {
                let params = RtsParams {
                    position_sigma: self.position_sigma,
                    jerk_density: self.jerk_density,
                    turn_density: self.turn_density,
                    sideways_sigma: self.sideways_sigma,
                    sideways_seconds: self.sideways_seconds,
                    ..RtsParams::default()
                };
                params.validate().map_err(anyhow::Error::msg)?;
                Smoother::Rts(params)
            }
        })
    }
}

/// Every file convert may write into --out (each period's store, routes and
/// .sumocfg, the summary): none may be one of its inputs.
fn check_outputs(args: &ConvertArgs) -> Result<()> {
    let mut outputs = vec![args.out.join("summary.json")];
    for (label, _) in PERIODS.iter() {
        outputs.extend([format!("expert-{label}.csv"), format!("us101-{label}.rou.xml"), format!("us101-{label}.sumocfg")].map(|n| args.out.join(n)));
    }
    let outputs: Vec<(&str, &Path)> = outputs.iter().map(|p| ("an output in --out", p.as_path())).collect();
    let mut inputs: Vec<(&str, &Path)> = args.files.iter().map(|f| ("an NGSIM file to convert", f.as_path())).collect();
    inputs.push(("the --net", &args.net));
    match sumo_gail::output::clashes(&outputs, &inputs) {
        Some(refused) => anyhow::bail!(refused),
        None => Ok(()),
    }
}

pub fn run(args: ConvertArgs) -> Result<()> {
    let started = Instant::now();
    check_outputs(&args)?;
    let road = road_of_network(&args.net).with_context(|| format!("reading the network {}", args.net.display()))?;
    let smoother = args.smoother()?;
    let (tracks, summary) = convert(&args.files, &road, &smoother)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    // The .sumocfg names the network relative to itself where it can, so the
    // output folder can move with the network (as in a repository).
    let net = relative_to(&args.net.canonicalize()?, &args.out.canonicalize()?);
    let mut written = Vec::new();
    for (period, (label, _)) in PERIODS.iter().enumerate() {
        let in_period: Vec<&ExpertTrack> = tracks.iter().filter(|t| t.period == period).collect();
        if in_period.is_empty() {
            continue;
        }
        let store = args.out.join(format!("expert-{label}.csv"));
        let rows = write_store(&store, &in_period, &road)?;
        let name = format!("us101-{label}");
        let counts = write_demand(&args.out, &name, &net, &in_period, &road)?;
        written.push((label, counts, rows));
    }
    let summary_path = args.out.join("summary.json");
    sumo_gail::output::write(&summary_path, (serde_json::to_string_pretty(&summary)? + "\n").as_bytes()).with_context(|| format!("writing {}", summary_path.display()))?;
    print_summary(&summary, started.elapsed().as_secs_f64());
    for (label, c, rows) in written {
        say!(
            "  period {label}: {} vehicles in us101-{label}.rou.xml ({} departures clamped onto their lane, {} tracks never on a lane left out), {rows} rows in expert-{label}.csv",
            c.vehicles, c.departures_clamped, c.tracks_off_network
        );
    }
    Ok(())
}

/// `target` as seen from folder `base` (both absolute): "../../x/y" style.
fn relative_to(target: &std::path::Path, base: &std::path::Path) -> PathBuf {
    let (t, b): (Vec<_>, Vec<_>) = (target.components().collect(), base.components().collect());
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

fn print_summary(s: &Summary, seconds: f64) {
    say!("ngsim_to_sumo convert: {} file(s) in {seconds:.1} s", s.files.len());
    say!("  rows read {}, kept {} (other locations {}, outside the study area {}, outside the periods {})", s.rows_read, s.rows_kept, s.rows_other_location, s.rows_outside_area, s.rows_outside_periods);
    say!("  vehicles read {}, kept {}; background only: {} trucks, {} motorcycles", s.vehicles_read, s.vehicles_kept, s.trucks, s.motorcycles);
    say!("  samples {} (interpolated {}, off the network {})", s.samples, s.samples_interpolated, s.samples_off_network);
    say!(
        "  frames without a row: {} in short holes (interpolated), {} in holes too long to fill (not made up: tracks split there); rows dropped {} (tracks without any position)",
        s.frames_missing, s.frames_in_long_gaps, s.rows_dropped
    );
    say!(
        "  repairs: duplicated frames {}, missing positions {}, jumps {}, tracks split at long gaps {}, tracks without any position {}; missing Lane_ID {}, missing v_Vel {}",
        s.duplicated_frames, s.missing_positions, s.jumps_repaired, s.tracks_split, s.tracks_without_positions, s.missing_lane_ids, s.missing_speeds
    );
    say!(
        "  values out of range: positions not finite {}, implausible v_Vel {}, implausible sizes {} (the vehicle's median used), sizes off the median {}, Global_Time off the frame clock {}",
        s.positions_not_finite, s.speeds_implausible, s.sizes_implausible, s.size_disagreements, s.times_inconsistent
    );
    say!("  lane agreement with NGSIM's Lane_ID: {:.2} % of {} samples", 100.0 * s.lane_agreement(), s.lane_compared);
    let method = match s.smoother {
        Smoother::Rts(_) => "model-based (RTS)",
        Smoother::Sema => "sEMA",
    };
    say!("  smoothing: {method}, {} measurements rejected as outliers", s.outliers_rejected);
    let a = &s.expert_actions;
    say!(
        "  expert actions ({} car samples): accel p1 / p10 / p50 / p90 / p99 {:.2} / {:.2} / {:.2} / {:.2} / {:.2} m/s², |turn rate| p50 / p90 / p99 {:.3} / {:.3} / {:.3} rad/s; outside the action box {} ({:.2} %)",
        a.samples, a.accel_quantiles[0], a.accel_quantiles[1], a.accel_quantiles[2], a.accel_quantiles[3], a.accel_quantiles[4],
        a.turn_rate_abs_quantiles[0], a.turn_rate_abs_quantiles[1], a.turn_rate_abs_quantiles[2], a.outside_box, 100.0 * a.outside_box_share
    );
    for note in &s.notes {
        say!("  note: {note}");
    }
}
