//! The co-simulation environment: SUMO owns the network and the background
//! traffic; this layer takes over chosen vehicles, moves them with the
//! unicycle model from one action each per 0.1 s, and observes every
//! controlled vehicle from one scene snapshot per step.
//!
//! A config with any other step length runs at 0.1 s (SUMO's
//! `--step-length` override). One step, for a config whose SUMO step is 0.1 s / k:
//! 1. k times: integrate every controlled vehicle over one SUMO step and push
//!    its pose and speed (moveToXY keepRoute 2 + setSpeed), then let SUMO step,
//!    so SUMO's own vehicles see the controlled ones and react;
//! 2. read every vehicle in one call, build the scene, derive the kinematics;
//! 3. decide who is done (left the network; optionally collided / off road);
//! 4. take over newly departed vehicles that match the selection;
//! 5. observe every controlled vehicle in parallel.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dynamics::{emergency_accel, Action, ActionBox, UnicycleState, POLICY_STEP, SUBSTEPS_PER_POLICY_STEP};
use crate::features::context::{driving_context, DrivingContext, RouteLane};
use crate::features::FeatureLayout;
use crate::features::{self, Events, Kinematics, MotionTracker, Observation, FEATURE_COUNT};
use crate::math;
use crate::road::{LaneIndex, LanePosition, LaneSpec, RoadError, RoadNetwork};
use crate::scene::{Scene, VehicleKey, VehicleState};
use crate::sumo::{ControlCommand, GuiLaunch, LaunchOptions, Simulation, SumoError, SumoReport, VehicleHandle, VehicleRecord};

mod insertion;
pub mod metrics;
pub use metrics::{BackgroundMetrics, RunMetrics};

/// Where a step's time goes, accumulated over steps (for `bench`).
#[derive(Debug, Clone, Copy, Default)]
pub struct StepTimings {
    pub steps: usize,
    /// Integrating the dynamics and pushing poses into SUMO.
    pub control: Duration,
    /// SUMO's own simulationStep.
    pub sumo_step: Duration,
    /// Reading every vehicle and the collision list.
    pub read: Duration,
    /// Building the scene (locating vehicles, indices) and kinematics.
    pub scene: Duration,
    /// Features and events of the controlled vehicles.
    pub observe: Duration,
    /// Hand-backs and takeovers.
    pub bookkeeping: Duration,
}

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error(transparent)]
    Sumo(#[from] SumoError),
    #[error("road network of '{config}'")]
    Road {
        config: PathBuf,
        #[source]
        source: RoadError,
    },
    #[error(
        "'{config}' has a step length of {step} s; the policy acts every 0.1 s, so the step length must be \
         0.1 s or 0.1 s divided by a whole number (0.05, 0.02, 0.01, ...). Set <step-length value=\"0.1\"/> \
         in the config or pass --step-length 0.1 to SUMO"
    )]
    StepLength { config: PathBuf, step: f64 },
    #[error(
        "'{config}' uses SUMO's sublane model (lateral-resolution {resolution}); libsumo aborts the process when \
         moveToXY meets it, so sumo-gail refuses such configs: remove --lateral-resolution"
    )]
    Sublane { config: PathBuf, resolution: String },
    #[error("got {got} actions for {expected} controlled vehicles")]
    ActionCount { expected: usize, got: usize },
    #[error("vehicle id(s) not in the network: {}", .0.join(", "))]
    UnknownVehicleIds(Vec<String>),
    #[error("invalid vehicle selection: {0}")]
    Selection(String),
    #[error("{0}")]
    Invalid(String),
    #[error(
        "a non-finite action (acceleration {}, turn rate {}) for vehicle '{vehicle}' at t = {time:.1} s",
        action.accel, action.turn_rate
    )]
    NonFiniteAction { vehicle: String, time: f64, action: Action },
}

/// What the environment does with a non-finite action (NaN or infinite).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NonFiniteActions {
    /// Stop with an error naming the vehicle and the time.
    #[default]
    Fail,
    /// Give the vehicle back to SUMO's own models (counted in the step result).
    HandBack,
}

pub type Result<T> = std::result::Result<T, EnvError>;

/// Why a controlled vehicle stopped being controlled (other than a collision
/// or going off road with `end_on_collision` / `end_on_off_road`, which the
/// events say, or a non-finite action).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EndReason {
    /// Its front reached the end of this lane, which leads nowhere: the network's end.
    ReachedEnd { lane: String },
    /// No lane within reach of its position carries it any more.
    NoLaneInReach,
    /// SUMO put it on no lane after it was moved. It is removed: driving on
    /// would be driving where SUMO's own vehicles cannot see it.
    PlacedOnNoLane,
    /// SUMO refused to place it where the dynamics put it (SUMO's message).
    Unplaceable(String),
    /// SUMO removed it itself (it arrived or was teleported).
    RemovedBySumo,
    /// It stood at the end of this lane, which ends while others go on, for
    /// `STRANDED_STEPS`: it goes back to SUMO, whose drivers let SUMO's vehicles in.
    Stranded { lane: String },
    /// It goes to SUMO before the urban junction at the end of this lane (a
    /// traffic light, crossing traffic): the drivers here are highway
    /// drivers. It is taken back after the junction.
    Junction { lane: String },
}

impl EndReason {
    /// Whether the vehicle left the network (it is removed from SUMO) rather
    /// than being handed to SUMO's own drivers.
    pub fn left_network(&self) -> bool {
        !matches!(self, EndReason::Stranded { .. } | EndReason::Junction { .. })
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndReason::ReachedEnd { lane } => write!(f, "reached the end of lane '{lane}'"),
            EndReason::NoLaneInReach => write!(f, "no lane within reach of its position"),
            EndReason::PlacedOnNoLane => write!(f, "SUMO placed it on no lane (lane '', off every road), so SUMO's drivers cannot see it"),
            EndReason::Unplaceable(message) => write!(f, "SUMO could not place it: {message}"),
            EndReason::RemovedBySumo => write!(f, "SUMO removed it (it arrived or was teleported)"),
            EndReason::Stranded { lane } => write!(f, "stranded at the end of lane '{lane}': handed to SUMO"),
            EndReason::Junction { lane } => write!(f, "handed to SUMO before the junction at the end of lane '{lane}'"),
        }
    }
}

/// How far before an urban junction the hand-over happens: at least this, m,
/// and at least `JUNCTION_LEAD_TIME` s at the vehicle's speed.
const JUNCTION_LEAD: f64 = 30.0;
const JUNCTION_LEAD_TIME: f64 = 3.0;
const STRANDED_STEPS: u32 = 30;
/// m: the farthest from its lane's centre a car is handed over before a
/// junction, unless it is within `HANDOVER_LAST` m of the lane's end.
const HANDOVER_OFFSET: f64 = 0.5;
const HANDOVER_LAST: f64 = 10.0;
/// m/s²: how hard a car SUMO does not carry can brake (SUMO's default
/// emergencyDecel for a passenger car).
const DEFAULT_EMERGENCY_DECEL: f64 = 9.0;

/// Which vehicles the controller drives.
#[derive(Debug, Clone, PartialEq)]
pub enum Selection {
    All,
    /// This many, chosen at random (seeded) among those on the road.
    Count(usize),
    /// Each vehicle with this probability (seeded).
    Fraction(f64),
    /// Exactly these SUMO ids.
    Ids(Vec<String>),
    /// Every vehicle of this SUMO vType id.
    VehicleType(String),
}

#[derive(Debug, Clone)]
pub struct EnvConfig {
    pub sumo_config: PathBuf,
    pub seed: u64,
    pub selection: Selection,
    /// Keep applying the selection to vehicles that enter after the first
    /// takeover (a `Count` is topped up as controlled vehicles leave).
    pub takeover_departing: bool,
    /// Seconds SUMO runs alone before the first takeover.
    pub warmup: f64,
    pub end_on_collision: bool,
    pub end_on_off_road: bool,
    pub non_finite_actions: NonFiniteActions,
    /// Give every agent step a `DrivingContext` (neighbouring lanes, route,
    /// curvature ahead) for rule-based controllers; costs a little per step.
    pub driving_context: bool,
    /// Brake beyond the action box, to a vehicle's emergencyDecel, where the
    /// box could not keep it off its leader (`dynamics::emergency_accel`; on
    /// by default: the box bounds what a driver commands, not the brakes).
    pub emergency_braking: bool,
    /// Which computation of the 66 features the observations use (a policy's
    /// file says which it was trained on).
    pub feature_layout: FeatureLayout,
    /// Hand controlled vehicles to SUMO before urban junctions (traffic
    /// lights, crossing traffic) and take them back after.
    pub junction_handover: bool,
    pub action_box: ActionBox,
    /// Extra SUMO command-line options.
    pub sumo_args: Vec<String>,
    /// Silence SUMO's duration statistics.
    pub quiet_sumo: bool,
    /// Show SUMO's warnings on the terminal as they come (they go to the log either way).
    pub live_sumo_warnings: bool,
    /// Run inside sumo-gui (see `crate::sumo::gui`).
    pub gui: Option<GuiLaunch>,
    /// Vehicles the selection never takes (a sweep's system under test,
    /// which SUMO drives): this vType's and these ids.
    pub never_control_type: Option<String>,
    pub never_control_ids: Vec<String>,
    /// SUMO driver parameters (`Simulation::set_vtype_parameter`'s names) set
    /// at the start on every vType but `never_control_type`: the background.
    pub background_parameters: Vec<(String, f64)>,
}

impl EnvConfig {
    /// The values that need no simulation to be checked.
    pub fn validate(&self) -> Result<()> {
        if let Selection::Fraction(f) = self.selection {
            if !(0.0..=1.0).contains(&f) {
                return Err(EnvError::Selection(format!("fraction {f} is not within [0, 1]")));
            }
        }
        if !(self.warmup.is_finite() && self.warmup >= 0.0) {
            return Err(EnvError::Invalid(format!("the warm-up must be a finite number of seconds, 0 or more; got {}", self.warmup)));
        }
        Ok(())
    }

    pub fn new(sumo_config: impl Into<PathBuf>) -> EnvConfig {
        EnvConfig {
            sumo_config: sumo_config.into(),
            seed: 0,
            selection: Selection::All,
            takeover_departing: true,
            warmup: 0.0,
            end_on_collision: false,
            end_on_off_road: false,
            non_finite_actions: NonFiniteActions::Fail,
            driving_context: false,
            emergency_braking: true,
            feature_layout: FeatureLayout::default(),
            junction_handover: true,
            action_box: ActionBox::default(),
            sumo_args: Vec::new(),
            quiet_sumo: false,
            live_sumo_warnings: false,
            gui: None,
            never_control_type: None,
            never_control_ids: Vec::new(),
            background_parameters: Vec::new(),
        }
    }
}

/// A vehicle the controller drives.
#[derive(Debug, Clone)]
pub struct Agent {
    pub key: VehicleKey,
    pub id: String,
    /// The state the dynamics integrate (SUMO is told, not asked).
    pub state: UnicycleState,
    pub length: f64,
    pub width: f64,
    pub taken_over_at: f64,
    /// SUMO's route lanes of the edge it was last on (edge index, lanes):
    /// read again when the edge changes.
    pub route: Option<(usize, Vec<RouteLane>)>,
    /// Policy steps it has stood at the end of a lane that ends.
    pub standing_at_end: u32,
    /// Its route's edges when taken over (empty: unknown), and whether it has
    /// driven off them (SUMO then routes it along the edge it is on).
    pub route_edges: Vec<String>,
    pub off_route: bool,
    /// Whether SUMO carries it; one taken over outside SUMO (a placed vehicle
    /// of `Placement::in_sumo` false) is in the scene alone, at the pose the
    /// dynamics integrate, on the lane it was last located on.
    pub in_sumo: bool,
    last_lane: Option<LaneIndex>,
    /// Its leader when last observed (bumper gap, speed), and how hard it
    /// can brake (its vType's emergencyDecel, m/s²): what the step's
    /// emergency braking decides from; whether the last step braked so.
    leader: Option<(f64, f64)>,
    emergency_decel: f64,
    emergency_braked: bool,
}

/// Where the caller puts a vehicle it drives itself (a replayed log) for the
/// next step: centre pose, SI units. Unknown ids are added to SUMO, unless
/// `in_sumo` says the scene alone holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub id: String,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub length: f64,
    pub width: f64,
    /// SUMO vClass for a vehicle that has to be added ("passenger", "truck", ...).
    pub vclass: &'static str,
    /// Its lane and SUMO's position of its front on it, when known: SUMO then
    /// places it along the lane (`ControlCommand::on_lane`) instead of matching
    /// its pose to the map, which was half of a replayed scene's time. The scene
    /// keeps the pose.
    pub on_lane: Option<(LaneIndex, f64)>,
    /// Whether SUMO carries it. A vehicle SUMO does not carry is in the scene
    /// alone, at this pose (the features see it, a collision with it is a box
    /// overlap), and costs SUMO nothing: no placement, no step, no read.
    pub in_sumo: bool,
}

/// One controlled vehicle's outcome of a step.
#[derive(Debug, Clone)]
pub struct AgentStep {
    pub key: VehicleKey,
    pub id: String,
    /// All zeros for a vehicle that left the network (there is nothing to observe).
    pub observation: Observation,
    pub done: bool,
    /// Taken over in this step (it has not acted yet).
    pub new: bool,
    /// Why it is no longer controlled, when that is not told by the events
    /// (a collision, off road) or by `non_finite_action`.
    pub end_reason: Option<EndReason>,
    /// The non-finite action that made the environment hand the vehicle back
    /// to SUMO (with `NonFiniteActions::HandBack`).
    pub non_finite_action: Option<Action>,
    /// With `EnvConfig::driving_context`: what a rule-based driver decides from.
    pub context: Option<DrivingContext>,
    /// It drove off its route in this step (onto an edge the route does not
    /// take): not an error; SUMO's route follows the edge it drives.
    pub off_route: bool,
}

impl AgentStep {
    pub fn events(&self) -> Events {
        self.observation.events
    }
}

/// What a step (or a reset) returns: every vehicle that was controlled during
/// the step, then the ones taken over at its end. The vehicles that are not
/// done, in this order, are the ones the next step's actions are for.
#[derive(Debug, Clone)]
pub struct StepResult {
    pub time: f64,
    pub agents: Vec<AgentStep>,
}

impl StepResult {
    /// The observations of the vehicles that act next, as a row-major matrix.
    pub fn active_features(&self) -> Vec<f64> {
        self.agents.iter().filter(|a| !a.done).flat_map(|a| a.observation.features).collect()
    }
}

pub struct Environment {
    config: EnvConfig,
    sim: Option<Simulation>,
    road: RoadNetwork,
    sumo_dt: f64,
    sumo_steps_per_policy_step: usize,
    substeps_per_sumo_step: usize,
    /// The config's own step length when SUMO runs at another (see `open`).
    config_step_length: Option<f64>,
    rng: ChaCha8Rng,
    scene: Scene,
    kinematics: Vec<Kinematics>,
    /// SUMO's records, in scene order.
    records: Vec<VehicleRecord>,
    /// Everything one episode accumulates: `reset` starts a new one.
    episode: EpisodeState,
    timings: StepTimings,
    /// SUMO's account of the simulations closed so far (one per reset).
    report: SumoReport,
    /// The agents replay a log's actions (`set_replaying_log`).
    replaying_log: bool,
}

/// The state of one episode, new at each reset.
struct EpisodeState {
    agents: Vec<Agent>,
    tracker: MotionTracker,
    names: HashMap<VehicleKey, String>,
    type_names: HashMap<usize, String>,
    seen: HashSet<VehicleKey>,
    /// Overlaps SUMO's insertion made (see `insertion`).
    insertions: insertion::InsertionOverlaps,
    /// Ever controlled in this episode: a vehicle is taken over at most once.
    controlled_once: HashSet<VehicleKey>,
    /// A vehicle was given to SUMO's drivers in this episode (released,
    /// handed back or added to be driven by SUMO).
    handed_to_sumo: bool,
    /// Ids of an `Ids` selection not seen yet.
    pending_ids: HashSet<String>,
    /// Vehicles the caller places (see `place`), by SUMO id, and their poses for the next step.
    placed: HashMap<String, VehicleKey>,
    placements: Vec<(VehicleKey, Placement)>,
    /// The placed vehicles SUMO does not carry now (see `Placement::in_sumo`).
    outside_sumo: HashSet<VehicleKey>,
    /// Vehicles handed to SUMO before an urban junction, with the lane they
    /// were on: taken back once past it.
    at_junction: HashMap<VehicleKey, LaneIndex>,
}

impl Default for EpisodeState {
    fn default() -> Self {
        EpisodeState {
            agents: Vec::new(),
            tracker: MotionTracker::new(POLICY_STEP),
            names: HashMap::new(),
            type_names: HashMap::new(),
            seen: HashSet::new(),
            insertions: insertion::InsertionOverlaps::default(),
            controlled_once: HashSet::new(),
            handed_to_sumo: false,
            pending_ids: HashSet::new(),
            placed: HashMap::new(),
            placements: Vec::new(),
            outside_sumo: HashSet::new(),
            at_junction: HashMap::new(),
        }
    }
}

impl Environment {
    /// Loads the scenario, runs the warm-up and takes over the first vehicles.
    /// A config whose step length does not divide the policy's 0.1 s runs at
    /// 0.1 s (SUMO's command-line override); `config_step_length` says so.
    pub fn open(mut config: EnvConfig) -> Result<(Environment, StepResult)> {
        config.validate()?;
        // the scenario is checked headless: sumo-gui, never closed, opens once, when it is right
        let mut sim = Simulation::open(&launch_options(&config, config.seed, false))?;
        let mut config_step_length = None;
        let (mut sumo_dt, mut k) = match check_scenario(&mut sim, &config) {
            Err(EnvError::StepLength { step, .. }) => {
                // libsumo holds one simulation per process: the first one goes before the second loads
                drop(sim);
                config.sumo_args.extend(["--step-length".to_string(), format!("{POLICY_STEP}")]);
                config_step_length = Some(step);
                sim = Simulation::open(&launch_options(&config, config.seed, false))?;
                check_scenario(&mut sim, &config)?
            }
            other => other?,
        };
        if config.gui.is_some() {
            drop(sim);
            sim = Simulation::open(&launch_options(&config, config.seed, true))?;
            (sumo_dt, k) = check_scenario(&mut sim, &config)?;
        }
        let road = road_from_sim(&mut sim, &config)?;
        set_background_parameters(&mut sim, &config)?;
        let mut env = Environment {
            config_step_length,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
            sim: Some(sim),
            road,
            sumo_dt,
            sumo_steps_per_policy_step: k,
            substeps_per_sumo_step: SUBSTEPS_PER_POLICY_STEP.div_ceil(k),
            scene: Scene::empty(0.0),
            kinematics: Vec::new(),
            records: Vec::new(),
            episode: EpisodeState::default(),
            timings: StepTimings::default(),
            replaying_log: false,
            report: SumoReport::default(),
        };
        let first = env.start_episode()?;
        Ok((env, first))
    }

    /// How the next steps observe: the feature layout a controller reads, and
    /// whether it needs a `DrivingContext` (evaluation switches controllers
    /// in one environment).
    pub fn set_observation(&mut self, layout: FeatureLayout, driving_context: bool) {
        self.config.feature_layout = layout;
        self.config.driving_context = driving_context;
    }

    /// Whether the agents replay a log's actions (the log's own row of an
    /// evaluation): then they never brake beyond them, whatever
    /// `EnvConfig::emergency_braking` says.
    pub fn set_replaying_log(&mut self, on: bool) {
        self.replaying_log = on;
    }

    /// The selection the next `reset` applies.
    pub fn set_selection(&mut self, selection: Selection) {
        self.config.selection = selection;
    }

    /// Reloads the same scenario with another seed (same network, same selection).
    pub fn reset(&mut self, seed: u64) -> Result<StepResult> {
        // libsumo holds one simulation per process: the old one must be gone first.
        self.close_simulation()?;
        self.config.seed = seed;
        let mut sim = Simulation::open(&launch_options(&self.config, seed, true))?;
        check_scenario(&mut sim, &self.config)?;
        self.sim = Some(sim);
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.scene = Scene::empty(0.0);
        self.episode = EpisodeState::default();
        self.start_episode()
    }

    fn start_episode(&mut self) -> Result<StepResult> {
        self.episode.pending_ids = match &self.config.selection {
            Selection::Ids(ids) => ids.iter().cloned().collect(),
            _ => HashSet::new(),
        };
        let warmup_steps = (self.config.warmup / self.sumo_dt).round() as usize;
        let (begin, end) = (self.sim_mut().time()?, self.end_time()?);
        if let Some(end) = end.filter(|&e| begin + self.config.warmup > e + 1e-9) {
            return Err(EnvError::Invalid(format!(
                "a warm-up of {} s reaches past the end of '{}' (it runs from {begin} s to {end} s)",
                self.config.warmup,
                self.config.sumo_config.display()
            )));
        }
        for _ in 0..warmup_steps {
            self.sim_mut().step()?;
        }
        self.refresh_scene()?;
        // Vehicles present now are "seen": the initial selection handles them.
        let present: Vec<usize> = (0..self.records.len()).collect();
        let mut initial = self.select(&present, true)?;
        initial.sort_by_key(|&i| self.records[i].handle);
        if !self.config.takeover_departing && !self.episode.pending_ids.is_empty() {
            let mut missing: Vec<String> = self.episode.pending_ids.iter().cloned().collect();
            missing.sort();
            return Err(EnvError::UnknownVehicleIds(missing));
        }
        for &i in &initial {
            self.take_over(i)?;
        }
        for r in &self.records {
            self.episode.seen.insert(VehicleKey(r.handle.0));
        }
        self.episode.insertions.note(&self.scene);
        let time = self.scene.time;
        let agents = self.observe_new(self.episode.agents.len() - initial.len(), &self.index_by_key())?;
        Ok(StepResult { time, agents })
    }

    /// Advances 0.1 s: one action per controlled vehicle, in the order of
    /// `agents()`. The stages: screen the actions, drive (integrate, place,
    /// let SUMO step), read the scene, find who is still there, observe and
    /// settle each agent (done or not), take over the vehicles that entered.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult> {
        if actions.len() != self.episode.agents.len() {
            return Err(EnvError::ActionCount { expected: self.episode.agents.len(), got: actions.len() });
        }
        let (actions, handed_back) = self.screen_actions(actions)?;
        let mut lost = self.drive(&actions)?;
        self.refresh_scene()?;
        let t_observe = Instant::now();
        let mut steps = self.observe_handed_back(handed_back);
        let index_of = self.index_by_key();
        let presence = self.presence(&mut lost, &index_of);
        steps.extend(self.settle(presence, &index_of, t_observe)?);
        let t_book = Instant::now();
        steps.extend(self.take_over_entering(&index_of)?);
        for r in &self.records {
            self.episode.seen.insert(VehicleKey(r.handle.0));
        }
        self.episode.insertions.note(&self.scene);
        self.timings.bookkeeping += t_book.elapsed();
        self.timings.steps += 1;
        Ok(StepResult { time: self.scene.time, agents: steps })
    }

    /// Each agent's scene index, or why it is no longer on the network.
    fn presence(&self, lost: &mut HashMap<VehicleKey, String>, index_of: &HashMap<VehicleKey, usize>) -> Vec<std::result::Result<usize, EndReason>> {
        self.episode
            .agents
            .iter()
            .map(|a| match (index_of.get(&a.key), lost.remove(&a.key)) {
                (_, Some(message)) => Err(EndReason::Unplaceable(message)),
                (None, None) => Err(EndReason::RemovedBySumo),
                (Some(&i), None) if self.records.get(i).is_some_and(|r| r.lane.is_none()) => Err(EndReason::PlacedOnNoLane),
                (Some(&i), None) => self.network_exit(i).map_or(Ok(i), Err),
            })
            .collect()
    }

    /// Observes every present agent and decides who is done (gone, stranded,
    /// before a junction, or an event that ends control); hands those back.
    fn settle(&mut self, presence: Vec<std::result::Result<usize, EndReason>>, index_of: &HashMap<VehicleKey, usize>, t_observe: Instant) -> Result<Vec<AgentStep>> {
        let egos: Vec<usize> = presence.iter().filter_map(|p| p.as_ref().ok().copied()).collect();
        let observed = features::observe_all(&self.scene, &self.road, &self.kinematics, &egos, self.config.feature_layout);
        let colliding: Vec<(VehicleKey, usize)> = egos.iter().zip(&observed).filter(|(_, o)| o.events.collision).map(|(&i, _)| (self.scene.vehicles()[i].state.key, i)).collect();
        let inserted_onto = self.episode.insertions.judge(&self.scene, &colliding);
        let mut observed = observed.into_iter();
        let at: Vec<Option<usize>> = presence.iter().map(|p| p.as_ref().ok().copied()).collect();
        let mut contexts = self.contexts(0, &at)?.into_iter();
        self.timings.observe += t_observe.elapsed();
        let t_book = Instant::now();
        let mut steps = Vec::with_capacity(presence.len());
        let mut keep = Vec::with_capacity(self.episode.agents.len());
        for (mut agent, slot) in std::mem::take(&mut self.episode.agents).into_iter().zip(presence) {
            let context = contexts.next().expect("one context slot per agent");
            let (observation, done, end_reason) = match slot {
                Ok(i) => {
                    let mut o = observed.next().expect("one observation per present agent");
                    o.events.emergency_brake = agent.emergency_braked;
                    if inserted_onto.contains(&agent.key) {
                        o.events.collision = false;
                        o.events.insertion_overlap = true;
                    }
                    agent.leader = o.leader;
                    agent.last_lane = self.scene.vehicles()[i].position.map(|p| p.lane);
                    // SUMO cannot take a car it does not carry through a junction
                    let handed = self.stranded(&mut agent, i).or_else(|| if agent.in_sumo { self.before_junction(i) } else { None });
                    let done = handed.is_some() || (self.config.end_on_collision && o.events.collision) || (self.config.end_on_off_road && o.events.off_road);
                    (o, done, handed)
                }
                Err(reason) => (left_network_observation(), true, Some(reason)),
            };
            let off_route = index_of.get(&agent.key).is_some_and(|&i| self.leaves_route(&mut agent, i));
            if done {
                self.hand_back(&agent, observation.events.left_network)?;
                if let (Some(EndReason::Junction { .. }), Some(&i)) = (&end_reason, index_of.get(&agent.key)) {
                    let lane = self.scene.vehicles()[i].position.map_or(usize::MAX, |p| p.lane);
                    self.episode.at_junction.insert(agent.key, lane);
                }
            }
            steps.push(AgentStep { key: agent.key, id: agent.id.clone(), observation, done, new: false, end_reason, non_finite_action: None, context, off_route });
            if !done {
                keep.push(agent);
            }
        }
        self.episode.agents = keep;
        self.timings.bookkeeping += t_book.elapsed();
        Ok(steps)
    }

    /// Takes back the vehicles past their junctions and takes over the ones
    /// that entered (as the selection says); their first observations.
    fn take_over_entering(&mut self, index_of: &HashMap<VehicleKey, usize>) -> Result<Vec<AgentStep>> {
        let before = self.episode.agents.len();
        self.take_back_after_junctions(index_of)?;
        let mut steps = self.observe_new(before, index_of)?;
        if self.config.takeover_departing {
            let fresh: Vec<usize> = (0..self.records.len()).filter(|&i| !self.episode.seen.contains(&VehicleKey(self.records[i].handle.0))).collect();
            let chosen = self.select(&fresh, false)?;
            let before = self.episode.agents.len();
            for &i in &chosen {
                self.take_over(i)?;
            }
            steps.extend(self.observe_new(before, index_of)?);
        }
        Ok(steps)
    }

    /// Phase 1 of a step: integrates every controlled vehicle over each SUMO
    /// step of the policy step, pushes its pose, and lets SUMO step. Returns
    /// the vehicles SUMO could not place, with SUMO's message (they stop
    /// being moved).
    fn drive(&mut self, actions: &[Action]) -> Result<HashMap<VehicleKey, String>> {
        let mut lost: HashMap<VehicleKey, String> = HashMap::new();
        // the lane SUMO had each vehicle on when last read
        let sumo_lane: HashMap<VehicleKey, LaneIndex> = self.records.iter().filter_map(|r| Some((VehicleKey(r.handle.0), r.lane?))).collect();
        for _ in 0..self.sumo_steps_per_policy_step {
            let t0 = Instant::now();
            for (agent, action) in self.episode.agents.iter_mut().zip(actions) {
                if !lost.contains_key(&agent.key) {
                    agent.state = agent.state.advance(*action, self.sumo_dt, self.substeps_per_sumo_step);
                    if let Some(across) = across_junction(&self.road, &agent.state, agent.length, sumo_lane.get(&agent.key).copied()) {
                        agent.state = across;
                    }
                }
            }
            let commands = self.control_commands(&sumo_lane, &lost);
            for failure in self.sim_mut().control(&commands)? {
                lost.insert(VehicleKey(failure.handle.0), failure.message);
            }
            let t1 = Instant::now();
            self.sim_mut().step()?;
            self.timings.control += t1 - t0;
            self.timings.sumo_step += t1.elapsed();
        }
        Ok(lost)
    }

    /// What SUMO is told of each controlled and placed vehicle (not of those
    /// it could not place): the pose, and where it can move the vehicle along
    /// its lane instead of matching the pose to the map (see `lane_start`). A
    /// controlled vehicle goes along its lane while it keeps it (`keeps_lane`).
    fn control_commands(&self, sumo_lane: &HashMap<VehicleKey, LaneIndex>, lost: &HashMap<VehicleKey, String>) -> Vec<ControlCommand> {
        let (road, dt) = (&self.road, self.sumo_dt);
        let lateral_picture = self.sumo_drives_any();
        let agents = self.episode.agents.iter().filter(|a| a.in_sumo && !lost.contains_key(&a.key)).map(|a| {
            let s = &a.state;
            let (sin, cos) = math::sin_cos(s.heading);
            let now = sumo_lane.get(&a.key).copied();
            let front = road.locate(s.x + 0.5 * a.length * cos, s.y + 0.5 * a.length * sin, s.heading, now);
            let on_lane = front
                .filter(|p| keeps_lane(p, lateral_picture))
                .and_then(|p| lane_start(road, now, p.lane, road.lane(p.lane).sumo_position(p.frenet.s), a.length, s.speed, dt));
            // (never a lane off the route: at a diverge both branches overlap)
            let on_route = |l: LaneIndex| !road.lane(l).internal && a.route_edges.iter().any(|e| *e == road.edges()[road.lane(l).edge].id);
            let lane_hint = front.map(|p| p.lane).filter(|&l| on_route(l));
            ControlCommand { handle: VehicleHandle(a.key.0), x: s.x, y: s.y, heading: s.heading, speed: s.speed, length: a.length, on_lane, lane_hint }
        });
        let placed = self.episode.placements.iter().filter(|(_, p)| p.in_sumo).map(|(key, p)| {
            let on_lane = p.on_lane.and_then(|(lane, front)| lane_start(road, sumo_lane.get(key).copied(), lane, front, p.length, p.speed, dt));
            ControlCommand { handle: VehicleHandle(key.0), x: p.x, y: p.y, heading: p.heading, speed: p.speed, length: p.length, on_lane, lane_hint: p.on_lane.map(|(lane, _)| lane) }
        });
        agents.chain(placed).collect()
    }

    /// Whether SUMO drives a vehicle of its own in this episode (its drivers
    /// perceive the others): one of the config's that was never controlled or
    /// placed, or one handed to it.
    fn sumo_drives_any(&self) -> bool {
        self.episode.handed_to_sumo || self.records.iter().any(|r| !self.episode.controlled_once.contains(&VehicleKey(r.handle.0)))
    }

    /// Clips the actions into the box, and brakes beyond it where a car could
    /// otherwise not keep off its leader (`emergency_accel`: the box is the
    /// policy's, the brakes are the car's). A non-finite one is an error or, with
    /// `NonFiniteActions::HandBack`, gives its vehicle back to SUMO before the
    /// step: those vehicles come back with their action, and are no agents now.
    fn screen_actions(&mut self, actions: &[Action]) -> Result<(Vec<Action>, Vec<(Agent, Action)>)> {
        let finite = |a: &Action| a.accel.is_finite() && a.turn_rate.is_finite();
        if let Some(i) = actions.iter().position(|a| !finite(a)) {
            if self.config.non_finite_actions == NonFiniteActions::Fail {
                return Err(EnvError::NonFiniteAction { vehicle: self.episode.agents[i].id.clone(), time: self.scene.time, action: actions[i] });
            }
        }
        let mut kept = Vec::with_capacity(actions.len());
        let mut handed_back = Vec::new();
        for (mut agent, action) in std::mem::take(&mut self.episode.agents).into_iter().zip(actions) {
            if finite(action) {
                let mut action = self.config.action_box.clip(*action);
                let brake = emergency_accel(action.accel, agent.state.speed, agent.leader, -self.config.action_box.accel.0, agent.emergency_decel).filter(|_| self.config.emergency_braking && !self.replaying_log);
                agent.emergency_braked = brake.is_some();
                action.accel = brake.unwrap_or(action.accel);
                kept.push(action);
                self.episode.agents.push(agent);
            } else {
                self.hand_back(&agent, false)?;
                handed_back.push((agent, *action));
            }
        }
        Ok((kept, handed_back))
    }

    /// The step results of vehicles handed back for a non-finite action:
    /// observed where SUMO drove them (if still there), done.
    fn observe_handed_back(&self, handed_back: Vec<(Agent, Action)>) -> Vec<AgentStep> {
        handed_back
            .into_iter()
            .map(|(agent, action)| {
                let observation = match self.scene_index(agent.key) {
                    Some(i) => self.observe(&[i]).pop().expect("one observation"),
                    None => left_network_observation(),
                };
                AgentStep { key: agent.key, id: agent.id, observation, done: true, new: false, end_reason: None, non_finite_action: Some(action), context: None, off_route: false }
            })
            .collect()
    }

    /// Sets where the caller's own vehicles (a replayed log) are after the next
    /// step. Vehicles not placed before are added (to SUMO if `in_sumo`);
    /// vehicles placed before but not now are removed; a vehicle SUMO carried
    /// and now does not leaves SUMO (it keeps its key: its history goes on),
    /// one it did not carry and now does enters it. Returns the placements that
    /// no lane can carry (nothing is added for them).
    pub fn place(&mut self, placements: Vec<Placement>) -> Result<Vec<Placement>> {
        let mut refused = Vec::new();
        let mut placed_now: HashSet<VehicleKey> = HashSet::with_capacity(placements.len());
        let mut outside = HashSet::new();
        self.episode.placements.clear();
        for p in placements {
            let known = self.episode.placed.get(&p.id).copied();
            let carried = known.is_some_and(|k| !self.episode.outside_sumo.contains(&k));
            let key = match (known, p.in_sumo) {
                (Some(k), true) if carried => Some(k),
                (_, true) => self.add_placed(&p)?,
                (Some(k), false) => {
                    if carried {
                        self.remove_from_sumo(k)?;
                    }
                    Some(k)
                }
                (None, false) => match self.road.locate(p.x, p.y, p.heading, None) {
                    Some(_) => Some(self.new_outside_key(&p.id)?),
                    None => None,
                },
            };
            let Some(key) = key else {
                refused.push(p);
                continue;
            };
            if known.is_none() {
                self.episode.placed.insert(p.id.clone(), key);
            }
            if !p.in_sumo {
                outside.insert(key);
            }
            placed_now.insert(key);
            self.episode.placements.push((key, p));
        }
        let gone: Vec<VehicleKey> = self.episode.placed.values().copied().filter(|k| !placed_now.contains(k)).collect();
        self.episode.placed.retain(|_, key| placed_now.contains(key));
        for key in gone {
            if !self.episode.outside_sumo.contains(&key) {
                self.remove_from_sumo(key)?;
            }
        }
        self.episode.outside_sumo = outside;
        Ok(refused)
    }

    /// Adds a placed vehicle to SUMO, on the edge its pose is on, out of
    /// SUMO's models; None if no lane carries the pose.
    fn add_placed(&mut self, p: &Placement) -> Result<Option<VehicleKey>> {
        let Some(pos) = self.road.locate(p.x, p.y, p.heading, None) else { return Ok(None) };
        let edge = self.road.edges()[self.road.lane(pos.lane).edge].id.clone();
        let handle = self.sim_mut().add_vehicle(&p.id, &[edge], (p.length, p.width), p.vclass, None, p.speed)?;
        // SUMO's models must not change the logged speed or lane.
        self.sim_mut().take_over(handle)?;
        let key = VehicleKey(handle.0);
        // never taken over by the selection: the caller drives it
        self.episode.controlled_once.insert(key);
        self.episode.seen.insert(key);
        Ok(Some(key))
    }

    /// The key of a placed vehicle SUMO does not carry: the handle SUMO would
    /// give it, so that it keeps its history if it enters SUMO later.
    fn new_outside_key(&mut self, id: &str) -> Result<VehicleKey> {
        let key = VehicleKey(self.sim_mut().vehicle_key(id)?.0);
        self.episode.controlled_once.insert(key);
        self.episode.seen.insert(key);
        Ok(key)
    }

    /// Takes a placed vehicle out of SUMO (if SUMO still has it).
    fn remove_from_sumo(&mut self, key: VehicleKey) -> Result<()> {
        if !self.records.iter().any(|r| r.handle.0 == key.0) {
            return Ok(());
        }
        match self.sim_mut().remove(VehicleHandle(key.0)) {
            Ok(()) | Err(SumoError::Call { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }

    /// Hands a placed vehicle to the controller: from the next step on it acts
    /// like any controlled vehicle, starting from its last placement, on
    /// `route` (as for `release_placed`: a placed vehicle's SUMO route is the
    /// edge it was first placed on, and a driver that reads its route would
    /// brake for that edge's end). Returns its observation in the current
    /// scene (`new`: it has not acted yet).
    pub fn take_over_placed(&mut self, id: &str, route: &[String]) -> Result<Option<AgentStep>> {
        let Some(&key) = self.episode.placed.get(id) else { return Ok(None) };
        let outside = self.episode.outside_sumo.remove(&key);
        let route_edges = self.route_from_here(key, route);
        self.episode.placed.remove(id);
        let Some(at) = self.episode.placements.iter().position(|(k, _)| *k == key) else { return Ok(None) };
        let (_, p) = self.episode.placements.remove(at);
        // gone from SUMO since the last step: no agent (an agent without an
        // observation would leave the caller's actions one short)
        let Some(i) = self.scene_index(key) else { return Ok(None) };
        let emergency_decel = if outside { DEFAULT_EMERGENCY_DECEL } else { self.sim_mut().emergency_decel(VehicleHandle(key.0))? };
        self.episode.agents.push(Agent {
            key,
            id: p.id.clone(),
            state: UnicycleState { x: p.x, y: p.y, heading: p.heading, speed: p.speed },
            length: p.length,
            width: p.width,
            taken_over_at: self.scene.time,
            route: None,
            standing_at_end: 0,
            route_edges,
            off_route: false,
            in_sumo: !outside,
            last_lane: self.scene.vehicles()[i].position.map(|p| p.lane),
            leader: None,
            emergency_decel,
            emergency_braked: false,
        });
        let observation = self.observe(&[i]).pop().expect("one observation");
        self.episode.agents.last_mut().expect("just pushed").leader = observation.leader;
        Ok(Some(AgentStep { key, id: p.id, observation, done: false, new: true, end_reason: None, non_finite_action: None, context: None, off_route: false }))
    }

    /// Gives a placed vehicle to SUMO's own driver models, on `route` (its
    /// part from the vehicle's current edge on; just that edge if the route
    /// does not pass it).
    pub fn release_placed(&mut self, id: &str, route: &[String]) -> Result<()> {
        let Some(key) = self.placed_in_sumo(id)? else { return Ok(()) };
        self.episode.placed.remove(id);
        self.episode.placements.retain(|(k, _)| *k != key);
        self.route_from_here(key, route);
        self.episode.handed_to_sumo = true;
        match self.sim_mut().release(VehicleHandle(key.0)) {
            Ok(()) | Err(SumoError::Call { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }

    /// The key of a placed vehicle, if placed; an error if SUMO does not carry
    /// it (SUMO's models cannot drive it from there).
    fn placed_in_sumo(&self, id: &str) -> Result<Option<VehicleKey>> {
        match self.episode.placed.get(id) {
            Some(key) if self.episode.outside_sumo.contains(key) => Err(EnvError::Invalid(format!("vehicle '{id}' is placed outside SUMO (Placement::in_sumo): SUMO cannot drive it"))),
            other => Ok(other.copied()),
        }
    }

    /// The lane of scene vehicle `i`: SUMO's for one it carries, the scene's own otherwise.
    fn lane_of(&self, i: usize) -> Option<LaneIndex> {
        match self.records.get(i) {
            Some(r) => r.lane,
            None => self.scene.vehicles()[i].position.map(|p| p.lane),
        }
    }

    /// Gives a vehicle the part of `route` from its current edge on (just that
    /// edge if the route does not pass it) and returns what it got (empty
    /// when it is on a junction or no lane, or SUMO refused: it keeps its own).
    fn route_from_here(&mut self, key: VehicleKey, route: &[String]) -> Vec<String> {
        let at = self.scene_index(key);
        let current = at.and_then(|i| self.lane_of(i)).map(|l| self.road.edges()[self.road.lane(l).edge].id.clone());
        let Some(edge) = current.filter(|e| !e.starts_with(':')) else { return Vec::new() };
        let rest: Vec<String> = match route.iter().position(|e| *e == edge) {
            Some(k) => route[k..].to_vec(),
            None => vec![edge],
        };
        if at.is_some_and(|i| self.records.get(i).is_none()) {
            // outside SUMO: the route is the agent's own
            return rest;
        }
        match self.sim_mut().set_route(VehicleHandle(key.0), &rest) {
            Ok(()) => rest,
            Err(_) => Vec::new(),
        }
    }

    /// Adds a vehicle that SUMO inserts and drives itself: on `route`, entering
    /// lane `lane_index` of its first edge with the front at `front_pos`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_driven(&mut self, id: &str, route: &[String], lane_index: usize, front_pos: f64, speed: f64, size: (f64, f64), vclass: &str) -> Result<VehicleKey> {
        let handle = self.sim_mut().add_vehicle(id, route, size, vclass, Some((lane_index, front_pos)), speed)?;
        let key = VehicleKey(handle.0);
        self.episode.controlled_once.insert(key);
        self.episode.seen.insert(key);
        self.episode.handed_to_sumo = true;
        Ok(key)
    }

    /// Every scene vehicle's index, by key (for lookups of many vehicles).
    fn index_by_key(&self) -> HashMap<VehicleKey, usize> {
        self.scene.vehicles().iter().enumerate().map(|(i, v)| (v.state.key, i)).collect()
    }

    /// The scene index of a vehicle, by key.
    pub fn scene_index(&self, key: VehicleKey) -> Option<usize> {
        self.scene.vehicles().iter().position(|v| v.state.key == key)
    }

    /// The key of a vehicle the caller placed.
    pub fn placed_key(&self, id: &str) -> Option<VehicleKey> {
        self.episode.placed.get(id).copied()
    }

    /// Observations of any vehicles of the current scene (by scene index), with
    /// the same code that observes controlled vehicles.
    pub fn observe(&self, scene_indices: &[usize]) -> Vec<Observation> {
        features::observe_all(&self.scene, &self.road, &self.kinematics, scene_indices, self.config.feature_layout)
    }

    /// Accumulated step timings since the last `take_timings`.
    pub fn take_timings(&mut self) -> StepTimings {
        std::mem::take(&mut self.timings)
    }

    /// The vehicles the next step's actions are for, in order.
    pub fn agents(&self) -> &[Agent] {
        &self.episode.agents
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn road(&self) -> &RoadNetwork {
        &self.road
    }

    /// SUMO's own record of scene vehicle `i` (lane id, lane position, type);
    /// None for a vehicle SUMO does not carry (`Placement::in_sumo`, `Agent::in_sumo`).
    pub fn record(&self, i: usize) -> Option<&VehicleRecord> {
        self.records.get(i)
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.scene.time
    }

    /// The config's end time, if it has one.
    pub fn end_time(&mut self) -> Result<Option<f64>> {
        let t = self.sim_mut().end_time()?;
        Ok((t >= 0.0).then_some(t))
    }

    /// True when SUMO has no vehicle left to simulate or its end time is reached.
    pub fn is_finished(&mut self) -> Result<bool> {
        let time = self.scene.time;
        let end = self.end_time()?;
        Ok(end.is_some_and(|e| time >= e - 1e-9) || self.sim_mut().expected_vehicles()? == 0)
    }

    /// Ids of an `Ids` selection that never appeared.
    pub fn unmatched_ids(&self) -> Vec<String> {
        let mut v: Vec<String> = self.episode.pending_ids.iter().cloned().collect();
        v.sort();
        v
    }

    pub fn sumo_step_length(&self) -> f64 {
        self.sumo_dt
    }

    /// The config's step length when it does not divide the policy step and
    /// SUMO runs at the policy's 0.1 s instead.
    pub fn config_step_length(&self) -> Option<f64> {
        self.config_step_length
    }

    /// The SUMO id of a vehicle of the scene.
    pub fn vehicle_id(&mut self, key: VehicleKey) -> Result<&str> {
        if !self.episode.names.contains_key(&key) {
            let id = self.sim_mut().vehicle_id(VehicleHandle(key.0))?;
            self.episode.names.insert(key, id);
        }
        Ok(&self.episode.names[&key])
    }

    /// The SUMO vType id of a record's type index.
    pub fn vehicle_type(&mut self, vtype: usize) -> Result<&str> {
        if !self.episode.type_names.contains_key(&vtype) {
            let name = self.sim_mut().vtype_name(vtype)?;
            self.episode.type_names.insert(vtype, name);
        }
        Ok(&self.episode.type_names[&vtype])
    }

    /// The live simulation, for callers that need SUMO itself (benchmarks, tests).
    pub fn simulation(&mut self) -> &mut Simulation {
        self.sim_mut()
    }

    /// Closes SUMO and returns its account of every simulation this
    /// environment ran (vehicles it dropped, its warnings; the log text of the last).
    pub fn close(mut self) -> Result<SumoReport> {
        self.close_simulation()?;
        Ok(std::mem::take(&mut self.report))
    }

    fn close_simulation(&mut self) -> Result<()> {
        if let Some(sim) = self.sim.take() {
            // On failure the returned handle is dropped, which closes it once more.
            let report = sim.close().map_err(|(_, e)| e)?;
            self.report.merge(report);
        }
        Ok(())
    }

    fn sim_mut(&mut self) -> &mut Simulation {
        self.sim.as_mut().expect("the environment always holds a simulation between calls")
    }

    /// Reads SUMO's state and rebuilds the scene; controlled vehicles take the
    /// pose the dynamics integrated (SUMO was told exactly that).
    fn refresh_scene(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let mut records = std::mem::take(&mut self.records);
        let sim = self.sim_mut();
        sim.read_vehicles(&mut records)?;
        let time = sim.time()?;
        let t1 = Instant::now();
        self.timings.read += t1 - t0;
        let controlled: HashMap<VehicleKey, &Agent> = self.episode.agents.iter().map(|a| (a.key, a)).collect();
        let placed: HashMap<VehicleKey, &Placement> = self.episode.placements.iter().map(|(k, p)| (*k, p)).collect();
        let states: Vec<VehicleState> = records
            .iter()
            .map(|r| {
                let key = VehicleKey(r.handle.0);
                let mut s = VehicleState {
                    key,
                    x: r.x,
                    y: r.y,
                    heading: r.heading,
                    speed: r.speed,
                    accel: r.accel,
                    length: r.length,
                    width: r.width,
                    lane_hint: r.lane,
                    blinker: r.blinker,
                    sumo_driven: true,
                };
                if let Some(a) = controlled.get(&key) {
                    // (SUMO's lane-change model does not drive it: its blinker says nothing)
                    s.blinker = 0;
                    s.sumo_driven = false;
                    s.x = a.state.x;
                    s.y = a.state.y;
                    s.heading = a.state.heading;
                    s.speed = a.state.speed;
                } else if let Some(p) = placed.get(&key) {
                    s.blinker = 0;
                    s.sumo_driven = false;
                    s.x = p.x;
                    s.y = p.y;
                    s.heading = p.heading;
                    s.speed = p.speed;
                }
                s
            })
            .chain(self.episode.placements.iter().filter(|(_, p)| !p.in_sumo).map(|(key, p)| outside_state(*key, p)))
            .chain(self.episode.agents.iter().filter(|a| !a.in_sumo).map(outside_agent_state))
            .collect();
        self.scene = Scene::new(time, states, &self.road);
        self.kinematics = self.episode.tracker.update(&self.scene);
        self.timings.scene += t1.elapsed();
        self.records = records;
        Ok(())
    }

    /// Why a controlled vehicle goes to SUMO now, if it is about to enter an
    /// urban junction (on a normal lane whose end is one, close to it).
    fn before_junction(&self, i: usize) -> Option<EndReason> {
        if !self.config.junction_handover {
            return None;
        }
        let v = &self.scene.vehicles()[i];
        let p = v.position?;
        let lane = self.road.lane(p.lane);
        let ahead = lane.centre.length() - p.frenet.s;
        // a car across two lanes goes on to its lane's centre first, while
        // there is room: SUMO keeps a car's lateral offset (it drove on
        // across the junction 1.4 m off centre, into a car beside it)
        let centred = p.frenet.offset.abs() < HANDOVER_OFFSET || ahead < HANDOVER_LAST;
        (lane.urban && !lane.internal && centred && ahead < JUNCTION_LEAD.max(JUNCTION_LEAD_TIME * v.state.speed)).then(|| EndReason::Junction { lane: lane.id.clone() })
    }

    /// Takes back the vehicles handed to SUMO before a junction once SUMO has
    /// them on a normal lane past it (not about to enter another). Those that
    /// left the network meanwhile are forgotten.
    fn take_back_after_junctions(&mut self, index_of: &HashMap<VehicleKey, usize>) -> Result<()> {
        if self.episode.at_junction.is_empty() {
            return Ok(());
        }
        let mut back = Vec::new();
        self.episode.at_junction.retain(|key, handed_on| {
            let Some(&i) = index_of.get(key) else { return false };
            let Some(lane) = self.records.get(i).and_then(|r| r.lane) else { return true };
            let l = self.road.lane(lane);
            let v = &self.scene.vehicles()[i];
            // past the junction, out of the turn: on the lane's centre and along it
            let on = self.road.project_on(lane, v.state.x, v.state.y, v.state.heading).frenet;
            let past = !l.internal && lane != *handed_on && on.s > 10.0 && on.offset.abs() < 0.5 && on.heading.abs() < 0.1;
            let clear = !(l.urban && l.centre.length() - on.s < JUNCTION_LEAD.max(JUNCTION_LEAD_TIME * v.state.speed));
            if past && clear && v.position.is_some() {
                back.push(i);
                false
            } else {
                true
            }
        });
        for i in back {
            self.take_over(i)?;
        }
        Ok(())
    }

    /// Counts the steps a controlled vehicle stands at the end of a lane that
    /// ends, or where its lane stops carrying its route with a change still
    /// to make (IDM + MOBIL waits there for a gap, as SUMO's drivers do);
    /// after `STRANDED_STEPS` it is stranded (the reason, for a hand-back:
    /// SUMO's drivers, whose followers make room, make the change).
    fn stranded(&self, agent: &mut Agent, i: usize) -> Option<EndReason> {
        let v = &self.scene.vehicles()[i];
        let route_end = |p: &LanePosition| agent.route.as_ref().and_then(|(_, lanes)| lanes.iter().find(|r| r.lane == p.lane && r.offset != 0)).map(|r| r.length);
        let at_end = v.position.filter(|_| v.state.speed < 0.5).filter(|p| {
            let end = if self.road.is_dropped(p.lane) { Some(self.road.lane(p.lane).centre.length()) } else { route_end(p) };
            end.is_some_and(|end| end - (p.frenet.s + 0.5 * v.state.length) < 8.0)
        });
        agent.standing_at_end = if at_end.is_some() { agent.standing_at_end + 1 } else { 0 };
        (agent.standing_at_end >= STRANDED_STEPS).then(|| EndReason::Stranded { lane: self.road.lane(at_end.expect("at the end").lane).id.clone() })
    }

    /// Why controlled scene vehicle `i` has left the network, if it has: its
    /// front would pass the end of a lane with no successor within the next
    /// step (removing it a step early keeps SUMO from braking it to a stop at
    /// the lane's end), or no lane carries it any more.
    fn network_exit(&self, i: usize) -> Option<EndReason> {
        let v = &self.scene.vehicles()[i];
        match v.position {
            None => Some(EndReason::NoLaneInReach),
            Some(p) => {
                let lane = self.road.lane(p.lane);
                let front_next_step = p.frenet.s + 0.5 * v.state.length + v.state.speed * POLICY_STEP;
                // the end of a lane that ends while others go on is not the network's
                let exit = lane.successors.is_empty() && !self.road.is_dropped(p.lane);
                (exit && front_next_step >= lane.centre.length()).then(|| EndReason::ReachedEnd { lane: lane.id.clone() })
            }
        }
    }

    /// Applies the selection to scene vehicles `candidates`; `initial` is the
    /// first takeover of the episode.
    fn select(&mut self, candidates: &[usize], initial: bool) -> Result<Vec<usize>> {
        let mut eligible: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&i| {
                let key = VehicleKey(self.records[i].handle.0);
                self.scene.vehicles()[i].position.is_some() && !self.episode.controlled_once.contains(&key)
            })
            .collect();
        // the system under test stays SUMO's
        if self.config.never_control_type.is_some() || !self.config.never_control_ids.is_empty() {
            let mut kept = Vec::with_capacity(eligible.len());
            for i in eligible {
                if !self.never_controlled(i)? {
                    kept.push(i);
                }
            }
            eligible = kept;
        }
        Ok(match self.config.selection.clone() {
            Selection::All => eligible,
            Selection::Count(n) => {
                let room = n.saturating_sub(self.episode.agents.len());
                if initial {
                    rand::seq::index::sample(&mut self.rng, eligible.len(), room.min(eligible.len()))
                        .into_iter()
                        .map(|k| eligible[k])
                        .collect()
                } else {
                    eligible.into_iter().take(room).collect()
                }
            }
            Selection::Fraction(f) => eligible.into_iter().filter(|_| self.rng.gen_bool(f)).collect(),
            Selection::Ids(_) => {
                let mut chosen = Vec::new();
                for i in eligible {
                    let id = self.vehicle_id(VehicleKey(self.records[i].handle.0))?.to_string();
                    if self.episode.pending_ids.remove(&id) {
                        chosen.push(i);
                    }
                }
                chosen
            }
            Selection::VehicleType(t) => {
                let mut chosen = Vec::new();
                for i in eligible {
                    if self.vehicle_type(self.records[i].vtype)? == t {
                        chosen.push(i);
                    }
                }
                chosen
            }
        })
    }

    /// Whether scene vehicle `i` is one the selection must leave to SUMO.
    fn never_controlled(&mut self, i: usize) -> Result<bool> {
        if let Some(t) = self.config.never_control_type.clone() {
            if self.vehicle_type(self.records[i].vtype)? == t {
                return Ok(true);
            }
        }
        if self.config.never_control_ids.is_empty() {
            return Ok(false);
        }
        let id = self.vehicle_id(VehicleKey(self.records[i].handle.0))?.to_string();
        Ok(self.config.never_control_ids.contains(&id))
    }

    fn take_over(&mut self, i: usize) -> Result<()> {
        let r = self.records[i];
        let key = VehicleKey(r.handle.0);
        self.sim_mut().take_over(r.handle)?;
        let route_edges = self.sim_mut().route(r.handle)?;
        let emergency_decel = self.sim_mut().emergency_decel(r.handle)?;
        let id = self.vehicle_id(key)?.to_string();
        self.episode.controlled_once.insert(key);
        self.episode.agents.push(Agent {
            key,
            id,
            state: UnicycleState { x: r.x, y: r.y, heading: r.heading, speed: r.speed },
            length: r.length,
            width: r.width,
            taken_over_at: self.scene.time,
            route: None,
            standing_at_end: 0,
            route_edges,
            off_route: false,
            in_sumo: true,
            last_lane: r.lane,
            leader: None,
            emergency_decel,
            emergency_braked: false,
        });
        Ok(())
    }

    /// Whether the agent, at scene index `i`, drove off its route in this
    /// step: onto a normal edge its route does not take (once per agent).
    fn leaves_route(&self, agent: &mut Agent, i: usize) -> bool {
        if agent.off_route || agent.route_edges.is_empty() {
            return false;
        }
        let Some(lane) = self.lane_of(i) else { return false };
        let l = self.road.lane(lane);
        if l.internal || agent.route_edges.contains(&self.road.edges()[l.edge].id) {
            return false;
        }
        agent.off_route = true;
        true
    }

    /// Observations of the agents from index `from` on (just taken over);
    /// `index_of` is the current scene's `index_by_key`.
    fn observe_new(&mut self, from: usize, index_of: &HashMap<VehicleKey, usize>) -> Result<Vec<AgentStep>> {
        if from == self.episode.agents.len() {
            return Ok(Vec::new());
        }
        let egos: Vec<usize> = self.episode.agents[from..].iter().map(|a| index_of[&a.key]).collect();
        let observed = features::observe_all(&self.scene, &self.road, &self.kinematics, &egos, self.config.feature_layout);
        let mut observed = observed;
        for (a, o) in self.episode.agents[from..].iter_mut().zip(&mut observed) {
            a.leader = o.leader;
            // a car taken over overlapping another was put there by SUMO
            if o.events.collision {
                o.events.collision = false;
                o.events.insertion_overlap = true;
            }
        }
        let contexts = self.contexts(from, &egos.iter().map(|&i| Some(i)).collect::<Vec<_>>())?;
        Ok(self.episode.agents[from..]
            .iter()
            .zip(observed)
            .zip(contexts)
            .map(|((a, observation), context)| AgentStep { key: a.key, id: a.id.clone(), observation, done: false, new: true, end_reason: None, non_finite_action: None, context, off_route: false })
            .collect())
    }

    /// The driving contexts of the agents from `from` on, at scene indices
    /// `at` (None: not on the road); all None unless the config asks for them.
    /// SUMO's route lanes are read once per agent and edge.
    fn contexts(&mut self, from: usize, at: &[Option<usize>]) -> Result<Vec<Option<DrivingContext>>> {
        if !self.config.driving_context {
            return Ok(vec![None; at.len()]);
        }
        for (k, i) in at.iter().enumerate() {
            if !self.episode.agents[from + k].in_sumo {
                return Err(EnvError::Invalid(format!("vehicle '{}' is driven outside SUMO: a driving context needs SUMO's route lanes (sumo_carries \"window\" or \"all\")", self.episode.agents[from + k].id)));
            }
            let Some(lane) = i.and_then(|i| self.records[i].lane) else { continue };
            let l = self.road.lane(lane);
            // on a junction lane SUMO's best lanes describe the edge to come: keep the last edge's
            if l.internal || self.episode.agents[from + k].route.as_ref().is_some_and(|(e, _)| *e == l.edge) {
                continue;
            }
            let edge = l.edge;
            let handle = VehicleHandle(self.episode.agents[from + k].key.0);
            let best = self.sim_mut().best_lanes(handle)?;
            let lanes = best.into_iter().map(|b| RouteLane { lane: b.lane, length: b.length, offset: b.offset, next: b.next }).collect();
            self.episode.agents[from + k].route = Some((edge, lanes));
        }
        let (scene, road, agents) = (&self.scene, &self.road, &self.episode.agents[from..]);
        use rayon::prelude::*;
        Ok(at
            .par_iter()
            .enumerate()
            .map(|(k, i)| i.and_then(|i| driving_context(scene, road, i, agents[k].route.as_ref().map_or(&[][..], |(_, r)| r.as_slice()))))
            .collect())
    }

    /// A done vehicle goes back to SUMO's models, or out of the simulation if
    /// it left the network (past its end, or where SUMO could not place it) or
    /// if SUMO does not carry the placed vehicles around it (its models would
    /// drive it through them).
    fn hand_back(&mut self, agent: &Agent, left_network: bool) -> Result<()> {
        let handle = VehicleHandle(agent.key.0);
        if !self.records.iter().any(|r| r.handle == handle) {
            return Ok(());
        }
        if !left_network && agent.off_route {
            // off its route, SUMO has it on a one-edge route: give it one to where it was going
            // (a destination it cannot reach keeps the one edge, at whose end it arrives)
            if let Some(target) = agent.route_edges.last() {
                let _ = self.sim_mut().change_target(handle, target);
            }
        }
        let blind = !self.episode.outside_sumo.is_empty();
        self.episode.handed_to_sumo |= !(left_network || blind);
        let sim = self.sim_mut();
        let result = if left_network || blind { sim.remove(handle) } else { sim.release(handle) };
        match result {
            // SUMO may have dropped the vehicle in the meantime: not an error.
            Ok(()) | Err(SumoError::Call { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }
}

/// How far from its lane's centre line (m) and its heading (rad) a controlled
/// vehicle's front may be for SUMO to move it along the lane where SUMO's
/// lateral picture is seen (see `keeps_lane`).
const MOVE_TO_OFFSET: f64 = 0.3;
const MOVE_TO_HEADING: f64 = 0.1;

/// Whether SUMO may move a controlled vehicle along the lane its front is
/// nearest (moveTo) instead of by its pose (moveToXY: SUMO's map matching,
/// 10-20 us a car where moveTo costs a few). Either way SUMO has it on that
/// lane at the right position along it; moveTo shows it on the lane's heading,
/// at the lateral offset the last pose gave it, and SUMO's lane changer treats
/// it as one of its own cars (moveToXY's as remote-controlled). Where SUMO
/// drives cars of its own, which react to it (`lateral_picture`), only a car
/// close to its lane's centre line goes by moveTo, so that one changing lanes
/// or leaving the road is seen as it goes; with no one in SUMO to see it (a
/// replayed background: every car controlled or placed) every car on its edge
/// does, and sumo-gui shows such cars on their lanes' headings. The GUI
/// itself changes nothing.
fn keeps_lane(front: &LanePosition, lateral_picture: bool) -> bool {
    !lateral_picture || (front.frenet.offset.abs() <= MOVE_TO_OFFSET && front.frenet.heading.abs() <= MOVE_TO_HEADING)
}

/// Where a vehicle of `length` whose front is to be at `front` (SUMO's
/// position on `lane`) after the step starts the step, where SUMO can move it
/// there along the lane (moveTo, no map matching; the step then drives it
/// Euler's speed x dt): only on the edge SUMO had it on (`sumo_lane`'s;
/// moveToXY changes edges), on a normal lane, not within a metre of the lane's
/// end (a car on the last edge of its route would arrive there and leave), and
/// all of it on the lane (SUMO lays the rest of a car moved to a lane's start
/// over a lane before it of its own choosing: at a diverge, the other
/// branch's, where it then reports collisions with cars 25 m away).
fn lane_start(road: &RoadNetwork, sumo_lane: Option<LaneIndex>, lane: LaneIndex, front: f64, length: f64, speed: f64, dt: f64) -> Option<(LaneIndex, f64)> {
    let l = road.lane(lane);
    let on_its_edge = sumo_lane.is_some_and(|now| road.lane(now).edge == l.edge);
    let start = front - speed.max(0.0) * dt;
    (on_its_edge && !l.internal && start >= length && front <= l.nominal_length - 1.0).then_some((lane, start))
}

/// A controlled car's pose once its front has run past (or within a metre
/// of) the end of its lane where no internal lane leads across the junction (a network built without
/// internal links): on the successor lane nearest its front, as far along it
/// (and as far off its centre, at the same relative heading) as it ran past
/// the end. SUMO moves its own cars across such a junction in no time; a car
/// driving through the junction's area is on no lane, and SUMO takes it off
/// the road. None where there is no such gap.
fn across_junction(road: &RoadNetwork, state: &UnicycleState, length: f64, hint: Option<LaneIndex>) -> Option<UnicycleState> {
    let (sin, cos) = math::sin_cos(state.heading);
    let front = (state.x + 0.5 * length * cos, state.y + 0.5 * length * sin);
    let p = road.locate(front.0, front.1, state.heading, hint)?;
    let l = road.lane(p.lane);
    if l.internal {
        return None;
    }
    let (next, over) = if p.frenet.s < 0.0 {
        // already nearer the next lane, still in the junction before it
        if !l.predecessors.iter().any(|&q| !road.lane(q).internal) {
            return None;
        }
        (p.lane, 0.0)
    } else {
        // within a metre of the end SUMO's map matching may already put it
        // in the junction (a gap of any size, even a seam): it crosses from there
        let over = p.frenet.s - l.centre.length();
        if over <= -NEAR_END {
            return None;
        }
        let (end, _) = l.centre.point_at(l.centre.length());
        let gap = |n: LaneIndex| {
            let (start, _) = road.lane(n).centre.point_at(0.0);
            math::hypot(start.x - end.x, start.y - end.y)
        };
        (l.successors.iter().copied().filter(|&n| !road.lane(n).internal).min_by(|&a, &b| gap(a).total_cmp(&gap(b)))?, over.max(0.0))
    };
    let centre = &road.lane(next).centre;
    let (at, lane_heading) = centre.point_at(over.min(centre.length()));
    let heading = lane_heading + p.frenet.heading;
    let (sin_l, cos_l) = math::sin_cos(lane_heading);
    let (sin_h, cos_h) = math::sin_cos(heading);
    let front = (at.x - p.frenet.offset * sin_l, at.y + p.frenet.offset * cos_l);
    Some(UnicycleState { x: front.0 - 0.5 * length * cos_h, y: front.1 - 0.5 * length * sin_h, heading, ..*state })
}

/// How near its lane's end (m) a car's front crosses a junction without internal lanes.
const NEAR_END: f64 = 1.0;

/// A placed vehicle SUMO does not carry, as the scene receives it: the
/// caller's pose, on the lane the caller gives (as SUMO's lane is for the
/// others), with no acceleration of its own (only a vehicle's first scene
/// reads it: later ones derive it from the speeds).
fn outside_state(key: VehicleKey, p: &Placement) -> VehicleState {
    VehicleState { key, x: p.x, y: p.y, heading: p.heading, speed: p.speed, accel: 0.0, length: p.length, width: p.width, lane_hint: p.on_lane.map(|(lane, _)| lane), blinker: 0, sumo_driven: false }
}

/// A controlled vehicle SUMO does not carry, as the scene receives it: the
/// pose the dynamics integrated, on the lane it was last located on.
fn outside_agent_state(a: &Agent) -> VehicleState {
    let s = &a.state;
    VehicleState { key: a.key, x: s.x, y: s.y, heading: s.heading, speed: s.speed, accel: 0.0, length: a.length, width: a.width, lane_hint: a.last_lane, blinker: 0, sumo_driven: false }
}

fn left_network_observation() -> Observation {
    Observation {
        features: [0.0; FEATURE_COUNT],
        events: Events { left_network: true, ..Events::default() },
        leader: None,
        lane_speed_limit: None,
    }
}

fn launch_options(config: &EnvConfig, seed: u64, gui: bool) -> LaunchOptions {
    let mut o = LaunchOptions::new(&config.sumo_config).seed(seed).quiet(config.quiet_sumo);
    o.extra_args = config.sumo_args.clone();
    o.live_warnings = config.live_sumo_warnings;
    o.gui = if gui { config.gui.clone() } else { None };
    o
}

/// Checks the scenario can be run correctly: the step length divides 0.1 s
/// and the sublane model is off. Returns SUMO's step and steps per policy step.
fn check_scenario(sim: &mut Simulation, config: &EnvConfig) -> Result<(f64, usize)> {
    let resolution = sim.option("lateral-resolution")?;
    if resolution.trim().parse::<f64>().is_ok_and(|r| r > 0.0) {
        return Err(EnvError::Sublane { config: config.sumo_config.clone(), resolution });
    }
    let dt = sim.step_length()?;
    let k = POLICY_STEP / dt;
    if !(dt > 0.0) || k < 1.0 - 1e-9 || (k - k.round()).abs() > 1e-6 {
        return Err(EnvError::StepLength { config: config.sumo_config.clone(), step: dt });
    }
    Ok((dt, k.round() as usize))
}

/// Sets `background_parameters` on every vType SUMO knows at the start but
/// the system under test's.
fn set_background_parameters(sim: &mut Simulation, config: &EnvConfig) -> Result<()> {
    if config.background_parameters.is_empty() {
        return Ok(());
    }
    for vtype in sim.vtype_ids()? {
        if config.never_control_type.as_deref() == Some(vtype.as_str()) {
            continue;
        }
        for (param, value) in &config.background_parameters {
            sim.set_vtype_parameter(&vtype, param, *value)?;
        }
    }
    Ok(())
}

/// The road network of a SUMO .net.xml, read through SUMO itself (one short
/// simulation without demand; needs no other simulation open in the process).
pub fn road_of_network(net_file: &Path) -> Result<RoadNetwork> {
    let net = net_file.canonicalize().map_err(|_| SumoError::ConfigMissing(net_file.to_path_buf()))?;
    let config = std::env::temp_dir().join(format!("sumo-gail-net-{}.sumocfg", std::process::id()));
    std::fs::write(&config, format!("<configuration><input><net-file value=\"{}\"/></input></configuration>\n", net.display()))
        .map_err(|e| SumoError::Load { path: config.clone(), message: e.to_string() })?;
    let env_config = EnvConfig::new(&config);
    let opened = Simulation::open(&LaunchOptions::new(&config).quiet(true));
    let _ = std::fs::remove_file(&config);
    let mut sim = opened?;
    let road = road_from_sim(&mut sim, &env_config);
    drop(sim);
    road.map_err(|e| match e {
        EnvError::Road { source, .. } => EnvError::Road { config: net_file.to_path_buf(), source },
        other => other,
    })
}

fn road_from_sim(sim: &mut Simulation, config: &EnvConfig) -> Result<RoadNetwork> {
    let specs: Vec<LaneSpec> = sim
        .lanes()?
        .into_iter()
        .map(|l| LaneSpec {
            id: l.id,
            edge: l.edge,
            index_in_edge: l.index_in_edge,
            width: l.width,
            length: l.length,
            max_speed: l.max_speed,
            internal: l.internal,
            urban: l.urban,
            shape: l.shape,
            successors: l.successors,
        })
        .collect();
    RoadNetwork::new(&specs).map_err(|source| EnvError::Road { config: config.sumo_config.clone(), source })
}
