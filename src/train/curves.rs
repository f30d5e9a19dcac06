//! Learning curves from the adversarial trainer's logs (`train_log.csv`):
//! the phases of one run (each resumed from the one before) drawn one after
//! the other, a dotted line where a phase starts; thin lines are the
//! iterations, thick ones a moving average. Columns an older log lacks are
//! left out of their panel.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{draw_err, save, Figure, COLOURS};

/// Iterations of the moving average.
const WINDOW: usize = 25;

/// A column over all phases: (iteration, value, moving average).
type Series = Vec<(f64, f64, f64)>;

#[derive(Debug, thiserror::Error)]
pub enum CurvesError {
    // the cause follows in the error's chain
    #[error("{path}")]
    Read { path: PathBuf, source: csv::Error },
    #[error("{path}: no `iteration` column (not a `sumo-gail train` log of the adversarial trainer)")]
    NotATrainLog { path: PathBuf },
    #[error("{path}, line {line}: {column} '{value}' is not a number")]
    Value { path: PathBuf, line: u64, column: String, value: String },
    #[error("{path}: no iterations")]
    Empty { path: PathBuf },
    #[error("learning curves {path}")]
    Write { path: PathBuf, source: std::io::Error },
}

/// One log's columns by name, a value per iteration (NaN where the log has
/// none, as the held-out error between its evaluations).
#[derive(Debug, Clone)]
pub struct TrainLog {
    pub path: PathBuf,
    columns: HashMap<String, Vec<f64>>,
}

impl TrainLog {
    pub fn read(path: &Path) -> Result<TrainLog, CurvesError> {
        let read_err = |source| CurvesError::Read { path: path.to_path_buf(), source };
        let mut reader = csv::Reader::from_path(path).map_err(read_err)?;
        let names: Vec<String> = reader.headers().map_err(read_err)?.iter().map(str::to_string).collect();
        if !names.iter().any(|n| n == "iteration") {
            return Err(CurvesError::NotATrainLog { path: path.to_path_buf() });
        }
        let mut columns: HashMap<String, Vec<f64>> = names.iter().map(|n| (n.clone(), Vec::new())).collect();
        for record in reader.records() {
            let record = record.map_err(read_err)?;
            let line = record.position().map_or(0, |p| p.line());
            for (name, value) in names.iter().zip(record.iter()) {
                let v = value.trim().parse::<f64>().map_err(|_| CurvesError::Value { path: path.to_path_buf(), line, column: name.clone(), value: value.to_string() })?;
                columns.get_mut(name).expect("every header has a column").push(v);
            }
        }
        if columns["iteration"].is_empty() {
            return Err(CurvesError::Empty { path: path.to_path_buf() });
        }
        Ok(TrainLog { path: path.to_path_buf(), columns })
    }

    pub fn iterations(&self) -> &[f64] {
        &self.columns["iteration"]
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(Vec::as_slice)
    }
}

/// The mean of the last `window` finite values up to each point (NaN until
/// the first finite one).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len());
    let mut recent: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
    for &v in values {
        if v.is_finite() {
            recent.push_back(v);
            if recent.len() > window {
                recent.pop_front();
            }
        }
        out.push(if recent.is_empty() { f64::NAN } else { recent.iter().sum::<f64>() / recent.len() as f64 });
    }
    out
}

/// A panel: a title and its lines (label, column; the same axis), drawn
/// within `range` if given (values outside it are clipped to its edge), and
/// without the moving average if `raw` (a stepped schedule value).
struct Panel {
    title: &'static str,
    lines: &'static [(&'static str, &'static str)],
    range: Option<(f64, f64)>,
    raw: bool,
}

const PANELS: [Panel; 9] = [
    Panel { title: "position error to the log, m", lines: &[("held-out, mean actions", "eval_position_error"), ("training rollouts", "position_error")], range: None, raw: false },
    Panel { title: "events per agent-step (training rollouts)", lines: &[("collision", "collision_rate"), ("off road", "off_road_rate"), ("hard brake", "hard_brake_rate")], range: None, raw: false },
    Panel { title: "mean reward (normalised critic + RAIL)", lines: &[("reward", "mean_reward")], range: None, raw: false },
    Panel { title: "critic loss (WGAN-GP)", lines: &[("loss", "critic_loss")], range: None, raw: false },
    Panel { title: "value baseline explained variance", lines: &[("before the fit", "value_ev_before"), ("after", "value_ev_after")], range: Some((-1.0, 1.0)), raw: false },
    Panel { title: "TRPO step KL", lines: &[("KL", "kl")], range: None, raw: false },
    Panel { title: "cars per scene", lines: &[("agents", "agents")], range: None, raw: true },
    Panel { title: "episodes truncated (left the network)", lines: &[("truncated", "truncated")], range: None, raw: false },
    Panel { title: "seconds per iteration", lines: &[("rollouts", "rollout_s"), ("critic", "critic_s"), ("policy step", "policy_s")], range: None, raw: false },
];

/// Draws `logs` (in phase order) to `path` (SVG) and its `.png`.
pub fn draw(logs: &[TrainLog], title: &str, path: &Path) -> Result<(), CurvesError> {
    save(&Curves { logs, title }, path).map_err(|source| CurvesError::Write { path: path.to_path_buf(), source })
}

struct Curves<'a> {
    logs: &'a [TrainLog],
    title: &'a str,
}

impl Curves<'_> {
    /// A column over all phases as (iteration, value, moving average); None if no log has it.
    fn series(&self, column: &str) -> Option<Series> {
        let mut out = Vec::new();
        let mut any = false;
        for log in self.logs {
            let (iterations, values) = match log.column(column) {
                Some(v) => {
                    any = true;
                    (log.iterations(), v.to_vec())
                }
                None => (log.iterations(), vec![f64::NAN; log.iterations().len()]),
            };
            out.extend(iterations.iter().zip(&values).map(|(&i, &v)| (i, v)));
        }
        let values: Vec<f64> = out.iter().map(|p| p.1).collect();
        let averaged = moving_average(&values, WINDOW);
        any.then(|| out.into_iter().zip(averaged).map(|((i, v), a)| (i, v, a)).collect())
    }

    fn panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, panel: &Panel) -> std::io::Result<()> {
        let lines: Vec<(&str, Series)> = panel.lines.iter().filter_map(|(label, column)| Some((*label, self.series(column)?))).collect();
        let first = self.logs.first().map_or(0.0, |l| l.iterations()[0]);
        let last = self.logs.iter().flat_map(|l| l.iterations().last()).fold(first + 1.0, |a, &b| a.max(b));
        let finite = || lines.iter().flat_map(|(_, s)| s.iter().map(|p| p.1)).filter(|v| v.is_finite());
        let (mut low, mut high) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if !low.is_finite() {
            (low, high) = (0.0, 1.0);
        }
        if let Some((lo, hi)) = panel.range {
            (low, high) = (lo, hi);
        }
        let pad = ((high - low) * 0.05).max(1e-6);
        let title = if lines.is_empty() { format!("{} (not in the log)", panel.title) } else { panel.title.to_string() };
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(56)
            .build_cartesian_2d(first..last, (low - pad)..(high + pad))
            .map_err(draw_err)?;
        chart.configure_mesh().x_desc("iteration").x_label_formatter(&|x| format!("{x:.0}")).label_style(("sans-serif", 12)).draw().map_err(draw_err)?;
        for log in self.logs.iter().skip(1) {
            let x = log.iterations()[0];
            let dotted = (0..40).map(|k| low - pad + (high - low + 2.0 * pad) * k as f64 / 40.0).collect::<Vec<_>>();
            chart.draw_series(dotted.chunks(2).filter(|c| c.len() == 2).map(|c| PathElement::new(vec![(x, c[0]), (x, c[1])], RGBColor(128, 128, 128)))).map_err(draw_err)?;
        }
        for (k, (label, series)) in lines.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            // each run of finite values is its own line (the held-out error is every N iterations)
            let sparse = series.iter().filter(|p| p.1.is_finite()).count() * 2 < series.len();
            let clip = |v: f64| panel.range.map_or(v, |(lo, hi)| v.clamp(lo, hi));
            let raw: Vec<(f64, f64)> = series.iter().filter(|p| p.1.is_finite()).map(|p| (p.0, clip(p.1))).collect();
            if panel.raw {
                chart.draw_series(LineSeries::new(raw.iter().copied(), colour.stroke_width(2))).map_err(draw_err)?
            } else if sparse {
                chart.draw_series(LineSeries::new(raw.iter().copied(), colour.stroke_width(2))).map_err(draw_err)?;
                chart.draw_series(raw.iter().map(|&p| Circle::new(p, 2, colour.filled()))).map_err(draw_err)?
            } else {
                chart.draw_series(LineSeries::new(raw.iter().copied(), colour.mix(0.35).stroke_width(1))).map_err(draw_err)?;
                let averaged: Vec<(f64, f64)> = series.iter().filter(|p| p.2.is_finite()).map(|p| (p.0, p.2)).collect();
                chart.draw_series(LineSeries::new(averaged, colour.stroke_width(2))).map_err(draw_err)?
            }
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2)));
        }
        if !lines.is_empty() {
            chart.configure_series_labels().label_font(("sans-serif", 12)).background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperRight).draw().map_err(draw_err)?;
        }
        Ok(())
    }
}

impl Figure for Curves<'_> {
    const SIZE: (u32, u32) = (1500, 1000);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let root = root.titled(self.title, ("sans-serif", 22)).map_err(draw_err)?;
        for (area, panel) in root.split_evenly((3, 3)).iter().zip(&PANELS) {
            self.panel(area, panel)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_skips_missing_values() {
        let a = moving_average(&[f64::NAN, 1.0, f64::NAN, 3.0, 5.0], 2);
        assert!(a[0].is_nan());
        assert_eq!(&a[1..], &[1.0, 1.0, 2.0, 4.0]);
    }

    #[test]
    fn a_log_reads_by_column_and_a_bad_value_names_its_line() {
        let dir = std::env::temp_dir().join(format!("sumo_gail_curves_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.csv");
        std::fs::write(&good, "iteration,kl,eval_position_error\n4,0.01,NaN\n5,0.009,2.5\n").unwrap();
        let log = TrainLog::read(&good).unwrap();
        assert_eq!(log.iterations(), &[4.0, 5.0]);
        assert_eq!(log.column("kl").unwrap(), &[0.01, 0.009]);
        assert!(log.column("eval_position_error").unwrap()[0].is_nan());
        assert!(log.column("critic_loss").is_none());
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "iteration,kl\n4,0.01\n5,x\n").unwrap();
        let e = TrainLog::read(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.csv") && e.contains("line 3") && e.contains("kl 'x'"), "{e}");
        let other = dir.join("other.csv");
        std::fs::write(&other, "epoch,loss\n1,2\n").unwrap();
        assert!(matches!(TrainLog::read(&other), Err(CurvesError::NotATrainLog { .. })));
        // drawn whole, both files
        let out = dir.join("curves.svg");
        draw(&[log.clone(), log], "test", &out).unwrap();
        assert!(std::fs::read_to_string(&out).unwrap().contains("TRPO step KL"));
        assert!(std::fs::metadata(out.with_extension("png")).unwrap().len() > 1000);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
