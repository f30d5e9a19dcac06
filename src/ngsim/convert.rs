//! NGSIM rows -> expert tracks: keep US-101, split the periods, repair what
//! the stated rules repair (and count it), convert to SI, smooth, and locate
//! every sample on the network.
//!
//! Repairs, all counted in the [`Summary`]:
//! * a frame that appears twice for a vehicle: the first row is kept;
//! * a row without Global_X / Global_Y, a missing frame, or a position jump (a
//!   sample more than `JUMP` off the midpoint of its neighbours): a hole, filled
//!   by linear interpolation when it is at most `MAX_GAP_FRAMES` long;
//! * a longer hole splits the vehicle's track in two (the second gets `#2`, ...);
//! * a position that is not a finite number is a missing position;
//! * a vehicle's length and width are the medians of its rows' plausible
//!   values (`LENGTH_FT`, `WIDTH_FT`): a row without a plausible one, or one
//!   that disagrees with the median, is counted; a vehicle without a single
//!   plausible size is an error naming the file, line and column;
//! * a row whose Global_Time disagrees with its Frame_ID (frames are 100 ms
//!   apart) is counted, and its time follows the vehicle's frame clock;
//! * a v_Vel that is not finite or not plausible is counted as missing (the
//!   speed comes from the positions anyway).

use std::collections::BTreeMap;
use std::path::PathBuf;

use rayon::prelude::*;
use serde::Serialize;

use super::cad::{to_network, FOOT};
use super::records::{NgsimReader, NgsimRow};
use super::smoothing::{smooth_track, Smoother};
use super::us101::{in_area, ngsim_lane_of, period_of, PERIODS};
use super::NgsimError;
use crate::dynamics::{Action, ActionBox};
use crate::math;
use crate::road::{LaneIndex, RoadNetwork};

/// Frames per second of NGSIM.
pub const FRAME_DT: f64 = 0.1;
/// Longest hole filled by interpolation, frames (1 s).
pub const MAX_GAP_FRAMES: u32 = 10;
/// A sample this far (m) from the midpoint of its neighbours is a measurement jump.
pub const JUMP: f64 = 3.0;
/// Plausible vehicle lengths and widths, feet (a motorcycle to the longest truck).
pub const LENGTH_FT: (f64, f64) = (3.0, 120.0);
pub const WIDTH_FT: (f64, f64) = (1.5, 15.0);
/// A size further than this from the vehicle's median counts as a disagreement, feet.
const SIZE_TOLERANCE_FT: f64 = 0.5;
/// Plausible speeds, ft/s (0 to about 200 km/h).
const SPEED_FT: (f64, f64) = (0.0, 180.0);

/// One smoothed sample of an expert track, SI units, network frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertSample {
    pub frame: u32,
    /// Seconds since the period's start.
    pub time: f64,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    /// Forward-difference actions (what takes this sample to the next).
    pub accel: f64,
    pub turn_rate: f64,
    pub lane: Option<LaneIndex>,
    pub s: f64,
    pub offset: f64,
    /// NGSIM's own Lane_ID for the sample, when given.
    pub ngsim_lane: Option<u8>,
    /// Whether the position was interpolated over a hole.
    pub repaired: bool,
}

/// One vehicle's continuous track in one period.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertTrack {
    /// 0, 1, 2: the index into `PERIODS`.
    pub period: usize,
    pub vehicle_id: u32,
    /// 1 for a whole track, 2, 3, ... for the parts after a long hole.
    pub part: u32,
    pub class: u8,
    pub length: f64,
    pub width: f64,
    pub samples: Vec<ExpertSample>,
}

impl ExpertTrack {
    /// The SUMO vehicle id: `p<period>_<vehicle>` (plus `#<part>` after a split).
    pub fn sumo_id(&self) -> String {
        if self.part > 1 {
            format!("p{}_{}#{}", self.period + 1, self.vehicle_id, self.part)
        } else {
            format!("p{}_{}", self.period + 1, self.vehicle_id)
        }
    }

    /// Cars are experts; trucks and motorcycles stay in the scene as background.
    pub fn is_expert(&self) -> bool {
        self.class == 2
    }
}

/// What the conversion read, kept, repaired and dropped.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub files: Vec<PathBuf>,
    pub rows_read: usize,
    pub rows_kept: usize,
    /// Rows of another NGSIM location (the CSV export holds four).
    pub rows_other_location: usize,
    /// Rows whose position is outside the US-101 study area.
    pub rows_outside_area: usize,
    /// Rows whose Global_Time is in none of the three periods.
    pub rows_outside_periods: usize,
    pub duplicated_frames: usize,
    pub missing_positions: usize,
    pub missing_lane_ids: usize,
    pub missing_speeds: usize,
    /// Global_X / Global_Y values that were not finite numbers (treated as missing).
    pub positions_not_finite: usize,
    /// v_Vel values that were not finite or not plausible (treated as missing).
    pub speeds_implausible: usize,
    /// Rows whose v_length / v_Width was not a plausible size (the vehicle's median is used).
    pub sizes_implausible: usize,
    /// Rows whose plausible size differs from their vehicle's median by more than 0.5 ft.
    pub size_disagreements: usize,
    /// Rows whose Global_Time is not their Frame_ID's time (the frame's is used).
    pub times_inconsistent: usize,
    /// What the readers noticed in the files themselves (a byte-order mark).
    pub notes: Vec<String>,
    pub jumps_repaired: usize,
    /// Samples filled in by interpolation (holes, missing positions, jumps).
    pub samples_interpolated: usize,
    /// Frames a track has no row for: within a short hole (filled in, so
    /// counted in `samples_interpolated` too), and within a hole longer than
    /// MAX_GAP_FRAMES (not made up: the track is split there).
    pub frames_missing: usize,
    pub frames_in_long_gaps: usize,
    /// Rows of tracks (or parts) without a single position: dropped.
    pub rows_dropped: usize,
    /// Holes longer than MAX_GAP_FRAMES: each splits a track.
    pub tracks_split: usize,
    /// Tracks (or parts) without a single position: nothing to keep.
    pub tracks_without_positions: usize,
    pub vehicles_read: usize,
    pub vehicles_kept: usize,
    pub motorcycles: usize,
    pub trucks: usize,
    pub samples: usize,
    /// Samples no lane carries (off the network).
    pub samples_off_network: usize,
    /// Samples with both an NGSIM Lane_ID and a network lane, and those where they agree.
    pub lane_compared: usize,
    pub lane_agreed: usize,
    /// How positions were smoothed.
    pub smoother: Smoother,
    /// Measurements the smoother rejected as outliers (spikes the jump repair missed).
    pub outliers_rejected: usize,
    /// The expert actions (the cars'), for a quick look at the data's quality.
    pub expert_actions: ActionStats,
}

/// The distribution of the expert actions over every car sample.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ActionStats {
    pub samples: usize,
    /// Acceleration quantiles p1, p10, p50, p90, p99, m/s^2.
    pub accel_quantiles: [f64; 5],
    /// Quantiles p50, p90, p99 of the turn rate's magnitude, rad/s.
    pub turn_rate_abs_quantiles: [f64; 3],
    /// Samples whose action lies outside the action box, and their share.
    pub outside_box: usize,
    pub outside_box_share: f64,
}

impl ActionStats {
    /// The statistics of the car samples of `tracks` against `action_box`.
    pub fn of(tracks: &[ExpertTrack], action_box: &ActionBox) -> ActionStats {
        let samples: Vec<&ExpertSample> = tracks.iter().filter(|t| t.is_expert()).flat_map(|t| &t.samples).collect();
        if samples.is_empty() {
            return ActionStats::default();
        }
        let mut accel: Vec<f64> = samples.iter().map(|s| s.accel).collect();
        let mut turn: Vec<f64> = samples.iter().map(|s| s.turn_rate.abs()).collect();
        accel.sort_by(f64::total_cmp);
        turn.sort_by(f64::total_cmp);
        let outside = samples.iter().filter(|s| action_box.clip(Action { accel: s.accel, turn_rate: s.turn_rate }) != Action { accel: s.accel, turn_rate: s.turn_rate }).count();
        ActionStats {
            samples: samples.len(),
            accel_quantiles: [0.01, 0.1, 0.5, 0.9, 0.99].map(|q| quantile(&accel, q)),
            turn_rate_abs_quantiles: [0.5, 0.9, 0.99].map(|q| quantile(&turn, q)),
            outside_box: outside,
            outside_box_share: outside as f64 / samples.len() as f64,
        }
    }
}

/// The `q` quantile of sorted values (nearest rank).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

impl Summary {
    pub fn lane_agreement(&self) -> f64 {
        if self.lane_compared == 0 {
            0.0
        } else {
            self.lane_agreed as f64 / self.lane_compared as f64
        }
    }
}

/// The compact raw sample kept while reading.
#[derive(Debug, Clone, Copy)]
struct RawSample {
    frame: u32,
    global_time: i64,
    position_ft: Option<(f64, f64)>,
    lane: Option<u8>,
    /// The row's size where plausible.
    length_ft: Option<f64>,
    width_ft: Option<f64>,
}

/// Where a vehicle's first row is, for errors about the vehicle.
#[derive(Debug, Clone)]
struct Origin {
    file: PathBuf,
    line: usize,
    length_column: Option<usize>,
    width_column: Option<usize>,
}

struct RawVehicle {
    class: u8,
    origin: Origin,
    samples: Vec<RawSample>,
}

fn plausible(v: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    (v.is_finite() && v >= lo && v <= hi).then_some(v)
}

/// The median of the values (None when there are none).
fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) })
}

/// Reads NGSIM files (either layout, any mix) and builds the expert tracks.
pub fn convert(files: &[PathBuf], road: &RoadNetwork, smoother: &Smoother) -> Result<(Vec<ExpertTrack>, Summary), NgsimError> {
    let mut summary = Summary { files: files.to_vec(), smoother: *smoother, ..Summary::default() };
    let mut vehicles: BTreeMap<(usize, u32), RawVehicle> = BTreeMap::new();
    let mut locations: BTreeMap<String, usize> = BTreeMap::new();
    for path in files {
        let before = summary.rows_kept;
        let mut reader = NgsimReader::open(path)?;
        summary.notes.append(&mut reader.notes);
        let (length_column, width_column) = (reader.column(8), reader.column(9));
        while let Some(item) = reader.next() {
            let (line, mut row) = item?;
            summary.rows_read += 1;
            if let Some(loc) = &row.location {
                *locations.entry(loc.clone()).or_default() += 1;
                if loc != "us-101" {
                    summary.rows_other_location += 1;
                    continue;
                }
            }
            let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
            if row.global_x.zip(row.global_y).is_some() && finite(row.global_x).zip(finite(row.global_y)).is_none() {
                summary.positions_not_finite += 1;
            }
            let position = finite(row.global_x).zip(finite(row.global_y));
            if let Some((x, y)) = position {
                if !in_area(x, y) {
                    summary.rows_outside_area += 1;
                    continue;
                }
            }
            let Some(period) = period_of(row.global_time) else {
                summary.rows_outside_periods += 1;
                continue;
            };
            summary.rows_kept += 1;
            if row.velocity.is_some_and(|v| plausible(v, SPEED_FT).is_none()) {
                summary.speeds_implausible += 1;
                row.velocity = None;
            }
            count_missing(&mut summary, &row);
            let (length_ft, width_ft) = (plausible(row.length, LENGTH_FT), plausible(row.width, WIDTH_FT));
            summary.sizes_implausible += (length_ft.is_none() || width_ft.is_none()) as usize;
            let v = vehicles.entry((period, row.vehicle_id)).or_insert_with(|| RawVehicle {
                class: row.class,
                origin: Origin { file: path.clone(), line, length_column, width_column },
                samples: Vec::new(),
            });
            v.samples.push(RawSample { frame: row.frame, global_time: row.global_time, position_ft: position, lane: row.lane, length_ft, width_ft });
        }
        if summary.rows_kept == before {
            let found: Vec<String> = locations.iter().map(|(l, n)| format!("{l} ({n} rows)")).collect();
            return Err(NgsimError::Invalid {
                file: path.clone(),
                message: format!(
                    "no US-101 rows in the three periods (other locations: {}; outside the study area: {}; outside the periods: {})",
                    if found.is_empty() { "none".to_string() } else { found.join(", ") },
                    summary.rows_outside_area,
                    summary.rows_outside_periods
                ),
            });
        }
    }
    summary.vehicles_read = vehicles.len();

    let results: Vec<(Vec<ExpertTrack>, Counts)> =
        vehicles.into_par_iter().map(|((period, id), raw)| build_tracks(period, id, raw, road, smoother)).collect::<Result<_, _>>()?;
    let mut tracks = Vec::new();
    for (t, c) in results {
        summary.size_disagreements += c.size_disagreements;
        summary.times_inconsistent += c.times_inconsistent;
        summary.tracks_without_positions += c.without_positions;
        summary.duplicated_frames += c.duplicated;
        summary.jumps_repaired += c.jumps;
        summary.outliers_rejected += c.outliers;
        summary.samples_interpolated += c.interpolated;
        summary.frames_missing += c.missing_frames;
        summary.frames_in_long_gaps += c.long_gap_frames;
        summary.rows_dropped += c.rows_dropped;
        summary.tracks_split += c.splits;
        summary.samples_off_network += c.off_network;
        summary.lane_compared += c.lane_compared;
        summary.lane_agreed += c.lane_agreed;
        if let Some(first) = t.first() {
            summary.vehicles_kept += 1;
            match first.class {
                1 => summary.motorcycles += 1,
                3 => summary.trucks += 1,
                _ => {}
            }
        }
        summary.samples += t.iter().map(|t| t.samples.len()).sum::<usize>();
        tracks.extend(t);
    }
    summary.expert_actions = ActionStats::of(&tracks, &ActionBox::default());
    Ok((tracks, summary))
}

fn count_missing(summary: &mut Summary, row: &NgsimRow) {
    summary.missing_positions += (row.global_x.is_none() || row.global_y.is_none()) as usize;
    summary.missing_lane_ids += row.lane.is_none() as usize;
    summary.missing_speeds += row.velocity.is_none() as usize;
}

#[derive(Default)]
struct Counts {
    size_disagreements: usize,
    times_inconsistent: usize,
    without_positions: usize,
    duplicated: usize,
    jumps: usize,
    outliers: usize,
    interpolated: usize,
    missing_frames: usize,
    long_gap_frames: usize,
    rows_dropped: usize,
    splits: usize,
    off_network: usize,
    lane_compared: usize,
    lane_agreed: usize,
}

/// A vehicle's length and width: the medians of its plausible values, and
/// how many rows disagree with them.
fn vehicle_size(vehicle_id: u32, raw: &RawVehicle) -> Result<(f64, f64, usize), NgsimError> {
    let pick = |get: fn(&RawSample) -> Option<f64>, column: Option<usize>, what: &str, range: (f64, f64)| {
        median(raw.samples.iter().filter_map(get).collect()).ok_or_else(|| NgsimError::Malformed {
            file: raw.origin.file.clone(),
            line: raw.origin.line,
            message: format!(
                "column {} ({what}): Vehicle_ID {vehicle_id} has no plausible {what} in any row ({} to {} ft)",
                column.map_or("?".into(), |c| c.to_string()),
                range.0,
                range.1
            ),
        })
    };
    let length = pick(|s| s.length_ft, raw.origin.length_column, "v_length", LENGTH_FT)?;
    let width = pick(|s| s.width_ft, raw.origin.width_column, "v_Width", WIDTH_FT)?;
    let off = |v: Option<f64>, m: f64| v.is_some_and(|v| (v - m).abs() > SIZE_TOLERANCE_FT);
    let disagreements = raw.samples.iter().filter(|s| off(s.length_ft, length) || off(s.width_ft, width)).count();
    Ok((length, width, disagreements))
}

/// A vehicle's frame clock: Global_Time minus 100 ms per frame, the median
/// over its rows (a wrong first row must not shift the whole track), and how
/// many rows disagree with it.
fn frame_clock(samples: &[RawSample]) -> (i64, usize) {
    let offsets: Vec<i64> = samples.iter().map(|s| s.global_time - s.frame as i64 * 100).collect();
    let mut sorted = offsets.clone();
    sorted.sort_unstable();
    let clock = sorted[sorted.len() / 2];
    (clock, offsets.iter().filter(|&&o| (o - clock).abs() > 50).count())
}

/// One vehicle's rows -> its tracks (usually one).
fn build_tracks(period: usize, vehicle_id: u32, mut raw: RawVehicle, road: &RoadNetwork, smoother: &Smoother) -> Result<(Vec<ExpertTrack>, Counts), NgsimError> {
    let mut c = Counts::default();
    let (length_ft, width_ft, disagreements) = vehicle_size(vehicle_id, &raw)?;
    c.size_disagreements = disagreements;
    raw.samples.sort_by_key(|s| s.frame);
    let before = raw.samples.len();
    raw.samples.dedup_by_key(|s| s.frame);
    c.duplicated = before - raw.samples.len();
    let (clock, inconsistent) = frame_clock(&raw.samples);
    c.times_inconsistent = inconsistent;

    // Positions in metres; None where missing.
    let mut frames: Vec<u32> = Vec::new();
    let mut points: Vec<Option<(f64, f64)>> = Vec::new();
    let mut lanes: Vec<Option<u8>> = Vec::new();
    // true for a frame without a row (a short hole's)
    let mut frames_made_up: Vec<bool> = Vec::new();
    let mut parts: Vec<(usize, usize)> = Vec::new();
    let mut part_start = 0;
    for (i, s) in raw.samples.iter().enumerate() {
        if i > 0 {
            let gap = s.frame - raw.samples[i - 1].frame - 1;
            if gap > MAX_GAP_FRAMES {
                parts.push((part_start, frames.len()));
                part_start = frames.len();
                c.splits += 1;
                c.long_gap_frames += gap as usize;
            } else {
                c.missing_frames += gap as usize;
                for f in 1..=gap {
                    frames.push(raw.samples[i - 1].frame + f);
                    points.push(None);
                    lanes.push(None);
                    frames_made_up.push(true);
                }
            }
        }
        frames.push(s.frame);
        points.push(s.position_ft.map(|(x, y)| to_network(x, y)));
        lanes.push(s.lane);
        frames_made_up.push(false);
    }
    parts.push((part_start, frames.len()));

    // Time of a frame, from the vehicle's frame clock (frames are 100 ms apart).
    let seconds = |frame: u32| ((clock - PERIODS[period].1) as f64 + frame as f64 * 1000.0 * FRAME_DT) / 1000.0;
    let length = length_ft * FOOT;
    let width = width_ft * FOOT;
    let mut tracks = Vec::new();
    for (k, &(a, b)) in parts.iter().enumerate() {
        let pts = &mut points[a..b];
        c.jumps += mark_jumps(pts);
        let Some((xs, ys, repaired)) = fill_holes(pts) else {
            c.without_positions += 1;
            c.rows_dropped += (b - a) - frames_made_up[a..b].iter().filter(|m| **m).count();
            continue;
        };
        c.interpolated += repaired.iter().filter(|r| **r).count();
        let measured: Vec<bool> = repaired.iter().map(|r| !r).collect();
        let (states, outliers) = smooth_track(&xs, &ys, &measured, length, FRAME_DT, smoother);
        c.outliers += outliers;
        let mut hint = None;
        let samples: Vec<ExpertSample> = states
            .iter()
            .enumerate()
            .map(|(j, st)| {
                let pos = road.locate(st.x, st.y, st.heading, hint);
                hint = pos.map(|p| p.lane);
                let network_lane = pos.and_then(|p| ngsim_lane_of(&road.lane(p.lane).id));
                let ngsim_lane = lanes[a + j];
                if pos.is_none() {
                    c.off_network += 1;
                }
                if let (Some(n), Some(m)) = (ngsim_lane, network_lane) {
                    c.lane_compared += 1;
                    c.lane_agreed += (n == m) as usize;
                }
                ExpertSample {
                    frame: frames[a + j],
                    time: seconds(frames[a + j]),
                    x: st.x,
                    y: st.y,
                    heading: st.heading,
                    speed: st.speed,
                    accel: st.accel,
                    turn_rate: st.turn_rate,
                    lane: pos.map(|p| p.lane),
                    s: pos.map_or(0.0, |p| p.frenet.s),
                    offset: pos.map_or(0.0, |p| p.frenet.offset),
                    ngsim_lane,
                    repaired: repaired[j],
                }
            })
            .collect();
        tracks.push(ExpertTrack { period, vehicle_id, part: k as u32 + 1, class: raw.class, length, width, samples });
    }
    Ok((tracks, c))
}

/// Turns samples that jump away from both neighbours into holes; returns how
/// many. A jump is a sample farther than JUMP from the midpoint of its
/// neighbours, and farther than its neighbours are from theirs (an outlier
/// also pulls its neighbours' deviation up, to about half its own).
fn mark_jumps(points: &mut [Option<(f64, f64)>]) -> usize {
    let n = points.len();
    let deviation: Vec<f64> = (0..n)
        .map(|i| {
            if i == 0 || i + 1 >= n {
                return 0.0;
            }
            match (points[i - 1], points[i], points[i + 1]) {
                (Some(a), Some(p), Some(b)) => math::hypot(p.0 - 0.5 * (a.0 + b.0), p.1 - 0.5 * (a.1 + b.1)),
                _ => 0.0,
            }
        })
        .collect();
    let mut marked = 0;
    for i in 1..n.saturating_sub(1) {
        if deviation[i] > JUMP && deviation[i] >= deviation[i - 1] && deviation[i] >= deviation[i + 1] {
            points[i] = None;
            marked += 1;
        }
    }
    marked
}

/// Linear interpolation over holes; holes at the ends take the nearest known
/// position. None if the part has no position at all.
fn fill_holes(points: &[Option<(f64, f64)>]) -> Option<(Vec<f64>, Vec<f64>, Vec<bool>)> {
    let known: Vec<usize> = (0..points.len()).filter(|&i| points[i].is_some()).collect();
    if known.is_empty() {
        return None;
    }
    let mut xs = Vec::with_capacity(points.len());
    let mut ys = Vec::with_capacity(points.len());
    let mut repaired = Vec::with_capacity(points.len());
    let mut k = 0;
    for i in 0..points.len() {
        if let Some((x, y)) = points[i] {
            xs.push(x);
            ys.push(y);
            repaired.push(false);
            continue;
        }
        while k + 1 < known.len() && known[k + 1] < i {
            k += 1;
        }
        let (lo, hi) = if known[k] > i { (known[k], known[k]) } else { (known[k], *known.get(k + 1).unwrap_or(&known[k])) };
        let (a, b) = (points[lo].unwrap(), points[hi].unwrap());
        let t = if hi > lo { (i - lo) as f64 / (hi - lo) as f64 } else { 0.0 };
        xs.push(a.0 + t * (b.0 - a.0));
        ys.push(a.1 + t * (b.1 - a.1));
        repaired.push(true);
    }
    Some((xs, ys, repaired))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_are_interpolated_and_jumps_removed() {
        let mut pts = vec![Some((0.0, 0.0)), Some((1.0, 0.0)), Some((9.0, 0.0)), Some((3.0, 0.0)), None, Some((5.0, 0.0))];
        assert_eq!(mark_jumps(&mut pts), 1);
        let (xs, _, repaired) = fill_holes(&pts).unwrap();
        assert_eq!(xs, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(repaired, vec![false, false, true, false, true, false]);
        assert!(fill_holes(&[None, None]).is_none());
    }

    fn sample(frame: u32, global_time: i64, length_ft: Option<f64>) -> RawSample {
        RawSample { frame, global_time, position_ft: Some((0.0, 0.0)), lane: None, length_ft, width_ft: Some(6.0) }
    }

    #[test]
    fn a_vehicles_size_is_the_median_of_its_plausible_rows() {
        let origin = Origin { file: "f.txt".into(), line: 7, length_column: Some(9), width_column: Some(10) };
        let raw = RawVehicle { class: 2, origin: origin.clone(), samples: vec![sample(1, 100, Some(15.0)), sample(2, 200, None), sample(3, 300, Some(15.2)), sample(4, 400, Some(19.0))] };
        let (length, width, disagreements) = vehicle_size(3, &raw).unwrap();
        assert_eq!((length, width, disagreements), (15.2, 6.0, 1));
        let none = RawVehicle { class: 2, origin, samples: vec![sample(1, 100, None)] };
        let err = vehicle_size(3, &none).unwrap_err().to_string();
        assert!(err.contains("f.txt, line 7") && err.contains("column 9 (v_length)") && err.contains("Vehicle_ID 3"), "{err}");
        assert_eq!(plausible(-15.1, LENGTH_FT), None);
        assert_eq!(plausible(f64::NAN, LENGTH_FT), None);
        assert_eq!(plausible(1e308, LENGTH_FT), None);
        assert_eq!(plausible(14.5, LENGTH_FT), Some(14.5));
    }

    #[test]
    fn the_frame_clock_outvotes_a_wrong_time() {
        let samples = vec![sample(10, 5_000, Some(15.0)), sample(11, 1_100, Some(15.0)), sample(12, 1_200, Some(15.0))];
        assert_eq!(frame_clock(&samples), (0, 1));
    }
}
