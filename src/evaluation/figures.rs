//! The evaluation's figures, each as SVG and as a PNG beside it (plotters;
//! the PNG's text is drawn with `crate::fonts`): RMSE against horizon with
//! every model on one chart and its 95 % band, the emergent metrics as bars
//! beside the log's own row, the realism distributions, the scaling curve.
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Estimate, HorizonRow, ModelReport};
use crate::plot::{draw_err, save, Figure, COLOURS};

/// Which error a chart shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Position,
    Speed,
    LaneOffset,
}

impl Channel {
    pub const ALL: [Channel; 3] = [Channel::Position, Channel::Speed, Channel::LaneOffset];

    pub fn file_stem(self) -> &'static str {
        match self {
            Channel::Position => "rmse_position",
            Channel::Speed => "rmse_speed",
            Channel::LaneOffset => "rmse_lane_offset",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Channel::Position => "position RMSE against the log [m]",
            Channel::Speed => "speed RMSE against the log [m/s]",
            Channel::LaneOffset => "lane-offset RMSE against the log [m]",
        }
    }

    fn of(self, h: &HorizonRow) -> Estimate {
        match self {
            Channel::Position => h.position_rmse,
            Channel::Speed => h.speed_rmse,
            Channel::LaneOffset => h.lane_offset_rmse,
        }
    }
}

/// RMSE against horizon, every model on one chart with its band; written whole.
pub fn rmse_chart(reports: &[ModelReport], channel: Channel, path: &Path) -> std::io::Result<()> {
    save(&RmseFigure { reports, channel }, path)
}

struct RmseFigure<'a> {
    reports: &'a [ModelReport],
    channel: Channel,
}

impl Figure for RmseFigure<'_> {
    const SIZE: (u32, u32) = (900, 560);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        draw_rmse(root, self.reports, self.channel, self.channel.title())
    }
}

/// Speed and position RMSE against horizon side by side, every model on
/// both (the driving-styles experiment's figure, against the experts' own
/// run rather than a log); written whole.
pub fn speed_and_position_chart(reports: &[ModelReport], path: &Path) -> std::io::Result<()> {
    save(&SpeedAndPosition { reports }, path)
}

struct SpeedAndPosition<'a> {
    reports: &'a [ModelReport],
}

impl Figure for SpeedAndPosition<'_> {
    const SIZE: (u32, u32) = (1400, 560);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let (left, right) = root.split_horizontally(700);
        draw_rmse(&left, self.reports, Channel::Speed, "speed RMSE against the experts' run [m/s]")?;
        draw_rmse(&right, self.reports, Channel::Position, "position RMSE against the experts' run [m]")
    }
}

fn draw_rmse<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, reports: &[ModelReport], channel: Channel, title: &str) -> std::io::Result<()> {
    let horizon = reports.iter().flat_map(|r| r.horizons.last()).map(|h| h.horizon).fold(0.1, f64::max);
    let top = reports.iter().flat_map(|r| r.horizons.iter().map(|h| channel.of(h))).flat_map(|e| [e.value, e.high]).filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-3) * 1.05;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..horizon, 0.0..top)
        .map_err(draw_err)?;
    chart.configure_mesh().x_desc("seconds after the takeover").y_desc(title).draw().map_err(draw_err)?;
    for (i, r) in reports.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let rows: Vec<(f64, Estimate)> = r.horizons.iter().map(|h| (h.horizon, channel.of(h))).filter(|(_, e)| e.value.is_finite()).collect();
        let band: Vec<(f64, f64)> = rows.iter().map(|(t, e)| (*t, e.high)).chain(rows.iter().rev().map(|(t, e)| (*t, e.low))).collect();
        chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.15).filled()))).map_err(draw_err)?;
        chart
            .draw_series(LineSeries::new(rows.iter().map(|(t, e)| (*t, e.value)), colour.stroke_width(2)))
            .map_err(draw_err)?
            .label(r.model.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperLeft).draw().map_err(draw_err)?;
    Ok(())
}

/// The emergent metrics (per agent-step rates and per-vehicle shares), one
/// group of bars per metric, one bar per model; written whole.
pub fn emergent_chart(reports: &[ModelReport], path: &Path) -> std::io::Result<()> {
    save(&EmergentFigure { reports }, path)
}

struct EmergentFigure<'a> {
    reports: &'a [ModelReport],
}

impl Figure for EmergentFigure<'_> {
    const SIZE: (u32, u32) = (900, 560);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let reports = self.reports;
        let metrics: [(&str, fn(&super::Emergent) -> f64); 6] = [
            ("collision / step", |e| e.collision_rate),
            ("off-road / step", |e| e.off_road_rate),
            ("hard brake / step", |e| e.hard_brake_rate),
            ("cars collided", |e| e.collided_share),
            ("cars off road", |e| e.off_road_share),
            ("cars braked hard", |e| e.hard_brake_share),
        ];
        let top = reports.iter().flat_map(|r| metrics.iter().map(|(_, f)| f(&r.emergent))).fold(0.0, f64::max).max(1e-3) * 1.1;
        let n = reports.len().max(1) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption("emergent metrics (shares)", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..metrics.len() as f64, 0.0..top)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(metrics.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let k = x.floor() as usize;
                if (x - k as f64 - 0.5).abs() < 0.26 { metrics.get(k).map_or(String::new(), |m| m.0.to_string()) } else { String::new() }
            })
            .draw()
            .map_err(draw_err)?;
        for (i, r) in reports.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let bars = metrics.iter().enumerate().map(|(k, (_, f))| {
                let x0 = k as f64 + 0.1 + 0.8 * i as f64 / n;
                Rectangle::new([(x0, 0.0), (x0 + 0.8 / n, f(&r.emergent))], colour.filled())
            });
            chart
                .draw_series(bars)
                .map_err(draw_err)?
                .label(r.model.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperRight).draw().map_err(draw_err)?;
        Ok(())
    }
}

/// Every quantity's distribution (`realism::QUANTITIES`), one panel each,
/// every model's as a line over the bins (shares), the log's in black.
pub fn distributions_chart(reports: &[ModelReport], path: &Path) -> std::io::Result<()> {
    save(&DistributionsFigure { reports }, path)
}

struct DistributionsFigure<'a> {
    reports: &'a [ModelReport],
}

impl Figure for DistributionsFigure<'_> {
    const SIZE: (u32, u32) = (1200, 900);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let (reports, quantities) = (self.reports, &super::realism::QUANTITIES);
        let panels = root.split_evenly((3, 3));
        for (k, (q, panel)) in quantities.iter().zip(panels.iter()).enumerate() {
            let shares = |r: &ModelReport| -> Vec<(f64, f64)> {
                let h = &r.distributions[k];
                let (total, width) = (h.total().max(1.0), (h.hi - h.lo) / h.counts.len() as f64);
                h.counts.iter().enumerate().map(|(b, c)| (h.lo + (b as f64 + 0.5) * width, c / total)).collect()
            };
            let top = reports.iter().flat_map(|r| shares(r).into_iter().map(|(_, s)| s)).fold(0.0, f64::max).max(1e-3) * 1.1;
            let mut chart = ChartBuilder::on(panel).caption(q.name, ("sans-serif", 16)).margin(8).x_label_area_size(24).y_label_area_size(40).build_cartesian_2d(q.lo..q.hi, 0.0..top).map_err(draw_err)?;
            chart.configure_mesh().x_labels(5).y_labels(4).draw().map_err(draw_err)?;
            for (i, r) in reports.iter().enumerate() {
                let colour = if r.model == super::LOG_MODEL { BLACK } else { COLOURS[i % COLOURS.len()] };
                let series = chart.draw_series(LineSeries::new(shares(r), colour.stroke_width(2))).map_err(draw_err)?;
                if k == 0 {
                    series.label(r.model.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                }
            }
            if k == 0 {
                chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperRight).draw().map_err(draw_err)?;
            }
        }
        Ok(())
    }
}

/// The agent-count scaling curve: each model's position RMSE averaged over
/// the horizons, against the number of controlled cars (the paper's figure).
pub fn scaling_chart(points: &[(usize, &[ModelReport])], path: &Path) -> std::io::Result<()> {
    save(&ScalingFigure { points }, path)
}

struct ScalingFigure<'a> {
    points: &'a [(usize, &'a [ModelReport])],
}

impl Figure for ScalingFigure<'_> {
    const SIZE: (u32, u32) = (900, 560);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()> {
        let points = self.points;
        let mean_rmse = |r: &ModelReport| {
            let v: Vec<f64> = r.horizons.iter().map(|h| h.position_rmse.value).filter(|v| v.is_finite()).collect();
            if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
        };
        let models: Vec<&str> = points.first().map(|(_, r)| r.iter().map(|m| m.model.as_str()).collect()).unwrap_or_default();
        let max_agents = points.iter().map(|(a, _)| *a).max().unwrap_or(1) as f64;
        let top = points.iter().flat_map(|(_, r)| r.iter().map(mean_rmse)).filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-3) * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption("mean position RMSE over the horizon, by controlled cars", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..max_agents * 1.05, 0.0..top)
            .map_err(draw_err)?;
        chart.configure_mesh().x_desc("controlled cars per scene").y_desc("mean position RMSE [m]").draw().map_err(draw_err)?;
        for (i, model) in models.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let line: Vec<(f64, f64)> = points.iter().filter_map(|(a, r)| r.iter().find(|m| m.model == *model).map(|m| (*a as f64, mean_rmse(m)))).filter(|(_, v)| v.is_finite()).collect();
            chart.draw_series(line.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(draw_err)?
                .label(*model)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::UpperLeft).draw().map_err(draw_err)?;
        Ok(())
    }
}
