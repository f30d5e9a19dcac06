//! The evaluation as Markdown tables (`OUT/summary.md`): the headline numbers
//! per model, and the realism of every quantity, ready for a results page.
use std::fmt::Write;

use super::{EvalConfig, Estimate, ModelReport};

/// Horizons of the headline table, in seconds (those beyond the run's horizon are left out).
const HORIZONS: [f64; 4] = [1.0, 5.0, 10.0, 20.0];

fn estimate(e: Option<Estimate>, digits: usize) -> String {
    match e {
        Some(e) if e.value.is_finite() => format!("{:.d$} ({:.d$}-{:.d$})", e.value, e.low, e.high, d = digits),
        _ => "-".into(),
    }
}

/// A rate with its interval; the rate alone where no scene had any.
fn rate_interval(e: Estimate) -> String {
    if e.high == 0.0 {
        rate(e.value)
    } else {
        format!("{} ({}-{})", rate(e.value), rate(e.low), rate(e.high))
    }
}

fn share_interval(e: Estimate) -> String {
    if e.high == 0.0 {
        "0.0 %".into()
    } else {
        format!("{:.1} % ({:.1}-{:.1})", 100.0 * e.value, 100.0 * e.low, 100.0 * e.high)
    }
}

fn rate(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v < 0.001 {
        format!("{v:.1e}")
    } else {
        format!("{v:.4}")
    }
}

/// One run (one number of controlled cars): a heading line, the headline
/// table, and the realism table.
pub fn markdown(reports: &[ModelReport], config: &EvalConfig) -> String {
    let mut out = String::new();
    let scenes = reports.first().map_or(0, |r| r.scenes);
    let horizons: Vec<f64> = HORIZONS.iter().copied().filter(|&t| t <= config.scenario.horizon + 1e-9).collect();
    let _ = writeln!(
        out,
        "{} controlled car(s) per scene, {:?} background, {scenes} scenes x {} rollouts, {} s of log then {} s of control; \
         95 % bootstrap intervals over scenes in brackets.\n",
        config.scenario.agents, config.scenario.background, config.rollouts, config.scenario.prime, config.scenario.horizon
    );
    let at = |r: &ModelReport, t: f64| r.horizons.iter().find(|h| (h.horizon - t).abs() < 1e-6).copied();
    let mut header = String::from("| model |");
    for t in &horizons {
        let _ = write!(header, " position RMSE {t} s [m] |");
    }
    let last = config.scenario.horizon;
    let _ = write!(header, " speed RMSE {last} s [m/s] | lane offset RMSE {last} s [m] | collision / step | struck from behind | off-road / step | hard brake / step | cars collided | cars off road | realism |");
    let _ = writeln!(out, "{header}");
    let _ = writeln!(out, "|{}", "---|".repeat(header.matches('|').count() - 1));
    for r in reports {
        let mut row = format!("| {} |", r.model);
        for &t in &horizons {
            let _ = write!(row, " {} |", estimate(at(r, t).map(|h| h.position_rmse), 2));
        }
        let end = r.horizons.last().copied();
        let e = &r.emergent;
        let _ = write!(
            row,
            " {} | {} | {} | {:.0} % | {} | {} | {} | {:.1} % | {} |",
            estimate(end.map(|h| h.speed_rmse), 2),
            estimate(end.map(|h| h.lane_offset_rmse), 2),
            rate_interval(e.intervals.collision_rate),
            100.0 * e.struck_from_behind_share,
            rate_interval(e.intervals.off_road_rate),
            rate_interval(e.intervals.hard_brake_rate),
            share_interval(e.intervals.collided_share),
            100.0 * e.off_road_share,
            r.realism.as_ref().map_or("-".into(), |x| format!("{:.3}", x.composite)),
        );
        let _ = writeln!(out, "{row}");
    }
    out.push('\n');
    envelope_table(&mut out, reports);
    realism_table(&mut out, reports);
    out
}

/// The envelopes' account: per model with envelopes, the share of actions
/// each changed and the mean change (what the envelope, not the driver
/// inside it, decided).
fn envelope_table(out: &mut String, reports: &[ModelReport]) {
    let mut names: Vec<&str> = Vec::new();
    for e in reports.iter().flat_map(|r| &r.envelopes) {
        if !names.contains(&e.envelope.as_str()) {
            names.push(&e.envelope);
        }
    }
    if names.is_empty() {
        return;
    }
    let _ = writeln!(out, "The envelopes' account: the share of the controlled cars' actions each envelope changed, and the mean change (acceleration, turn rate).\n");
    let header = format!("| model | {} |", names.join(" | "));
    let _ = writeln!(out, "{header}\n|{}", "---|".repeat(names.len() + 1));
    for r in reports.iter().filter(|r| !r.envelopes.is_empty()) {
        let cells: Vec<String> = names
            .iter()
            .map(|n| match r.envelopes.iter().find(|e| e.envelope == *n) {
                Some(e) => {
                    let k = e.changed.max(1) as f64;
                    format!("{:.1} % ({:.2} m/s², {:.4} rad/s)", 100.0 * e.share(), e.accel_change / k, e.turn_rate_change / k)
                }
                None => "-".into(),
            })
            .collect();
        let _ = writeln!(out, "| {} | {} |", r.model, cells.join(" | "));
    }
    out.push('\n');
}

/// Jensen-Shannon divergence of each quantity from the log's, and the grouped likelihood scores.
fn realism_table(out: &mut String, reports: &[ModelReport]) {
    let Some(names) = reports.iter().find_map(|r| r.realism.as_ref()).map(|x| x.quantities.iter().map(|q| q.name).collect::<Vec<_>>()) else {
        return;
    };
    let _ = writeln!(out, "Realism: Jensen-Shannon divergence from the log's distribution (0 = the same), then the likelihood scores (1 = the log's).\n");
    let header = format!("| model | {} | kinematic | interactive | map | composite |", names.join(" | "));
    let _ = writeln!(out, "{header}");
    let _ = writeln!(out, "|{}", "---|".repeat(header.matches('|').count() - 1));
    for r in reports {
        let Some(x) = &r.realism else { continue };
        let js: Vec<String> = x.quantities.iter().map(|q| format!("{:.3}", q.jensen_shannon)).collect();
        let _ = writeln!(out, "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |", r.model, js.join(" | "), x.kinematic, x.interactive, x.map, x.composite);
    }
    out.push('\n');
}
