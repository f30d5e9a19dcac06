//! Evaluation against the log, as the paper measures its drivers: scenes of
//! an expert-trajectory store (5 s of log, then up to 20 s of control), every
//! model on the same scenes, several rollouts per scene; per horizon the RMSE
//! of position, speed and lane offset against each car's logged twin, with
//! bootstrap confidence intervals over scenes; and the emergent metrics
//! (collision, off-road, hard-brake) per (vehicle, step), per vehicle and per
//! vehicle-km. The `log` model replays the expert actions: the data's own row.
pub mod figures;
pub mod realism;
pub mod stats;
pub mod styles;
pub mod summary;

use std::collections::{HashMap, HashSet};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::control::{ControlError, Controller, EnvelopeUse};
use crate::dynamics::Action;
use crate::env::{AgentStep, Environment, RunMetrics, StepResult};
use crate::episode::{self, Background, EpisodeError, Limits, LogErrors, Observer, Step, TruthError};
use crate::scenario::{self, ExpertLog, ScenarioConfig, SumoCarries, Window};
use crate::scene::VehicleKey;
pub use stats::{bootstrap_ratio, bootstrap_rmse, Interval};

/// The name of the model that replays the log's own expert actions.
pub const LOG_MODEL: &str = "log";

#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct EvalConfig {
    pub scenario: ScenarioConfig,
    /// Scenes (windows of the log), the same for every model.
    pub scenes: usize,
    /// Rollouts per scene (each with its own seed).
    pub rollouts: usize,
    pub seed: u64,
    /// Bootstrap resamples for the confidence intervals.
    pub bootstrap: usize,
}

impl EvalConfig {
    /// Every value in its range; the message names the option.
    pub fn validate(&self) -> Result<(), String> {
        let s = &self.scenario;
        if !(s.horizon.is_finite() && s.horizon >= 0.1 && s.horizon <= 600.0) {
            return Err(format!("--horizon {}: must be 0.1 to 600 s", s.horizon));
        }
        if !(s.prime.is_finite() && s.prime >= 0.1 && s.prime <= 60.0) {
            return Err(format!("--prime {}: must be 0.1 to 60 s", s.prime));
        }
        for (flag, v, max) in [("--agents", s.agents, 10_000), ("--scenes", self.scenes, 100_000), ("--rollouts", self.rollouts, 1000), ("--bootstrap", self.bootstrap, 100_000)] {
            if v == 0 || v > max {
                return Err(format!("{flag} {v}: must be 1 to {max}"));
            }
        }
        Ok(())
    }

    /// The seed of rollout `r` of scene `s`.
    pub fn rollout_seed(&self, scene: usize, rollout: usize) -> u64 {
        crate::seed::derive(crate::seed::derive(self.seed, scene as u64), rollout as u64)
    }
}

/// The scenes: windows drawn from the log by the config's seed.
pub fn scenes(log: &ExpertLog, config: &EvalConfig) -> Vec<Window> {
    let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(config.seed, u64::MAX));
    (0..config.scenes).filter_map(|_| log.sample(&config.scenario, &mut rng)).collect()
}

/// One metric with its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

impl From<Interval> for Estimate {
    fn from(i: Interval) -> Estimate {
        Estimate { value: i.value, low: i.low, high: i.high }
    }
}

/// The errors at one horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HorizonRow {
    /// Seconds after the takeover.
    pub horizon: f64,
    pub position_rmse: Estimate,
    pub speed_rmse: Estimate,
    pub lane_offset_rmse: Estimate,
    /// The mean absolute position error: what the paper's code plotted under "RMSE".
    pub position_mean_abs_legacy: f64,
    /// (car, rollout) samples at this horizon.
    pub samples: usize,
}

/// The emergent metrics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Emergent {
    /// Per (vehicle, step), as the paper reports them.
    pub collision_rate: f64,
    pub off_road_rate: f64,
    pub hard_brake_rate: f64,
    /// Share of controlled cars that ever collide / leave the road / brake hard in the window.
    pub collided_share: f64,
    pub off_road_share: f64,
    pub hard_brake_share: f64,
    /// Onsets per vehicle-km driven under control.
    pub collisions_per_km: f64,
    pub off_road_per_km: f64,
    pub hard_brakes_per_km: f64,
    /// Of the collision steps, the share in which the car was struck from
    /// behind (`Events::struck_from_behind`): in a replayed background, by a
    /// car that follows its log and cannot react.
    pub struck_from_behind_share: f64,
    pub agent_steps: usize,
    pub vehicles: usize,
    pub km: f64,
    /// The targets' rates with their 95 % bootstrap intervals over scenes
    /// (their values are the rates above).
    pub intervals: EmergentIntervals,
}

/// 95 % bootstrap intervals over scenes of the emergent rates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EmergentIntervals {
    pub collision_rate: Estimate,
    pub off_road_rate: Estimate,
    pub hard_brake_rate: Estimate,
    pub collided_share: Estimate,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    pub model: String,
    pub horizons: Vec<HorizonRow>,
    pub emergent: Emergent,
    /// The controlled cars' distributions, `realism::QUANTITIES` order.
    pub distributions: Vec<realism::Histogram>,
    /// Against the log's distributions (set by `score_realism`).
    pub realism: Option<realism::Realism>,
    /// Scenes run and rollouts in all.
    pub scenes: usize,
    pub rollouts: usize,
    /// What each envelope of the model changed (outermost first; none for a bare driver).
    pub envelopes: Vec<EnvelopeUse>,
}

/// Counts each controlled car's events, steps and distance.
#[derive(Default)]
struct EmergentCounter {
    /// Only these cars (learners among experts), when set.
    only: Option<HashSet<String>>,
    metrics: RunMetrics,
    ever: HashMap<VehicleKey, [bool; 3]>,
    metres: f64,
    struck_steps: usize,
}

impl EmergentCounter {
    /// Counts one step's result (the first one too: it only registers the cars).
    fn count(&mut self, result: &StepResult) {
        if let Some(only) = &self.only {
            let agents = result.agents.iter().filter(|a| only.contains(&a.id)).cloned().collect();
            return self.count_all(&StepResult { time: result.time, agents });
        }
        self.count_all(result)
    }

    fn count_all(&mut self, result: &StepResult) {
        self.metrics.record(result);
        for a in result.agents.iter().filter(|a| !a.new && !a.events().left_network) {
            let e = a.events();
            let ever = self.ever.entry(a.key).or_default();
            *ever = [ever[0] || e.collision, ever[1] || e.off_road, ever[2] || e.hard_brake];
            self.struck_steps += e.struck_from_behind as usize;
            self.metres += a.observation.features[crate::features::index::SPEED] * 0.1;
        }
    }
}

impl Observer for EmergentCounter {
    fn start(&mut self, _env: &mut Environment, first: &StepResult) -> Result<(), EpisodeError> {
        self.count(first);
        Ok(())
    }
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.count(step.result);
        Ok(())
    }
}

/// Adds up episodes' emergent counts.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
struct EmergentTotals {
    agent_steps: usize,
    steps: [usize; 3],
    onsets: [usize; 3],
    vehicles: usize,
    ever: [usize; 3],
    metres: f64,
    #[serde(default)]
    struck_steps: usize,
}

impl EmergentTotals {
    /// The emergent metrics of these scenes' totals (one per scene), the
    /// rates with their intervals over the scenes.
    fn over_scenes(scenes: &[EmergentTotals], resamples: usize, rng: &mut ChaCha8Rng) -> Emergent {
        let mut all = EmergentTotals::default();
        for t in scenes {
            all.merge(t);
        }
        let mut by = |part: &dyn Fn(&EmergentTotals) -> (usize, usize)| -> Estimate {
            let units: Vec<(f64, f64)> = scenes.iter().map(|t| part(t)).map(|(n, d)| (n as f64, d as f64)).collect();
            bootstrap_ratio(&units, resamples, rng).into()
        };
        let intervals = EmergentIntervals {
            collision_rate: by(&|t| (t.steps[0], t.agent_steps)),
            off_road_rate: by(&|t| (t.steps[1], t.agent_steps)),
            hard_brake_rate: by(&|t| (t.steps[2], t.agent_steps)),
            collided_share: by(&|t| (t.ever[0], t.vehicles)),
        };
        Emergent { intervals, ..all.report() }
    }

    fn add(&mut self, c: &EmergentCounter) {
        let m = &c.metrics;
        self.agent_steps += m.agent_steps;
        self.steps = [self.steps[0] + m.collision_steps, self.steps[1] + m.off_road_steps, self.steps[2] + m.hard_brake_steps];
        self.onsets = [self.onsets[0] + m.collisions, self.onsets[1] + m.off_road, self.onsets[2] + m.hard_brakes];
        self.vehicles += c.ever.len();
        for flags in c.ever.values() {
            for k in 0..3 {
                self.ever[k] += flags[k] as usize;
            }
        }
        self.metres += c.metres;
        self.struck_steps += c.struck_steps;
    }

    fn merge(&mut self, o: &EmergentTotals) {
        self.agent_steps += o.agent_steps;
        self.vehicles += o.vehicles;
        self.metres += o.metres;
        self.struck_steps += o.struck_steps;
        for k in 0..3 {
            self.steps[k] += o.steps[k];
            self.onsets[k] += o.onsets[k];
            self.ever[k] += o.ever[k];
        }
    }

    fn report(&self) -> Emergent {
        let per = |n: usize, d: f64| if d > 0.0 { n as f64 / d } else { 0.0 };
        let km = self.metres / 1000.0;
        Emergent {
            collision_rate: per(self.steps[0], self.agent_steps as f64),
            off_road_rate: per(self.steps[1], self.agent_steps as f64),
            hard_brake_rate: per(self.steps[2], self.agent_steps as f64),
            collided_share: per(self.ever[0], self.vehicles as f64),
            off_road_share: per(self.ever[1], self.vehicles as f64),
            hard_brake_share: per(self.ever[2], self.vehicles as f64),
            collisions_per_km: per(self.onsets[0], km),
            off_road_per_km: per(self.onsets[1], km),
            hard_brakes_per_km: per(self.onsets[2], km),
            struck_from_behind_share: per(self.struck_steps, self.steps[0] as f64),
            agent_steps: self.agent_steps,
            vehicles: self.vehicles,
            km,
            intervals: EmergentIntervals::default(),
        }
    }
}

/// Replays the log's expert actions (the store's acceleration and turn rate
/// at the frame each step starts from): the data's own reference row, run
/// through the same environment and metrics as every model.
pub struct LogReplay<'a> {
    log: &'a ExpertLog,
    window: Window,
    config: ScenarioConfig,
    step: usize,
}

impl<'a> LogReplay<'a> {
    pub fn new(log: &'a ExpertLog, window: &Window, config: &ScenarioConfig) -> LogReplay<'a> {
        LogReplay { log, window: window.clone(), config: *config, step: 0 }
    }
}

impl Controller for LogReplay<'_> {
    fn name(&self) -> &str {
        LOG_MODEL
    }
    fn reset(&mut self, _seed: u64) {
        self.step = 0;
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        // the action of step k takes the car from the frame before the one step k ends on
        let frame = scenario::frame_of(&self.window, &self.config, self.step).saturating_sub(1);
        self.step += 1;
        Ok(agents.iter().map(|a| self.log.row(frame, &a.id).map_or(Action { accel: 0.0, turn_rate: 0.0 }, |r| Action { accel: r.accel, turn_rate: r.turn_rate })).collect())
    }
}

/// What is evaluated.
pub enum Model<'c> {
    /// A controller drives the window's cars.
    Controller(&'c mut dyn Controller),
    /// The log's own expert actions drive them (`LOG_MODEL`).
    Log,
    /// SUMO's own models drive them (`SUMO_MODEL`).
    Sumo,
}

/// The name of the model that leaves the window's cars to SUMO's own drivers.
pub const SUMO_MODEL: &str = "sumo";

/// Evaluates one model on `windows` (scene s is `windows[s]`).
pub fn evaluate(env: &mut Environment, log: &ExpertLog, windows: &[Window], config: &EvalConfig, name: &str, model: Model, progress: &mut dyn FnMut()) -> Result<ModelReport, EpisodeError> {
    let scenes: Vec<(usize, Window)> = windows.iter().cloned().enumerate().collect();
    let results = run_scenes(env, log, &scenes, config, model, progress)?;
    Ok(report(name, results, config))
}

/// What some scenes of one model gave, before it is summarised: it crosses
/// process boundaries (`eval --workers`) and merges.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct SceneResults {
    scenes: Vec<SceneResult>,
    histograms: Vec<realism::Histogram>,
    /// What the model's envelopes changed over these scenes (none for a bare driver).
    #[serde(default)]
    envelopes: Vec<EnvelopeUse>,
}

/// One scene over its rollouts: its index, its errors against the log and its emergent counts.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
struct SceneResult {
    index: usize,
    errors: Vec<TruthError>,
    totals: EmergentTotals,
}

impl SceneResults {
    pub fn merge(&mut self, other: SceneResults) {
        self.scenes.extend(other.scenes);
        EnvelopeUse::add_all(&mut self.envelopes, &other.envelopes);
        if self.histograms.is_empty() {
            self.histograms = other.histograms;
        } else {
            let mut samples = realism::Samples { histograms: std::mem::take(&mut self.histograms) };
            samples.merge(&realism::Samples { histograms: other.histograms });
            self.histograms = samples.histograms;
        }
    }
}

/// Runs every rollout of the given scenes (index, window): rollout r of
/// scene s is seeded from the config's seed, s and r alone, so any split of
/// the scenes gives the same numbers.
pub fn run_scenes(env: &mut Environment, log: &ExpertLog, scenes: &[(usize, Window)], config: &EvalConfig, mut model: Model, progress: &mut dyn FnMut()) -> Result<SceneResults, EpisodeError> {
    let mut out = SceneResults::default();
    let mut samples = realism::Samples::default();
    let envelopes = |model: &Model| if let Model::Controller(c) = model { c.envelopes() } else { Vec::new() };
    let before = envelopes(&model);
    for (s, window) in scenes {
        let mut scene = SceneResult { index: *s, errors: Vec::new(), totals: EmergentTotals::default() };
        for r in 0..config.rollouts {
            let seed = config.rollout_seed(*s, r);
            let (errors, counter) = rollout(env, log, window, config, &mut model, seed, &mut samples)?;
            scene.errors.extend(errors);
            scene.totals.add(&counter);
            progress();
        }
        out.scenes.push(scene);
    }
    out.histograms = samples.histograms;
    // the controller's account runs on over calls: this call's part
    out.envelopes = envelopes(&model).iter().map(|now| before.iter().find(|b| b.envelope == now.envelope).map_or(now.clone(), |b| now.since(b))).collect();
    Ok(out)
}

/// The model's report from all its scenes' results.
pub fn report(name: &str, mut results: SceneResults, config: &EvalConfig) -> ModelReport {
    let horizon = (config.scenario.horizon / 0.1).round() as usize;
    results.scenes.sort_by_key(|s| s.index);
    let (per_scene, scene_totals): (Vec<Vec<TruthError>>, Vec<EmergentTotals>) = results.scenes.into_iter().map(|s| (s.errors, s.totals)).unzip();
    let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(config.seed, 0xb007));
    let horizons = horizon_rows(&per_scene, horizon, config.bootstrap, &mut rng);
    let emergent = EmergentTotals::over_scenes(&scene_totals, config.bootstrap, &mut rng);
    let histograms = if results.histograms.is_empty() { realism::Samples::default().histograms } else { results.histograms };
    ModelReport {
        model: name.to_string(),
        horizons,
        emergent,
        distributions: histograms,
        realism: None,
        scenes: per_scene.len(),
        rollouts: per_scene.len() * config.rollouts,
        envelopes: results.envelopes,
    }
}

/// Scores every report's distributions against the log's (`log`: the `LOG_MODEL` report).
pub fn score_realism(reports: &mut [ModelReport], log: &[realism::Histogram]) {
    for r in reports {
        r.realism = Some(realism::score(&r.distributions, log));
    }
}

/// One rollout of one scene: its errors against the log, its emergent counts
/// (and its samples into `samples`).
fn rollout(env: &mut Environment, log: &ExpertLog, window: &Window, config: &EvalConfig, model: &mut Model, seed: u64, samples: &mut realism::Samples) -> Result<(Vec<TruthError>, EmergentCounter), EpisodeError> {
    let sumo_drives = matches!(model, Model::Sumo);
    // SUMO's drivers see only the cars SUMO carries: all of them, for them
    let scenario = if sumo_drives { ScenarioConfig { sumo_carries: SumoCarries::All, ..config.scenario } } else { config.scenario };
    let horizon = (scenario.horizon / 0.1).round() as usize;
    let background = Background::Log { log, window, config: &scenario };
    let mut counter = EmergentCounter::default();
    let mut replay = LogReplay::new(log, window, &scenario);
    // the log's own row is the data as it was: no braking beyond the log's
    // actions (in a reactive background it runs into cars that reacted)
    env.set_replaying_log(matches!(model, Model::Log));
    let controller: &mut dyn Controller = match model {
        Model::Controller(c) => &mut **c,
        Model::Log | Model::Sumo => &mut replay,
    };
    controller.reset(seed);
    if sumo_drives {
        // no agent acts: SUMO drives the window's cars, watched as twins of their logs
        let (first, cars) = scenario::start_with(env, log, window, &scenario, seed, scenario::Drivers::Sumo)?;
        let mut twins = Twins { log, window, config: &scenario, cars, errors: Vec::new(), counter: &mut counter, samples };
        let limits = Limits { steps: Some(horizon), without_agents: false, stop: None };
        episode::drive(env, background, controller, first, &limits, &mut [&mut twins])?;
        return Ok((twins.errors, counter));
    }
    let first = scenario::start(env, log, window, &scenario, seed)?;
    let mut errors = LogErrors::new(log, window, &scenario);
    let limits = Limits { steps: Some(horizon), without_agents: true, stop: None };
    episode::drive(env, background, controller, first, &limits, &mut [&mut errors, &mut counter, samples])?;
    Ok((errors.errors, counter))
}

/// The `sumo` model's observer: the window's cars, driven by SUMO, observed
/// with the controlled cars' code after every step and handed to the same
/// counters as agents would be; their errors against their logs.
struct Twins<'a, 'o> {
    log: &'a ExpertLog,
    window: &'a Window,
    config: &'a ScenarioConfig,
    cars: Vec<(String, VehicleKey)>,
    errors: Vec<TruthError>,
    counter: &'o mut EmergentCounter,
    samples: &'o mut realism::Samples,
}

impl Observer for Twins<'_, '_> {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        let frame = scenario::frame_of(self.window, self.config, step.index);
        let present: Vec<(usize, &(String, VehicleKey))> = self.cars.iter().filter_map(|c| env.scene_index(c.1).map(|i| (i, c))).collect();
        let observations = env.observe(&present.iter().map(|(i, _)| *i).collect::<Vec<_>>());
        let mut agents = Vec::with_capacity(present.len());
        for ((i, (id, key)), observation) in present.into_iter().zip(observations) {
            let v = env.scene().vehicles()[i];
            if let Some(truth) = self.log.row(frame, id) {
                self.errors.push(TruthError::against(id, step.index, (v.state.x, v.state.y, v.state.speed), v.position.map(|p| p.frenet.offset), truth));
            }
            agents.push(AgentStep { key: *key, id: id.clone(), observation, done: false, new: false, end_reason: None, non_finite_action: None, context: None, off_route: false });
        }
        let seen = StepResult { time: step.result.time, agents };
        let as_agents = Step { index: step.index, acted_on: step.acted_on, actions: step.actions, raw_actions: None, result: &seen };
        self.counter.step(env, &as_agents)?;
        self.samples.step(env, &as_agents)
    }
}

/// Per horizon step: RMSEs over scenes (each scene's mean square over its
/// cars and rollouts) with bootstrap intervals, and the legacy mean absolute error.
fn horizon_rows(per_scene: &[Vec<TruthError>], horizon: usize, bootstrap: usize, rng: &mut ChaCha8Rng) -> Vec<HorizonRow> {
    // scene -> step -> (sum of squares per channel, count per channel, sum of |position|)
    let channels = |e: &TruthError| [Some(e.position), Some(e.speed), e.lane_offset];
    let mut rows = Vec::with_capacity(horizon);
    let by_step: Vec<Vec<Vec<&TruthError>>> = per_scene
        .iter()
        .map(|errors| {
            let mut steps: Vec<Vec<&TruthError>> = vec![Vec::new(); horizon];
            for e in errors.iter().filter(|e| e.step < horizon) {
                steps[e.step].push(e);
            }
            steps
        })
        .collect();
    for step in 0..horizon {
        let mut estimates = [Estimate { value: f64::NAN, low: f64::NAN, high: f64::NAN }; 3];
        for (k, estimate) in estimates.iter_mut().enumerate() {
            let scene_means: Vec<f64> = by_step
                .iter()
                .filter_map(|steps| {
                    let values: Vec<f64> = steps[step].iter().filter_map(|e| channels(e)[k]).collect();
                    (!values.is_empty()).then(|| values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64)
                })
                .collect();
            *estimate = bootstrap_rmse(&scene_means, bootstrap, rng).into();
        }
        let all: Vec<f64> = by_step.iter().flat_map(|steps| steps[step].iter().map(|e| e.position)).collect();
        let legacy = if all.is_empty() { f64::NAN } else { all.iter().sum::<f64>() / all.len() as f64 };
        rows.push(HorizonRow { horizon: (step + 1) as f64 * 0.1, position_rmse: estimates[0], speed_rmse: estimates[1], lane_offset_rmse: estimates[2], position_mean_abs_legacy: legacy, samples: all.len() });
    }
    rows
}

/// The distinct cars of some windows (for reports).
pub fn controlled_cars(windows: &[Window]) -> usize {
    windows.iter().flat_map(|w| w.controlled.iter()).collect::<HashSet<_>>().len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::{Events, Observation, FEATURE_COUNT};

    fn car(key: i32, new: bool, speed: f64, events: Events) -> AgentStep {
        let mut features = [0.0; FEATURE_COUNT];
        features[crate::features::index::SPEED] = speed;
        let observation = Observation { features, events, leader: None, lane_speed_limit: None };
        AgentStep { key: VehicleKey(key), id: format!("c{key}"), observation, done: false, new, end_reason: None, non_finite_action: None, context: None, off_route: false }
    }

    #[test]
    fn emergent_metrics_count_steps_cars_and_kilometres_of_hand_built_trajectories() {
        // two cars at 10 m/s for 100 steps (200 m): car 1 collides in steps 10-19 and
        // again in 50-54 (two onsets, 15 steps), car 2 brakes hard in step 30 only
        let mut c = EmergentCounter::default();
        c.count(&StepResult { time: 0.0, agents: vec![car(1, true, 10.0, Events::default()), car(2, true, 10.0, Events::default())] });
        for step in 0..100 {
            let collision = (10..20).contains(&step) || (50..55).contains(&step);
            let hard_brake = step == 30;
            // struck from behind in the first collision only
            let struck_from_behind = (10..20).contains(&step);
            let agents = vec![car(1, false, 10.0, Events { collision, struck_from_behind, ..Default::default() }), car(2, false, 10.0, Events { hard_brake, ..Default::default() })];
            c.count(&StepResult { time: 0.1 * (step + 1) as f64, agents });
        }
        let mut totals = EmergentTotals::default();
        totals.add(&c);
        let e = totals.report();
        assert_eq!((e.agent_steps, e.vehicles), (200, 2));
        assert!((e.collision_rate - 15.0 / 200.0).abs() < 1e-12 && (e.hard_brake_rate - 1.0 / 200.0).abs() < 1e-12, "{e:?}");
        assert_eq!((e.collided_share, e.hard_brake_share, e.off_road_share), (0.5, 0.5, 0.0));
        assert!((e.km - 0.2).abs() < 1e-9, "{e:?}");
        assert!((e.collisions_per_km - 2.0 / 0.2).abs() < 1e-9 && (e.hard_brakes_per_km - 1.0 / 0.2).abs() < 1e-9, "{e:?}");
        assert!((e.struck_from_behind_share - 10.0 / 15.0).abs() < 1e-12, "{e:?}");
    }
}
