//! Batch safety-validation sweeps: a plan (`plan`) names models, scenarios
//! and parameters; a sampler (`sampler`) turns it into cells; each cell runs
//! one scenario with one model (`run_cell`, in a child process of its own:
//! `sumo-gail sweep`'s driver lives in the CLI); its outcome, with the cell's
//! full description and provenance, is one line of the results file
//! (`results`); `report` turns the lines into failure probabilities.
pub mod parameters;
pub mod networks;
pub mod plan;
pub mod report;
pub mod results;
pub mod sampler;

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::env::{BackgroundMetrics, EnvConfig, EnvError, Environment, RunMetrics, Selection};
use crate::episode::{self, Background, EpisodeError, Limits, Observer, Step};
use crate::features::safety;
use crate::policy::{load_controller, ControllerOptions, SpecError};
use crate::scene::VehicleKey;
use crate::scenario::{ExpertLog, ScenarioConfig};
use plan::{Ego, Failure, Model, Parameter, Plan, Scenario, StoreScenario, Value};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sampler::PlannedCell;

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("plan '{file}': {message}")]
    Plan { file: PathBuf, message: String },
    #[error("'{file}': {message}")]
    Io { file: PathBuf, message: String },
    #[error("results '{file}', line {line}: {message}")]
    Results { file: PathBuf, line: usize, message: String },
    #[error("{0}")]
    Mismatch(String),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error(transparent)]
    Episode(#[from] EpisodeError),
}

/// Everything a cell runs, self-contained: the child process gets this and
/// nothing else, and the results line keeps it (a replay needs no plan).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellJob {
    pub index: usize,
    pub point: usize,
    pub generation: usize,
    pub model: Model,
    pub scenario: Scenario,
    pub ego: Option<Ego>,
    pub seed: u64,
    /// By parameter name.
    pub parameters: Vec<(Parameter, Value)>,
    pub unit: Vec<f64>,
    pub weight: f64,
    pub failure: Failure,
}

impl CellJob {
    pub fn new(plan: &Plan, cell: &PlannedCell) -> CellJob {
        CellJob {
            index: cell.index,
            point: cell.point,
            generation: cell.generation,
            model: plan.models[cell.model].clone(),
            scenario: plan.scenarios[cell.scenario].clone(),
            ego: plan.ego.clone(),
            seed: cell.seed,
            parameters: cell.parameters.clone(),
            unit: cell.unit.clone(),
            weight: cell.weight,
            failure: plan.failure,
        }
    }

    fn value(&self, p: Parameter) -> Option<&Value> {
        self.parameters.iter().find(|(q, _)| *q == p).map(|(_, v)| v)
    }

    fn number(&self, p: Parameter) -> Option<f64> {
        self.value(p).and_then(Value::number)
    }

    /// SUMO's names and values of the background's driver parameters varied.
    fn background_parameters(&self) -> Vec<(String, f64)> {
        [(Parameter::Tau, "tau"), (Parameter::Sigma, "sigma"), (Parameter::SpeedFactor, "speedFactor")].into_iter().filter_map(|(p, name)| self.number(p).map(|x| (name.to_string(), x))).collect()
    }

    /// The environment this cell runs: its seed, warm-up, demand scale,
    /// controlled vehicles (the ego alone when the models drive it, else
    /// never the ego), background driver parameters. A store's window runs on
    /// its network alone, the scenario placing the cars.
    pub fn env_config(&self) -> EnvConfig {
        if let Some(store) = &self.scenario.store {
            let mut config = EnvConfig::new(&store.network);
            config.seed = self.seed;
            config.quiet_sumo = true;
            config.selection = Selection::Ids(Vec::new());
            config.background_parameters = self.background_parameters();
            return config;
        }
        let mut config = EnvConfig::new(self.scenario.sumocfg.as_deref().expect("a checked scenario has a sumocfg or a store"));
        config.seed = self.seed;
        config.warmup = self.scenario.warmup;
        config.quiet_sumo = true;
        config.selection = match (self.number(Parameter::ControlFraction), self.value(Parameter::ControlType)) {
            (Some(f), _) => Selection::Fraction(f),
            (None, Some(Value::Text(t))) => Selection::VehicleType(t.clone()),
            _ => Selection::Fraction(self.scenario.control_fraction),
        };
        if let Some(scale) = self.number(Parameter::DemandScale) {
            config.sumo_args.extend(["--scale".to_string(), format!("{scale}")]);
        }
        config.background_parameters = self.background_parameters();
        match &self.ego {
            Some(Ego { driven: true, vtype, id }) => {
                config.selection = match (vtype, id) {
                    (Some(t), _) => Selection::VehicleType(t.clone()),
                    (None, id) => Selection::Ids(id.iter().cloned().collect()),
                };
            }
            Some(ego) => {
                config.never_control_type = ego.vtype.clone();
                config.never_control_ids = ego.id.iter().cloned().collect();
            }
            None => {}
        }
        config
    }
}

/// What the plan names outside itself, checked when it is read rather than
/// when every cell has run: each model's driver loads (a policy file exists
/// and is one), and an [ego] vType is named by some file of each scenario
/// (else no cell could see its subject).
pub fn check_plan_inputs(plan: &Plan, path: &std::path::Path) -> Result<(), SweepError> {
    let bad = |message: String| SweepError::Plan { file: path.to_path_buf(), message };
    for m in &plan.models {
        load_controller(&m.driver, &ControllerOptions::default()).map_err(|e| bad(format!("model '{}': {e}", m.name)))?;
    }
    let Some(vtype) = plan.ego.as_ref().and_then(|e| e.vtype.as_deref()) else { return Ok(()) };
    if vtype.starts_with("DEFAULT_") {
        return Ok(()); // SUMO's own types, defined by no file
    }
    for (scenario, cfg) in plan.scenarios.iter().filter_map(|s| s.sumocfg.as_deref().map(|cfg| (s, cfg))) {
        let named = results::scenario_files(cfg)?.iter().any(|f| std::fs::read_to_string(f).is_ok_and(|t| t.contains(&format!("\"{vtype}\""))));
        if !named {
            return Err(bad(format!("[ego] vtype '{vtype}' is defined by no file of scenario '{}' ('{}' and the files it names): no cell would see its subject", scenario.name, cfg.display())));
        }
    }
    Ok(())
}

/// A safety event of a subject: its first collision, or its first TTC or
/// PET under the plan's threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyEvent {
    /// Simulation time, s.
    pub time: f64,
    /// "collision", "ttc" or "pet".
    pub kind: String,
    pub vehicle: String,
    /// The other vehicle (the one collided with, the leader).
    pub other: Option<String>,
    /// The TTC or PET, s.
    pub value: Option<f64>,
}

/// What a cell measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellOutcome {
    /// A collision, TTC or PET past the plan's failure thresholds.
    pub failure: bool,
    /// How close the cell came: 1 or more is a failure (2 for a collision),
    /// below 1 the nearest miss's threshold / value (the adaptive search ranks by it).
    pub severity: f64,
    pub collision: bool,
    /// Smallest TTC and PET of any subject, s (none: never closing on a leader).
    pub min_ttc: Option<f64>,
    pub min_pet: Option<f64>,
    /// Vehicles whose measures decide (the ego's, else the controlled ones) that were seen.
    pub subjects: usize,
    /// The controlled vehicles' rates per (vehicle, step), as `sumo-gail run` reports them.
    pub controlled_vehicles: usize,
    pub agent_steps: usize,
    pub collision_rate: f64,
    pub off_road_rate: f64,
    pub hard_brake_rate: f64,
    pub mean_speed: f64,
    /// Distinct controlled vehicles that collided, were put on no lane, drove off their routes;
    /// the lateral wobble (sd of the lane-offset rate, m/s), as `run` reports them.
    #[serde(default)]
    pub colliding_vehicles: usize,
    #[serde(default)]
    pub placed_on_no_lane: usize,
    #[serde(default)]
    pub off_route: usize,
    #[serde(default)]
    pub lateral_speed_sd: f64,
    /// The controlled vehicles' emergency brakes per (vehicle, step) (`RunMetrics::emergency_brake_rate`).
    #[serde(default)]
    pub emergency_brake_rate: f64,
    /// Times SUMO inserted a car onto a controlled car's box (`RunMetrics::insertion_overlaps`: not collisions).
    #[serde(default)]
    pub insertion_overlaps: usize,
    /// SUMO's own vehicles' mean speed (m/s) and hard-brake rate per (vehicle, step), the same steps.
    #[serde(default)]
    pub background_mean_speed: f64,
    #[serde(default)]
    pub background_hard_brake_rate: f64,
    /// What each envelope of the model changed (outermost first; none for a bare driver).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub envelopes: Vec<crate::control::EnvelopeUse>,
    pub steps: usize,
    /// At most `MAX_EVENTS`, in time order.
    pub events: Vec<SafetyEvent>,
    /// The SUMO version the cell ran on.
    pub sumo: String,
}

/// Events kept per cell.
pub const MAX_EVENTS: usize = 100;

/// Which vehicles' measures decide a cell.
#[derive(Debug, Clone)]
enum Subjects {
    Type(String),
    Id(String),
    Controlled,
}

/// The observer that measures the subjects every step.
struct SafetyWatch {
    subjects: Subjects,
    failure: Failure,
    min_ttc: f64,
    min_pet: f64,
    seen: BTreeSet<i32>,
    /// (vehicle, kind) already reported.
    reported: BTreeSet<(i32, &'static str)>,
    events: Vec<SafetyEvent>,
    collision: bool,
    is_subject_type: HashMap<usize, bool>,
    /// The ego's key once it has been seen (`Subjects::Id`).
    ego_key: Option<VehicleKey>,
}

impl SafetyWatch {
    fn new(ego: Option<&Ego>, failure: Failure) -> SafetyWatch {
        let subjects = match ego {
            Some(Ego { vtype: Some(t), .. }) => Subjects::Type(t.clone()),
            Some(Ego { id: Some(id), .. }) => Subjects::Id(id.clone()),
            _ => Subjects::Controlled,
        };
        SafetyWatch { subjects, failure, min_ttc: f64::INFINITY, min_pet: f64::INFINITY, seen: BTreeSet::new(), reported: BTreeSet::new(), events: Vec::new(), collision: false, is_subject_type: HashMap::new(), ego_key: None }
    }

    /// The scene indices of the subjects now.
    fn subject_indices(&mut self, env: &mut Environment, step: &Step) -> Result<Vec<usize>, EnvError> {
        let n = env.scene().len();
        Ok(match &self.subjects {
            Subjects::Controlled => step.result.agents.iter().filter(|a| !a.done).filter_map(|a| env.scene_index(a.key)).collect(),
            Subjects::Type(t) => {
                let mut out = Vec::new();
                for i in 0..n {
                    let vtype = env.record(i).expect("a record per scene vehicle").vtype;
                    let subject = match self.is_subject_type.get(&vtype) {
                        Some(&s) => s,
                        None => {
                            let s = env.vehicle_type(vtype)? == t;
                            self.is_subject_type.insert(vtype, s);
                            s
                        }
                    };
                    if subject {
                        out.push(i);
                    }
                }
                out
            }
            Subjects::Id(id) => {
                // ids are looked up until the ego appears; then its key alone
                if self.ego_key.is_none() {
                    for i in 0..n {
                        let key = VehicleKey(env.record(i).expect("a record per scene vehicle").handle.0);
                        if env.vehicle_id(key)? == id {
                            self.ego_key = Some(key);
                        }
                    }
                }
                self.ego_key.and_then(|k| env.scene_index(k)).into_iter().collect()
            }
        })
    }

    fn note(&mut self, env: &mut Environment, key: i32, kind: &'static str, other: Option<usize>, value: Option<f64>) -> Result<(), EnvError> {
        if !self.reported.insert((key, kind)) || self.events.len() >= MAX_EVENTS {
            return Ok(());
        }
        let time = env.time();
        let vehicle = env.vehicle_id(VehicleKey(key))?.to_string();
        let other = match other {
            Some(j) => Some(env.vehicle_id(VehicleKey(env.record(j).expect("a record per scene vehicle").handle.0))?.to_string()),
            None => None,
        };
        self.events.push(SafetyEvent { time, kind: kind.to_string(), vehicle, other, value });
        Ok(())
    }

    fn observe(&mut self, env: &mut Environment, step: &Step) -> Result<(), EnvError> {
        for i in self.subject_indices(env, step)? {
            let m = safety::measure(env.scene(), env.road(), i);
            let key = env.scene().vehicles()[i].state.key.0;
            self.seen.insert(key);
            self.min_ttc = self.min_ttc.min(m.ttc);
            self.min_pet = self.min_pet.min(m.pet);
            if m.colliding_with.is_some() {
                self.collision = true;
                self.note(env, key, "collision", m.colliding_with, None)?;
            }
            if self.failure.ttc_below.is_some_and(|t| m.ttc < t) {
                self.note(env, key, "ttc", m.leader, Some(m.ttc))?;
            }
            if self.failure.pet_below.is_some_and(|t| m.pet < t) {
                self.note(env, key, "pet", m.leader, Some(m.pet))?;
            }
        }
        Ok(())
    }

    /// Failure and severity (see `CellOutcome::severity`).
    fn verdict(&self) -> (bool, f64) {
        let f = &self.failure;
        let collided = f.collision && self.collision;
        let ttc_ratio = f.ttc_below.unwrap_or(REFERENCE_TTC) / self.min_ttc;
        let pet_ratio = f.pet_below.unwrap_or(REFERENCE_PET) / self.min_pet;
        let crossed = f.ttc_below.is_some_and(|t| self.min_ttc < t) || f.pet_below.is_some_and(|t| self.min_pet < t);
        let near = ttc_ratio.max(pet_ratio);
        match (collided, crossed) {
            (true, _) => (true, 2.0),
            (false, true) => (true, near.clamp(1.0, 1.999)),
            (false, false) => (false, near.min(0.999)),
        }
    }
}

/// The near-miss scale for a plan that fails on collisions alone (the
/// adaptive search still needs to know which cells came close).
const REFERENCE_TTC: f64 = 1.5;
const REFERENCE_PET: f64 = 0.5;

impl Observer for SafetyWatch {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.observe(env, step).map_err(|e| EpisodeError::Observer(e.to_string()))
    }
}

/// A store scenario's cell: a window drawn by the cell's seed, primed on
/// the log, then driven with the log's background for the scenario's steps.
fn drive_window(env: &mut Environment, job: &CellJob, store: &StoreScenario, controller: &mut dyn crate::control::Controller, observers: &mut [&mut dyn Observer]) -> Result<(), SweepError> {
    let log = ExpertLog::load(&store.file).map_err(|e| SweepError::Io { file: store.file.clone(), message: e.to_string() })?;
    let config = ScenarioConfig { prime: store.prime, horizon: job.scenario.steps as f64 * crate::dynamics::POLICY_STEP, agents: store.agents, background: store.background, sumo_carries: Default::default() };
    let mut rng = ChaCha8Rng::seed_from_u64(job.seed);
    let window = log.sample(&config, &mut rng).ok_or_else(|| SweepError::Io { file: store.file.clone(), message: format!("no window of {} s of log with a car in it from start to end", config.prime + config.horizon) })?;
    let first = crate::scenario::start(env, &log, &window, &config, job.seed).map_err(EpisodeError::from)?;
    let limits = Limits { steps: Some(job.scenario.steps), without_agents: true, stop: None };
    episode::drive(env, Background::Log { log: &log, window: &window, config: &config }, controller, first, &limits, observers)?;
    Ok(())
}

/// How a cell runs besides its job.
#[derive(Debug, Default)]
pub struct CellOptions {
    /// Where SUMO's own messages go.
    pub sumo_log: PathBuf,
    /// Inside sumo-gui (a replay's `--gui`).
    pub gui: Option<crate::sumo::GuiLaunch>,
}

/// Runs one cell in this process (`extra` observers too: a replay's FCD writer).
pub fn run_cell(job: &CellJob, options: CellOptions, extra: &mut [&mut dyn Observer]) -> Result<CellOutcome, SweepError> {
    let stochastic = matches!(job.value(Parameter::Stochastic), Some(Value::Bool(true)));
    let mut controller = load_controller(&job.model.driver, &ControllerOptions { stochastic, driver_params: None })?;
    let mut config = job.env_config();
    config.driving_context = controller.wants_context();
    config.feature_layout = controller.feature_layout();
    config.gui = options.gui;
    let sumo_log = options.sumo_log;
    let (mut env, first) = Environment::open(config)?;
    let sumo = env.simulation().version().map_err(EnvError::from)?;
    controller.reset(job.seed);
    let mut metrics = RunMetrics::default();
    let mut background = BackgroundMetrics::default();
    let mut watch = SafetyWatch::new(job.ego.as_ref(), job.failure);
    {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut metrics, &mut background, &mut watch];
        observers.extend(extra.iter_mut().map(|o| &mut **o as &mut dyn Observer));
        match &job.scenario.store {
            None => {
                let limits = Limits { steps: Some(job.scenario.steps), without_agents: false, stop: None };
                episode::drive(&mut env, Background::Sumo, controller.as_mut(), first, &limits, &mut observers)?;
            }
            Some(store) => drive_window(&mut env, job, store, controller.as_mut(), &mut observers)?,
        }
    }
    let report = env.close()?;
    crate::output::write(&sumo_log, report.log.as_bytes()).map_err(|e| SweepError::Io { file: sumo_log.clone(), message: e.to_string() })?;
    let (failure, severity) = watch.verdict();
    let finite = |x: f64| x.is_finite().then_some(x);
    Ok(CellOutcome {
        failure,
        severity,
        collision: watch.collision,
        min_ttc: finite(watch.min_ttc),
        min_pet: finite(watch.min_pet),
        subjects: watch.seen.len(),
        controlled_vehicles: metrics.controlled_vehicles,
        agent_steps: metrics.agent_steps,
        collision_rate: metrics.collision_rate,
        off_road_rate: metrics.off_road_rate,
        hard_brake_rate: metrics.hard_brake_rate,
        mean_speed: metrics.mean_speed,
        colliding_vehicles: metrics.colliding_vehicles,
        placed_on_no_lane: metrics.placed_on_no_lane,
        off_route: metrics.off_route,
        lateral_speed_sd: metrics.lateral_speed_sd,
        emergency_brake_rate: metrics.emergency_brake_rate,
        insertion_overlaps: metrics.insertion_overlaps,
        background_mean_speed: background.mean_speed,
        background_hard_brake_rate: background.hard_brake_rate,
        envelopes: controller.envelopes(),
        steps: metrics.steps,
        events: watch.events,
        sumo,
    })
}
