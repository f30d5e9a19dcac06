//! A sweep's answers: the failure probability per model and scenario with a
//! 95 % interval (Wilson's for the plan's own draws; for the cross-entropy
//! search the importance-weighted estimate, each cell weighted by the plan's
//! density over its proposal's), the worst failures, and figures of the
//! failure rate against each varied parameter.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plan::{Parameter, Value};
use super::results::{CellRecord, Coverage, Status};
use crate::plot::{draw_err, save, Figure, COLOURS};

/// A failure probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Cells that ran; of them, scenario failures.
    pub cells: usize,
    pub failures: usize,
    /// Cells that could not run, and cells whose subject never appeared
    /// (neither is counted in the estimate).
    pub crashed: usize,
    pub no_subject: usize,
    pub p: f64,
    pub low: f64,
    pub high: f64,
}

/// Wilson's 95 % score interval for `k` of `n`.
pub fn wilson(k: usize, n: usize) -> (f64, f64, f64) {
    if n == 0 {
        return (f64::NAN, 0.0, 1.0);
    }
    let (n, p, z) = (n as f64, k as f64 / n as f64, 1.959964);
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    (p, (centre - half).max(0.0), (centre + half).min(1.0))
}

/// The importance-weighted estimate mean(w 1[failure]) and its normal 95 % interval.
pub fn weighted(cells: &[(f64, bool)]) -> (f64, f64, f64) {
    let n = cells.len() as f64;
    if cells.is_empty() {
        return (f64::NAN, 0.0, 1.0);
    }
    let terms: Vec<f64> = cells.iter().map(|&(w, f)| if f { w } else { 0.0 }).collect();
    let mean = terms.iter().sum::<f64>() / n;
    let var = terms.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let half = 1.959964 * (var / n).sqrt();
    (mean, (mean - half).max(0.0), (mean + half).min(1.0))
}

/// One row per (model, scenario), in the plan's order of first appearance.
pub fn estimates(records: &BTreeMap<usize, CellRecord>, adaptive: bool) -> Vec<(String, String, Estimate)> {
    let mut groups: Vec<((String, String), Vec<&CellRecord>)> = Vec::new();
    for r in records.values() {
        let key = (r.job.model.name.clone(), r.job.scenario.name.clone());
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    groups
        .into_iter()
        .map(|((model, scenario), cells)| {
            let ran: Vec<(f64, bool)> = cells.iter().filter_map(|r| r.outcome.as_ref().filter(|_| r.status == Status::Ok).map(|o| (r.job.weight, o.failure))).collect();
            let failures = ran.iter().filter(|c| c.1).count();
            let (p, low, high) = if adaptive { weighted(&ran) } else { wilson(failures, ran.len()) };
            let no_subject = cells.iter().filter(|r| r.status == Status::NoSubject).count();
            (model, scenario, Estimate { cells: ran.len(), failures, crashed: cells.len() - ran.len() - no_subject, no_subject, p, low, high })
        })
        .collect()
}

/// The `k` worst scenario failures: by severity, then the smaller TTC, then index.
pub fn top_failures(records: &BTreeMap<usize, CellRecord>, k: usize) -> Vec<&CellRecord> {
    let mut failed: Vec<&CellRecord> = records.values().filter(|r| r.status == Status::Ok && r.outcome.as_ref().is_some_and(|o| o.failure)).collect();
    let key = |r: &CellRecord| {
        let o = r.outcome.as_ref().expect("failed cells have outcomes");
        (o.severity, -o.min_ttc.unwrap_or(f64::INFINITY))
    };
    failed.sort_by(|a, b| key(b).partial_cmp(&key(a)).unwrap_or(std::cmp::Ordering::Equal).then(a.job.index.cmp(&b.job.index)));
    failed.truncate(k);
    failed
}

fn parameters_text(r: &CellRecord) -> String {
    r.job.parameters.iter().map(|(p, v)| format!("{}={}", p.name(), short(v))).collect::<Vec<_>>().join(" ")
}

fn short(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("{x:.3}"),
        other => other.to_string(),
    }
}

/// The report as Markdown: the estimates' table and the worst failures.
pub fn markdown(name: &str, records: &BTreeMap<usize, CellRecord>, adaptive: bool, k: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep '{name}'\n");
    let coverage = Coverage::of(records);
    if !coverage.is_whole() {
        let _ = writeln!(s, "**Partial results: {}.** Every estimate below is over these cells alone.\n", coverage.describe());
    }
    let estimator = if adaptive { "importance-weighted (cross-entropy proposals), normal 95 % interval" } else { "failures / cells, Wilson 95 % interval" };
    let _ = writeln!(s, "Failure probability per model and scenario ({estimator}):\n");
    let _ = writeln!(s, "| model | scenario | cells | failures | could not run | without subject | failure probability | 95 % interval |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (model, scenario, e) in estimates(records, adaptive) {
        // no cell that ran with its subject: no estimate at all, not 0 in [0, 1]
        let p = if e.cells == 0 { "- | -".to_string() } else { format!("{:.4} | [{:.4}, {:.4}]", e.p, e.low, e.high) };
        let _ = writeln!(s, "| {model} | {scenario} | {} | {} | {} | {} | {p} |", e.cells, e.failures, e.crashed, e.no_subject);
    }
    let top = top_failures(records, k);
    let _ = writeln!(s, "\nThe {} worst failures (replay one: `sumo-gail sweep replay RESULTS CELL`):\n", top.len());
    let _ = writeln!(s, "| cell | model | scenario | severity | min TTC [s] | min PET [s] | first event | parameters |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
    for r in top {
        let o = r.outcome.as_ref().expect("failed cells have outcomes");
        let first = o.events.first().map_or("-".to_string(), |e| format!("{} of {} at {:.1} s", e.kind, e.vehicle, e.time));
        let _ = writeln!(s, "| {} | {} | {} | {:.2} | {} | {} | {first} | {} |", r.job.index, r.job.model.name, r.job.scenario.name, o.severity, opt(o.min_ttc), opt(o.min_pet), parameters_text(r));
    }
    let without: Vec<String> = records.values().filter(|r| r.status == Status::NoSubject).map(|r| r.job.index.to_string()).collect();
    if !without.is_empty() {
        let subject = match records.values().find_map(|r| r.job.ego.as_ref()) {
            Some(ego) => format!("the [ego] ({})", ego.vtype.as_ref().map(|t| format!("vtype '{t}'")).or(ego.id.as_ref().map(|i| format!("id '{i}'"))).unwrap_or_default()),
            None => "no controlled vehicle".to_string(),
        };
        let more = if without.len() > 20 { ", ..." } else { "" };
        let _ = writeln!(s, "\n{} cells without their subject ({subject} never appeared; not results, left out of the estimates): {}{more}", without.len(), without[..without.len().min(20)].join(", "));
    }
    let crashed: Vec<&CellRecord> = records.values().filter(|r| r.status == Status::Failed).collect();
    if !crashed.is_empty() {
        let _ = writeln!(s, "\nCells that could not run (`--retry-failed` runs them again):\n");
        for r in crashed {
            let _ = writeln!(s, "- cell {}: {}", r.job.index, r.error.as_deref().unwrap_or("?"));
        }
    }
    s
}

/// A numeric parameter's bins: its distinct values when few, else six equal ranges.
fn bins(values: &[f64]) -> Vec<(f64, f64)> {
    let mut distinct: Vec<f64> = values.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() <= 8 {
        return distinct.iter().map(|&v| (v, v)).collect();
    }
    let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
    (0..6).map(|i| (lo + (hi - lo) * i as f64 / 6.0, lo + (hi - lo) * (i + 1) as f64 / 6.0)).collect()
}

/// Per model: (bin centre, failure rate, Wilson low, high) of the cells that ran.
type Curve = (String, Vec<(f64, f64, f64, f64)>);

fn curves(records: &BTreeMap<usize, CellRecord>, p: Parameter) -> Vec<Curve> {
    let value = |r: &CellRecord| r.job.parameters.iter().find(|(q, _)| *q == p).and_then(|(_, v)| v.number());
    let ran: Vec<&CellRecord> = records.values().filter(|r| r.status == Status::Ok && value(r).is_some()).collect();
    let bins = bins(&ran.iter().filter_map(|r| value(r)).collect::<Vec<_>>());
    let mut models: Vec<String> = Vec::new();
    for r in &ran {
        if !models.contains(&r.job.model.name) {
            models.push(r.job.model.name.clone());
        }
    }
    models
        .into_iter()
        .map(|m| {
            let points = bins
                .iter()
                .enumerate()
                .filter_map(|(i, &(lo, hi))| {
                    let inside = |x: f64| if lo == hi { x == lo } else { x >= lo && (x < hi || (i + 1 == bins.len() && x <= hi)) };
                    let cells: Vec<bool> = ran.iter().filter(|r| r.job.model.name == m && inside(value(r).expect("filtered"))).map(|r| r.outcome.as_ref().is_some_and(|o| o.failure)).collect();
                    (!cells.is_empty()).then(|| {
                        let (rate, low, high) = wilson(cells.iter().filter(|f| **f).count(), cells.len());
                        (0.5 * (lo + hi), rate, low, high)
                    })
                })
                .collect();
            (m, points)
        })
        .collect()
}

struct RateFigure {
    parameter: Parameter,
    curves: Vec<Curve>,
}

impl Figure for RateFigure {
    const SIZE: (u32, u32) = (800, 500);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let xs: Vec<f64> = self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).collect();
        let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let top = self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.3)).fold(0.05, f64::max).min(1.0) * 1.05;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("failure rate against {}", self.parameter.name()), ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..top)
            .map_err(draw_err)?;
        chart.configure_mesh().x_desc(self.parameter.name()).y_desc("failed cells (Wilson 95 %)").draw().map_err(draw_err)?;
        let n = self.curves.len() as f64;
        for (i, (model, points)) in self.curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            // each model's intervals a little aside, so that they do not hide each other
            let aside = (i as f64 - 0.5 * (n - 1.0)) * 0.25 * pad;
            chart.draw_series(points.iter().map(|&(x, _, l, h)| PathElement::new(vec![(x + aside, l), (x + aside, h)], colour.mix(0.5).stroke_width(2)))).map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(points.iter().map(|&(x, r, _, _)| (x, r)), colour.stroke_width(2)).point_size(4))
                .map_err(draw_err)?
                .label(model.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperLeft).draw().map_err(draw_err)?;
        Ok(())
    }
}

/// One figure per numeric parameter varied (`failure-rate-PARAMETER.svg` and
/// `.png` in `dir`); the files written.
pub fn figures(records: &BTreeMap<usize, CellRecord>, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut varied: Vec<Parameter> = records.values().flat_map(|r| r.job.parameters.iter().filter(|(_, v)| v.number().is_some()).map(|(p, _)| *p)).collect();
    varied.sort();
    varied.dedup();
    let mut written = Vec::new();
    for p in varied {
        let curves = curves(records, p);
        if curves.iter().all(|(_, points)| points.is_empty()) {
            continue;
        }
        let path = dir.join(format!("failure-rate-{}.svg", p.name()));
        save(&RateFigure { parameter: p, curves }, &path)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_and_weighted_intervals_on_hand_cases() {
        let (p, lo, hi) = wilson(0, 20);
        assert_eq!(p, 0.0);
        assert!(lo == 0.0 && (hi - 0.161).abs() < 1e-3, "{hi}");
        let (p, lo, hi) = wilson(5, 10);
        assert!(p == 0.5 && (lo - 0.2366).abs() < 1e-3 && (hi - 0.7634).abs() < 1e-3, "{lo} {hi}");
        // weights 1: the plain share
        let (m, _, _) = weighted(&[(1.0, true), (1.0, false), (1.0, false), (1.0, false)]);
        assert!((m - 0.25).abs() < 1e-12);
        // a failure drawn where the proposal was 10x the plan's density counts a tenth
        let (m, _, _) = weighted(&[(0.1, true), (0.1, false)]);
        assert!((m - 0.05).abs() < 1e-12);
    }

    #[test]
    fn few_distinct_values_are_their_own_bins() {
        assert_eq!(bins(&[0.5, 1.0, 0.5, 1.5]), vec![(0.5, 0.5), (1.0, 1.0), (1.5, 1.5)]);
        let many: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
        let b = bins(&many);
        assert_eq!(b.len(), 6);
        assert!((b[0].0 - 0.0).abs() < 1e-12 && (b[5].1 - 1.0).abs() < 1e-12);
    }
}
