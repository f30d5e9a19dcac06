//! Training and evaluation scenarios from an expert-trajectory store, as in
//! the paper: pick a start time and cars present for the whole window, replay
//! the log for the priming time (5 s), then hand the chosen cars to a
//! controller for up to the horizon (20 s), keeping the log as ground truth.
//!
//! Background traffic, by choice:
//! * `Replay`: every other vehicle follows its log exactly (the paper's setting);
//! * `Reactive`: after priming, SUMO's own models drive every other vehicle
//!   (on the route it took in the log), and vehicles that enter later are
//!   inserted where and when the log has them: they react to the controlled cars.
//!
//! In a replayed background SUMO need not carry the replayed cars: they do not
//! react, and the scene takes them from the log (`SumoCarries::Window`).
use std::collections::{HashMap, HashSet};
use std::path::Path;

use rand::seq::SliceRandom;
use rand::Rng;

use crate::control::ControlError;
use crate::env::{EnvError, Environment, Placement, StepResult};
use crate::ngsim::demand::vclass;
use crate::ngsim::expert::{ExpertRow, StoreReader};
use crate::ngsim::NgsimError;
use crate::road::{LaneIndex, RoadNetwork};
use crate::scene::VehicleKey;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Background {
    Replay,
    Reactive,
}

/// Which cars of a replayed background SUMO carries. SUMO moves, steps,
/// checks and reports every car it carries, each step: at 10 controlled cars
/// among some 250 logged ones that was most of a rollout's time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SumoCarries {
    /// Every logged car: SUMO's own drivers (`Drivers::Sumo`) see every car.
    #[default]
    All,
    /// The window's cars alone (controlled after priming): a replayed car is
    /// in the scene only, at its logged pose, and a collision with it is a box
    /// overlap. The features are the same otherwise (tested); a controlled car
    /// that is done leaves (SUMO's models would drive it blind).
    Window,
    /// No car at all: the controlled cars too are in the scene alone, located
    /// by it, and a collision among them is a box overlap; SUMO only keeps the
    /// time. The features are those of `Window` otherwise (tested). No driving
    /// context (SUMO's route lanes) for rule-based drivers: an error.
    Nothing,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScenarioConfig {
    /// Seconds of log replay before the controller takes over.
    pub prime: f64,
    /// Seconds of control at most.
    pub horizon: f64,
    /// Cars to control.
    pub agents: usize,
    pub background: Background,
    /// What SUMO carries of a replayed background (a reactive one is all in SUMO).
    #[serde(default)]
    pub sumo_carries: SumoCarries,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig { prime: 5.0, horizon: 20.0, agents: 1, background: Background::Replay, sumo_carries: SumoCarries::All }
    }
}

impl ScenarioConfig {
    /// Whether SUMO carries the logged cars that are not the window's.
    fn sumo_carries_all(&self) -> bool {
        self.background == Background::Reactive || self.sumo_carries == SumoCarries::All
    }

    /// Whether SUMO carries the window's cars.
    fn sumo_carries_window(&self) -> bool {
        self.sumo_carries_all() || self.sumo_carries == SumoCarries::Window
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Ngsim(#[from] NgsimError),
    #[error(transparent)]
    Control(#[from] ControlError),
}

/// A store in memory, by frame, with each vehicle's extent and route.
pub struct ExpertLog {
    frames: Vec<Vec<ExpertRow>>,
    times: Vec<f64>,
    /// First and last frame of each vehicle.
    extent: HashMap<String, (usize, usize)>,
    /// Edges each vehicle drove, in order.
    routes: HashMap<String, Vec<String>>,
}

impl ExpertLog {
    pub fn load(store: &Path) -> Result<ExpertLog, ScenarioError> {
        let mut log = ExpertLog { frames: Vec::new(), times: Vec::new(), extent: HashMap::new(), routes: HashMap::new() };
        for frame in StoreReader::open(store)? {
            let (time, mut rows) = frame?;
            let f = log.frames.len();
            for r in &rows {
                log.extent.entry(r.vehicle.clone()).and_modify(|e| e.1 = f).or_insert((f, f));
                if let Some(edge) = r.lane.as_deref().filter(|l| !l.starts_with(':')).and_then(|l| l.rsplit_once('_')).map(|(e, _)| e) {
                    let route = log.routes.entry(r.vehicle.clone()).or_default();
                    if route.last().map(String::as_str) != Some(edge) {
                        route.push(edge.to_string());
                    }
                }
            }
            // by vehicle, for `row`'s binary search (a store lists them so already)
            rows.sort_by(|a, b| a.vehicle.cmp(&b.vehicle));
            log.frames.push(rows);
            log.times.push(time);
        }
        Ok(log)
    }

    pub fn frames(&self) -> usize {
        self.frames.len()
    }

    /// The edges a vehicle drove, in order (empty for an unknown id).
    pub fn route(&self, vehicle: &str) -> &[String] {
        self.routes.get(vehicle).map_or(&[][..], |r| r.as_slice())
    }

    /// Every vehicle of the store.
    pub fn vehicles(&self) -> impl Iterator<Item = &str> {
        self.extent.keys().map(|k| k.as_str())
    }

    /// The logged row of a vehicle at a frame.
    pub fn row(&self, frame: usize, vehicle: &str) -> Option<&ExpertRow> {
        let rows = self.frames.get(frame)?;
        rows.binary_search_by(|r| r.vehicle.as_str().cmp(vehicle)).ok().map(|i| &rows[i])
    }

    /// A random window: a start frame and up to `config.agents` cars present
    /// from it to the end of priming and horizon. None if no frame has one.
    pub fn sample(&self, config: &ScenarioConfig, rng: &mut impl Rng) -> Option<Window> {
        let span = ((config.prime + config.horizon) / 0.1).round() as usize;
        if self.frames.len() <= span {
            return None;
        }
        let mut starts: Vec<usize> = (0..self.frames.len() - span).collect();
        starts.shuffle(rng);
        for start in starts.into_iter().take(64) {
            let mut cars: Vec<&str> = self.frames[start]
                .iter()
                .filter(|r| r.class == 2 && self.extent[&r.vehicle].1 >= start + span)
                .map(|r| r.vehicle.as_str())
                .collect();
            if cars.is_empty() {
                continue;
            }
            cars.sort_unstable();
            cars.shuffle(rng);
            cars.truncate(config.agents.max(1));
            cars.sort_unstable();
            return Some(Window { start, controlled: cars.into_iter().map(String::from).collect() });
        }
        None
    }
}

/// Where a scenario starts in the log and which cars the controller drives.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Window {
    pub start: usize,
    pub controlled: Vec<String>,
}

/// Where a logged vehicle is at its row, for `Environment::place`: its pose,
/// and its lane with SUMO's position of its front when the row is on a lane
/// of `road` (not a junction's).
pub fn placement(road: &RoadNetwork, r: &ExpertRow, in_sumo: bool) -> Placement {
    Placement { id: r.vehicle.clone(), x: r.x, y: r.y, heading: r.heading, speed: r.speed, length: r.length, width: r.width, vclass: vclass(r.class), on_lane: sumo_front(road, r), in_sumo }
}

/// The row's lane and where its front is on it in SUMO's lane positions (the
/// store's `s` is the centre's arc length along the lane's drawn centre line,
/// which SUMO scales to the lane's nominal length).
fn sumo_front(road: &RoadNetwork, r: &ExpertRow) -> Option<(LaneIndex, f64)> {
    let lane_id = r.lane.as_deref().filter(|l| !l.starts_with(':'))?;
    let index = road.lane_index(lane_id).ok()?;
    Some((index, road.lane(index).sumo_position(r.s + 0.5 * r.length)))
}

/// Who drives a window's cars after priming.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drivers {
    /// The controller (they are taken over).
    Controller,
    /// SUMO's own car-following and lane-change models (the `sumo` baseline).
    Sumo,
}

/// Resets `env` (an environment on the network alone) with `seed`, replays the
/// log for the priming time and hands the window's cars to the controller.
/// Returns the observations they act on first.
pub fn start(env: &mut Environment, log: &ExpertLog, window: &Window, config: &ScenarioConfig, seed: u64) -> Result<StepResult, ScenarioError> {
    Ok(start_with(env, log, window, config, seed, Drivers::Controller)?.0)
}

/// `start`, with the window's cars driven as `drivers` says. Also returns the
/// window's cars and their keys (those on the road at the takeover).
pub fn start_with(env: &mut Environment, log: &ExpertLog, window: &Window, config: &ScenarioConfig, seed: u64, drivers: Drivers) -> Result<(StepResult, Vec<(String, VehicleKey)>), ScenarioError> {
    if drivers == Drivers::Sumo && !config.sumo_carries_all() {
        return Err(EnvError::Invalid("SUMO's drivers need every replayed car in SUMO (sumo_carries = \"all\")".into()).into());
    }
    env.reset(seed)?;
    let prime = (config.prime / 0.1).round() as usize;
    let window_cars: HashSet<&str> = window.controlled.iter().map(String::as_str).collect();
    let (all, window_too) = (config.sumo_carries_all(), config.sumo_carries_window());
    for f in window.start..window.start + prime {
        env.place(log.frames[f].iter().map(|r| placement(env.road(), r, all || (window_too && window_cars.contains(r.vehicle.as_str())))).collect())?;
        env.step(&[])?;
    }
    let cars: Vec<(String, VehicleKey)> = window.controlled.iter().filter_map(|id| env.placed_key(id).map(|k| (id.clone(), k))).collect();
    let mut acting = Vec::new();
    for id in &window.controlled {
        match drivers {
            Drivers::Controller => {
                let route = drivable_route(env, log, id);
                acting.extend(env.take_over_placed(id, &route)?)
            }
            Drivers::Sumo => {
                let route = drivable_route(env, log, id);
                env.release_placed(id, &route)?
            }
        }
    }
    if config.background == Background::Reactive {
        let others: Vec<String> = log.frames[window.start + prime - 1].iter().map(|r| r.vehicle.clone()).filter(|v| !window.controlled.contains(v)).collect();
        for id in others {
            let route = drivable_route(env, log, &id);
            env.release_placed(&id, &route)?;
        }
    }
    Ok((StepResult { time: env.time(), agents: acting }, cars))
}

/// The log frame the `step`-th control step (0-based) of a window ends on.
pub fn frame_of(window: &Window, config: &ScenarioConfig, step: usize) -> usize {
    window.start + (config.prime / 0.1).round() as usize + step
}

/// One control step: the background moves as the config says, the
/// controlled cars by `actions`.
pub fn advance(env: &mut Environment, log: &ExpertLog, window: &Window, config: &ScenarioConfig, step: usize, actions: &[crate::dynamics::Action]) -> Result<Option<StepResult>, ScenarioError> {
    let f = frame_of(window, config, step);
    if f >= log.frames.len() {
        return Ok(None);
    }
    match config.background {
        Background::Replay => {
            // a set: a frame has hundreds of rows, a window up to 100 cars
            let controlled: HashSet<&str> = window.controlled.iter().map(String::as_str).collect();
            let in_sumo = config.sumo_carries_all();
            env.place(log.frames[f].iter().filter(|r| !controlled.contains(r.vehicle.as_str())).map(|r| placement(env.road(), r, in_sumo)).collect())?;
        }
        Background::Reactive => {
            for r in log.frames[f].iter().filter(|r| log.extent[&r.vehicle].0 == f) {
                add_entering(env, log, r)?;
            }
        }
    }
    Ok(Some(env.step(actions)?))
}

/// A vehicle's logged route up to its first edge SUMO cannot reach from the
/// one before (`RoadNetwork::drivable_prefix`): SUMO drives it that far.
fn drivable_route(env: &Environment, log: &ExpertLog, id: &str) -> Vec<String> {
    let route = log.route(id);
    route[..env.road().drivable_prefix(route)].to_vec()
}

/// A vehicle entering in the log during a reactive scenario: SUMO inserts it
/// there and drives it.
fn add_entering(env: &mut Environment, log: &ExpertLog, r: &ExpertRow) -> Result<(), ScenarioError> {
    let Some((lane, front)) = sumo_front(env.road(), r) else { return Ok(()) };
    let index = env.road().lane(lane).index_in_edge;
    let route = drivable_route(env, log, &r.vehicle);
    if route.is_empty() {
        return Ok(());
    }
    env.add_driven(&r.vehicle, &route, index, front, r.speed, (r.length, r.width), vclass(r.class))?;
    Ok(())
}
