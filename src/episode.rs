//! The one episode loop: a `Controller` acts on the vehicles that act next,
//! the environment (or a scenario of the log) steps, and every step is handed
//! to the observers (metrics, FCD, error against the log, a rollout's
//! transitions), the way ripgrep's searcher hands matches to a sink. `run`,
//! scenarios and training rollouts all drive episodes through `drive`.

use crate::control::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::{BackgroundMetrics, EnvError, Environment, RunMetrics, StepResult};
use crate::scene::VehicleKey;
use crate::math;
use crate::scenario::{self, ExpertLog, ScenarioConfig, ScenarioError, Window};

#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("controller '{name}': {source}")]
    Control { name: String, source: ControlError },
    #[error("step {step} (t = {time:.1} s)")]
    Step {
        step: usize,
        time: f64,
        #[source]
        source: ScenarioError,
    },
    #[error("controller '{name}' gave {got} actions for {expected} vehicles")]
    ActionCount { name: String, got: usize, expected: usize },
    /// An observer's own failure (writing an output, ...).
    #[error("{0}")]
    Observer(String),
}

/// Where the vehicles around the controlled ones come from.
#[derive(Clone, Copy)]
pub enum Background<'a> {
    /// The SUMO scenario itself (its demand, its drivers).
    Sumo,
    /// A window of an expert-trajectory store, replayed or reactive as `config` says.
    Log { log: &'a ExpertLog, window: &'a Window, config: &'a ScenarioConfig },
}

/// One control step as the observers see it.
pub struct Step<'a> {
    /// 0-based.
    pub index: usize,
    /// The result the controller acted on (its vehicles that are not done acted).
    pub acted_on: &'a StepResult,
    /// One action per acting vehicle, in their order.
    pub actions: &'a [Action],
    /// The controller's raw outputs behind those actions (of the cars its
    /// policy drove: `Controller::raw_actions`), when it has them
    /// (a policy's Gaussian sample before the action box: what a rollout learns from).
    pub raw_actions: Option<&'a [[f32; 2]]>,
    pub result: &'a StepResult,
}

/// What gets each step.
pub trait Observer {
    /// The first result: the vehicles taken over, before anyone acted.
    fn start(&mut self, _env: &mut Environment, _first: &StepResult) -> Result<(), EpisodeError> {
        Ok(())
    }
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError>;
    /// After the last step, with the last result.
    fn finish(&mut self, _env: &mut Environment, _last: &StepResult, _ended: Ended) -> Result<(), EpisodeError> {
        Ok(())
    }
}

/// When an episode ends.
pub struct Limits<'a> {
    /// At most this many control steps.
    pub steps: Option<usize>,
    /// End when no controlled vehicle is left (scenarios and rollouts; a
    /// SUMO run goes on, vehicles are taken over as they enter).
    pub without_agents: bool,
    /// Asked before every step (Ctrl-C).
    pub stop: Option<&'a dyn Fn() -> bool>,
}

impl Default for Limits<'_> {
    fn default() -> Self {
        Limits { steps: None, without_agents: false, stop: None }
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// `Limits::steps` reached.
    StepLimit,
    /// SUMO's scenario ran out (its end time, or its last vehicle left), or the log did.
    Finished,
    /// No controlled vehicle was left.
    NoAgents,
    /// `Limits::stop` said so.
    Stopped,
}

/// Drives one episode from `first` (what `Environment::open` / `reset` or
/// `scenario::start` returned) and returns why it ended and the last result.
pub fn drive(
    env: &mut Environment,
    background: Background,
    controller: &mut dyn Controller,
    first: StepResult,
    limits: &Limits,
    observers: &mut [&mut dyn Observer],
) -> Result<(Ended, StepResult), EpisodeError> {
    for o in observers.iter_mut() {
        o.start(env, &first)?;
    }
    let mut last = first;
    let mut index = 0;
    let ended = loop {
        if let Some(why) = ended_before(env, background, &last, index, limits)? {
            break why;
        }
        let acting: Vec<_> = last.agents.iter().filter(|a| !a.done).collect();
        let actions = match controller.act(&acting) {
            Ok(actions) => actions,
            Err(source) => return Err(EpisodeError::Control { name: controller.name().to_string(), source }),
        };
        if actions.len() != acting.len() {
            return Err(EpisodeError::ActionCount { name: controller.name().to_string(), got: actions.len(), expected: acting.len() });
        }
        let time = env.time();
        let stepped = match background {
            Background::Sumo => env.step(&actions).map(Some).map_err(ScenarioError::from),
            Background::Log { log, window, config } => scenario::advance(env, log, window, config, index, &actions),
        };
        let next = match stepped {
            Ok(Some(next)) => next,
            Ok(None) => break Ended::Finished,
            Err(source) => return Err(EpisodeError::Step { step: index + 1, time, source }),
        };
        let step = Step { index, acted_on: &last, actions: &actions, raw_actions: controller.raw_actions(), result: &next };
        for o in observers.iter_mut() {
            o.step(env, &step)?;
        }
        last = next;
        index += 1;
    };
    for o in observers.iter_mut() {
        o.finish(env, &last, ended)?;
    }
    Ok((ended, last))
}

/// Whether the episode ends before step `index`.
fn ended_before(env: &mut Environment, background: Background, last: &StepResult, index: usize, limits: &Limits) -> Result<Option<Ended>, EpisodeError> {
    if limits.steps.is_some_and(|n| index >= n) {
        return Ok(Some(Ended::StepLimit));
    }
    if limits.stop.is_some_and(|stop| stop()) {
        return Ok(Some(Ended::Stopped));
    }
    if limits.without_agents && last.agents.iter().all(|a| a.done) {
        return Ok(Some(Ended::NoAgents));
    }
    // a SUMO run without a step limit ends with SUMO's scenario
    if matches!(background, Background::Sumo) && limits.steps.is_none() && env.is_finished()? {
        return Ok(Some(Ended::Finished));
    }
    Ok(None)
}

/// The run metrics as an observer.
impl Observer for BackgroundMetrics {
    fn step(&mut self, env: &mut Environment, _step: &Step) -> Result<(), EpisodeError> {
        let controlled: std::collections::HashSet<VehicleKey> = env.agents().iter().map(|a| a.key).collect();
        self.record(env.scene().vehicles().iter().map(|v| (v.state.key, v.state.speed, v.state.accel)), &controlled);
        Ok(())
    }
}

impl Observer for RunMetrics {
    fn start(&mut self, _env: &mut Environment, first: &StepResult) -> Result<(), EpisodeError> {
        self.record(first);
        Ok(())
    }
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.record(step.result);
        Ok(())
    }
}

/// A controlled car's error against its log after `step` steps of control
/// (step 0 ends 0.1 s after the takeover).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TruthError {
    pub vehicle: String,
    pub step: usize,
    /// Euclidean distance between simulated and logged centre, m.
    pub position: f64,
    /// |simulated - logged| speed, m/s.
    pub speed: f64,
    /// |simulated - logged| offset from the centre of the lane each is on, m
    /// (None where the simulated car is on no lane).
    pub lane_offset: Option<f64>,
}

impl TruthError {
    /// A car's error at `step`: its centre and speed (x, y, v) and its lane
    /// offset (None on no lane) against its logged row.
    pub fn against(vehicle: &str, step: usize, (x, y, speed): (f64, f64, f64), lane_offset: Option<f64>, truth: &crate::ngsim::expert::ExpertRow) -> TruthError {
        TruthError {
            vehicle: vehicle.to_string(),
            step,
            position: math::hypot(x - truth.x, y - truth.y),
            speed: (speed - truth.speed).abs(),
            lane_offset: lane_offset.map(|o| (o - truth.offset).abs()),
        }
    }
}

/// Every controlled car's error against its logged twin, after every step
/// of a scenario of the log.
pub struct LogErrors<'a> {
    pub log: &'a ExpertLog,
    pub window: &'a Window,
    pub config: &'a ScenarioConfig,
    pub errors: Vec<TruthError>,
}

impl<'a> LogErrors<'a> {
    pub fn new(log: &'a ExpertLog, window: &'a Window, config: &'a ScenarioConfig) -> LogErrors<'a> {
        LogErrors { log, window, config, errors: Vec::new() }
    }
}

impl Observer for LogErrors<'_> {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        let frame = scenario::frame_of(self.window, self.config, step.index);
        for a in env.agents() {
            let Some(truth) = self.log.row(frame, &a.id) else { continue };
            let offset = env.scene_index(a.key).and_then(|i| env.scene().vehicles()[i].position).map(|p| p.frenet.offset);
            self.errors.push(TruthError::against(&a.id, step.index, (a.state.x, a.state.y, a.state.speed), offset, truth));
        }
        Ok(())
    }
}

/// What one scenario of the log gave.
pub struct ScenarioOutcome {
    /// Control steps run.
    pub steps: usize,
    pub ended: Ended,
    pub errors: Vec<TruthError>,
    pub metrics: RunMetrics,
}

impl ScenarioOutcome {
    /// True RMSE of the position over every (car, step).
    pub fn position_rmse(&self) -> f64 {
        let n = self.errors.len().max(1) as f64;
        (self.errors.iter().map(|e| e.position * e.position).sum::<f64>() / n).sqrt()
    }
}

/// Counts the steps.
#[derive(Default)]
struct StepCount(usize);

impl Observer for StepCount {
    fn step(&mut self, _env: &mut Environment, _step: &Step) -> Result<(), EpisodeError> {
        self.0 += 1;
        Ok(())
    }
}

/// Runs one scenario in `env` (an environment on the network alone, reset
/// with `seed`): primes on the log, then `controller` drives the window's
/// cars for up to the horizon, or until none is left.
pub fn run_scenario(env: &mut Environment, log: &ExpertLog, window: &Window, config: &ScenarioConfig, controller: &mut dyn Controller, seed: u64) -> Result<ScenarioOutcome, EpisodeError> {
    controller.reset(seed);
    let first = scenario::start(env, log, window, config, seed)?;
    let (mut metrics, mut errors, mut count) = (RunMetrics::default(), LogErrors::new(log, window, config), StepCount::default());
    let limits = Limits { steps: Some((config.horizon / 0.1).round() as usize), without_agents: true, stop: None };
    let (ended, _) = drive(env, Background::Log { log, window, config }, controller, first, &limits, &mut [&mut metrics, &mut errors, &mut count])?;
    Ok(ScenarioOutcome { steps: count.0, ended, errors: errors.errors, metrics })
}
