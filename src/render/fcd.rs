//! Reading trajectories back from an FCD CSV (`sumo-gail run --fcd-out`, or
//! SUMO's own FCD through xml2csv): `;`-separated, SUMO's frame (front-bumper
//! x / y, degrees clockwise from north). Every value is checked; an error
//! names the file, the line and the column.

use std::path::{Path, PathBuf};

use crate::math;
use crate::sumo::heading_from_sumo_angle;

/// What happened to a controlled vehicle in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    Collision,
    OffRoad,
    /// Braked beyond the action box on its own (`dynamics::emergency_accel`).
    EmergencyBrake,
    /// SUMO inserted a car onto its box (`env::insertion`): drawn as a collision.
    InsertionOverlap,
}

/// One vehicle at one time, in the project's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FcdVehicle {
    pub id: String,
    /// Front bumper, network metres.
    pub front: (f64, f64),
    /// Radians counter-clockwise from +x.
    pub heading: f64,
    pub length: f64,
    pub width: f64,
    pub controlled: bool,
    pub event: Option<Event>,
}

impl FcdVehicle {
    /// The corners of its box, counter-clockwise from the front left.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (sin, cos) = math::sin_cos(self.heading);
        let (fx, fy) = self.front;
        let (bx, by) = (fx - self.length * cos, fy - self.length * sin);
        let (lx, ly) = (-0.5 * self.width * sin, 0.5 * self.width * cos);
        [(fx + lx, fy + ly), (bx + lx, by + ly), (bx - lx, by - ly), (fx - lx, fy - ly)]
    }

    /// Its centre.
    pub fn centre(&self) -> (f64, f64) {
        let (sin, cos) = math::sin_cos(self.heading);
        (self.front.0 - 0.5 * self.length * cos, self.front.1 - 0.5 * self.length * sin)
    }
}

/// All vehicles at one time step.
#[derive(Debug, Clone, PartialEq)]
pub struct FcdStep {
    pub time: f64,
    pub vehicles: Vec<FcdVehicle>,
}

/// The size a vehicle is drawn at when the file has no size columns (SUMO's
/// own FCD): SUMO's default passenger car.
pub const DEFAULT_SIZE: (f64, f64) = (5.0, 1.8);

#[derive(Debug, thiserror::Error)]
pub enum FcdError {
    // the reason is in the message, not a source: a chain would say it twice
    #[error("FCD file '{path}': {error}")]
    Io { path: PathBuf, error: std::io::Error },
    #[error("FCD file '{path}', line {line}: {message}")]
    Bad { path: PathBuf, line: u64, message: String },
    #[error("FCD file '{path}' lacks the column '{column}' (it has: {have})")]
    MissingColumn { path: PathBuf, column: &'static str, have: String },
    #[error("FCD file '{0}' has no rows")]
    Empty(PathBuf),
}

/// The columns read, by name.
struct Columns {
    time: usize,
    id: usize,
    x: usize,
    y: usize,
    angle: usize,
    controlled: Option<usize>,
    length: Option<usize>,
    width: Option<usize>,
    event: Option<usize>,
}

/// Reads every step of an FCD CSV, in time order. `sizes_known` is false
/// when the file has no size columns (boxes get `DEFAULT_SIZE`).
pub fn read(path: &Path) -> Result<(Vec<FcdStep>, bool), FcdError> {
    let io = |error| FcdError::Io { path: path.to_path_buf(), error };
    let mut reader = csv::ReaderBuilder::new().delimiter(b';').from_path(path).map_err(|e| io(std::io::Error::other(e)))?;
    let header = reader.headers().map_err(|e| io(std::io::Error::other(e)))?.clone();
    let find = |name: &str| header.iter().position(|h| h == name);
    let need = |column: &'static str| find(column).ok_or_else(|| FcdError::MissingColumn { path: path.to_path_buf(), column, have: header.iter().collect::<Vec<_>>().join(", ") });
    let columns = Columns {
        time: need("timestep_time")?,
        id: need("vehicle_id")?,
        x: need("vehicle_x")?,
        y: need("vehicle_y")?,
        angle: need("vehicle_angle")?,
        controlled: find("vehicle_controlled"),
        length: find("vehicle_length"),
        width: find("vehicle_width"),
        event: find("vehicle_event"),
    };
    let mut steps: Vec<FcdStep> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| FcdError::Bad { path: path.to_path_buf(), line: e.position().map_or(0, |p| p.line()), message: e.to_string() })?;
        let line = record.position().map_or(0, |p| p.line());
        let (time, vehicle) = parse_row(&record, &columns).map_err(|message| FcdError::Bad { path: path.to_path_buf(), line, message })?;
        match steps.last_mut() {
            Some(step) if step.time == time => step.vehicles.push(vehicle),
            Some(step) if step.time > time => {
                return Err(FcdError::Bad { path: path.to_path_buf(), line, message: format!("time {time} comes after {}: rows must be in time order", step.time) })
            }
            _ => steps.push(FcdStep { time, vehicles: vec![vehicle] }),
        }
    }
    if steps.is_empty() {
        return Err(FcdError::Empty(path.to_path_buf()));
    }
    Ok((steps, columns.length.is_some() && columns.width.is_some()))
}

fn parse_row(record: &csv::StringRecord, c: &Columns) -> Result<(f64, FcdVehicle), String> {
    let field = |i: usize, name: &str| record.get(i).ok_or_else(|| format!("no {name} value"));
    let number = |i: usize, name: &str, ok: &dyn Fn(f64) -> bool| -> Result<f64, String> {
        let text = field(i, name)?;
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && ok(v) => Ok(v),
            _ => Err(format!("{name} '{text}' is not a valid number here")),
        }
    };
    let any = |_: f64| true;
    let positive = |v: f64| v > 0.0 && v < 100.0;
    let time = number(c.time, "timestep_time", &|v| v >= 0.0)?;
    let id = field(c.id, "vehicle_id")?.to_string();
    if id.is_empty() {
        return Err("an empty vehicle_id".into());
    }
    let front = (number(c.x, "vehicle_x", &any)?, number(c.y, "vehicle_y", &any)?);
    let heading = heading_from_sumo_angle(number(c.angle, "vehicle_angle", &any)?);
    let length = c.length.map(|i| number(i, "vehicle_length", &positive)).transpose()?.unwrap_or(DEFAULT_SIZE.0);
    let width = c.width.map(|i| number(i, "vehicle_width", &positive)).transpose()?.unwrap_or(DEFAULT_SIZE.1);
    let controlled = match c.controlled.map(|i| field(i, "vehicle_controlled")).transpose()? {
        None | Some("0") | Some("") => false,
        Some("1") => true,
        Some(other) => return Err(format!("vehicle_controlled '{other}' is neither 0 nor 1")),
    };
    let event = match c.event.map(|i| field(i, "vehicle_event")).transpose()? {
        None | Some("") => None,
        Some("collision") => Some(Event::Collision),
        Some("off_road") => Some(Event::OffRoad),
        Some("emergency_brake") => Some(Event::EmergencyBrake),
        Some("insertion_overlap") => Some(Event::InsertionOverlap),
        Some(other) => return Err(format!("vehicle_event '{other}' is none of collision, off_road, emergency_brake, insertion_overlap or empty")),
    };
    Ok((time, FcdVehicle { id, front, heading, length, width, controlled, event }))
}
