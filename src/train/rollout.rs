//! Rollouts of the shared policy: episodes on NGSIM windows or on a SUMO
//! scenario, in this process or in worker processes (libsumo holds one
//! simulation per process, and some inputs abort SUMO outright: a worker that
//! dies is reported, replaced, and its episodes run again).
//!
//! Worker protocol: the trainer starts `sumo-gail rollout-worker --config C [--set K=V ...]`
//! and writes one JSON `Request` per line on its stdin (the policy file to
//! load and the episodes to run); the worker answers one JSON `Response` line
//! on its stdout.
use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::posterior::{self, Posterior};
use super::{Method, SceneConfig, TrainConfig, TrainError};
use crate::control::{Controller, MobilParams, StyledTraffic};
use crate::env::{EnvConfig, Environment, Selection, StepResult};
use crate::episode::{self, Background, Ended, EpisodeError, Limits, LogErrors, Observer, Step};
use crate::features::Events;
use crate::policy::{GaussianPolicy, PolicyController};
use crate::process::ChildProcess;
use crate::scenario::{self, Background as ScenarioBackground, ExpertLog, ScenarioConfig};
use crate::scene::VehicleKey;
use crate::style_demos::{BurnIn, LapRoutes};

/// How long a worker may take for one request before it counts as hung.
const WORKER_TIMEOUT: Duration = Duration::from_secs(600);
/// Attempts at a worker's episodes before the iteration fails.
const WORKER_ATTEMPTS: usize = 3;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Transition {
    pub obs: Vec<f32>,
    pub unit: [f32; 2],
    /// Events and penalty inputs of the state the action led to.
    pub events: Events,
    pub accel: f64,
    pub road_edge: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trajectory {
    pub steps: Vec<Transition>,
    /// The observation the value bootstraps from where the trajectory was cut
    /// short rather than ended: the one after the last step (the horizon, the
    /// batch, a car handed back), or the last real one (the car left the
    /// network). None: a true terminal state (no config makes one today:
    /// collisions and off-road driving are not terminal, as in the reference).
    pub tail: Option<Vec<f32>>,
    /// The car left the network (a lane end, SUMO removed it) before the horizon.
    #[serde(default)]
    pub left: bool,
    /// The latent code it drove with (InfoGAIL), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub code: Option<i64>,
    /// The code was drawn from the uniform prior (what the posterior trains on).
    #[serde(default)]
    pub code_from_prior: bool,
}

/// One episode to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Job {
    pub seed: u64,
    pub agents: usize,
    /// Act with the policy's mean (the trainer's fixed evaluation), not a sample.
    #[serde(default)]
    pub mean_action: bool,
    /// On a window of the evaluation's held-out store (`[gail.evaluation] expert_store`).
    #[serde(default)]
    pub held_out: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Episode {
    pub trajectories: Vec<Trajectory>,
    /// Sum and count of the distances between controlled cars and their logs.
    pub error_sum: f64,
    pub error_count: usize,
    #[serde(default)]
    pub timings: RolloutTimings,
}

/// Where an episode's time went, in seconds (the training benchmark's split).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RolloutTimings {
    /// Loading the scene and replaying the log before the takeover.
    pub start: f64,
    /// SUMO's own steps.
    pub sumo: f64,
    /// Integrating the dynamics and placing the cars in SUMO.
    pub control: f64,
    /// Reading the vehicles and building the scene.
    pub read: f64,
    /// Features and events of the controlled cars, hand-backs and takeovers.
    pub features: f64,
    /// The rest of the loop: the policy's forward pass, the background's log replay, recording.
    pub policy_and_loop: f64,
    pub total: f64,
}

impl RolloutTimings {
    pub fn add(&mut self, o: &RolloutTimings) {
        self.start += o.start;
        self.sumo += o.sumo;
        self.control += o.control;
        self.read += o.read;
        self.features += o.features;
        self.policy_and_loop += o.policy_and_loop;
        self.total += o.total;
    }

    /// From the environment's step timings over the driving part, its wall time and the start's.
    fn from_steps(steps: &crate::env::StepTimings, start: f64, driving: f64) -> RolloutTimings {
        let (sumo, control, read) = (steps.sumo_step.as_secs_f64(), steps.control.as_secs_f64(), (steps.read + steps.scene).as_secs_f64());
        let features = (steps.observe + steps.bookkeeping).as_secs_f64();
        RolloutTimings { start, sumo, control, read, features, policy_and_loop: (driving - sumo - control - read - features).max(0.0), total: start + driving }
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub struct Request {
    pub policy: PathBuf,
    /// Burn-InfoGAIL's posterior, which reads the burn-ins.
    #[serde(default)]
    pub posterior: Option<PathBuf>,
    pub jobs: Vec<Job>,
    pub horizon: usize,
}

/// What a rollout drives with: the policy, and for Burn-InfoGAIL the
/// posterior that reads each car's burn-in to draw its code.
#[derive(Clone, Copy)]
pub struct Learner<'a> {
    pub policy: &'a GaussianPolicy,
    pub posterior: Option<&'a Posterior>,
}

/// Where the files a worker loads a `Learner` from are.
#[derive(Debug, Clone, Default)]
pub struct Published {
    pub policy: PathBuf,
    pub posterior: Option<PathBuf>,
}

/// How each learner car of an oval episode gets its latent code.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CodeDraw {
    /// A policy without one (GAIL).
    None,
    /// Uniformly from this many codes (InfoGAIL).
    Uniform(i64),
    /// From the posterior's reading of the car's burn-in (Burn-InfoGAIL),
    /// but for a `prior_share` of the cars (drawn by the seed), whose code is
    /// drawn uniformly: the posterior learns from those alone (trained on
    /// codes it drew itself, it collapsed onto one: see `LatentConfig::prior_share`).
    BurnIn { prior_share: f64 },
}

/// A car's latent code and whether it was drawn from the uniform prior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Code {
    pub z: i64,
    pub from_prior: bool,
}

#[derive(Debug, Serialize, Deserialize)]
pub enum Response {
    Episodes(Vec<Episode>),
    Failed(String),
}

/// Episode sources.
pub enum Scenes {
    /// Windows of the training store, and of the evaluation's held-out one when the config names one.
    Ngsim { log: ExpertLog, held_out: Option<ExpertLog>, config: ScenarioConfig, reactive_share: f64 },
    Sumo,
    /// The driving-styles oval: learners taken over from their experts after
    /// `warmup + burn_in` steps.
    Oval { warmup: usize, burn_in: usize, codes: CodeDraw },
}

/// Opens the scenes of a config: the source and the environment it runs in.
pub fn open_scenes(config: &TrainConfig) -> Result<(Scenes, Environment), TrainError> {
    let g = config.gail.as_ref().ok_or_else(|| TrainError::Config { file: config.source.clone().unwrap_or_default(), message: "the [gail] section is missing".into() })?;
    let bad = |m: String| TrainError::Config { file: "[gail.scenes]".into(), message: m };
    match &g.scenes {
        SceneConfig::Ngsim { expert_store, network, background, prime, sumo_carries, reactive_share } => {
            let log = ExpertLog::load(expert_store).map_err(|e| bad(e.to_string()))?;
            let mut c = EnvConfig::new(network);
            c.selection = Selection::Ids(Vec::new());
            c.quiet_sumo = true;
            let (env, _) = Environment::open(c).map_err(|e| bad(e.to_string()))?;
            let sc = ScenarioConfig { prime: *prime, horizon: g.horizon as f64 * 0.1, agents: g.agents, background: *background, sumo_carries: *sumo_carries };
            let held_out = g.evaluation.expert_store.as_ref().map(|p| ExpertLog::load(p).map_err(|e| bad(format!("[gail.evaluation] expert_store: {e}")))).transpose()?;
            Ok((Scenes::Ngsim { log, held_out, config: sc, reactive_share: *reactive_share }, env))
        }
        SceneConfig::Sumo { sumo_config, warmup } => {
            let mut c = EnvConfig::new(sumo_config);
            c.selection = Selection::Count(g.agents);
            c.takeover_departing = false;
            c.warmup = *warmup;
            c.quiet_sumo = true;
            let (env, _) = Environment::open(c).map_err(|e| bad(e.to_string()))?;
            Ok((Scenes::Sumo, env))
        }
        SceneConfig::Oval { sumo_config, warmup, burn_in } => {
            let (env, _) = crate::style_demos::open_oval(sumo_config, config.seed).map_err(|e| bad(e.to_string()))?;
            let codes = match config.method {
                Method::InfoGail => CodeDraw::Uniform(g.latent.codes),
                Method::BurnInfoGail => CodeDraw::BurnIn { prior_share: g.latent.prior_share },
                _ => CodeDraw::None,
            };
            Ok((Scenes::Oval { warmup: *warmup, burn_in: *burn_in, codes }, env))
        }
    }
}

/// The error with its causes ("step 3 (t = 5.3 s): ...: what SUMO said"):
/// the message crosses to the trainer as text, and a bare outer line names no cause.
fn env_error(e: impl std::error::Error) -> TrainError {
    let mut message = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        message = format!("{message}: {c}");
        cause = c.source();
    }
    TrainError::Io { file: "rollout".into(), message }
}

/// One episode with the shared policy (sampled actions). Its randomness
/// (window, cars, action noise) comes from `job.seed` alone.
pub fn episode(env: &mut Environment, scenes: &Scenes, learner: Learner, job: Job, horizon: usize) -> Result<Episode, TrainError> {
    if let Scenes::Oval { warmup, burn_in, codes } = *scenes {
        return oval_episode(env, learner, job, horizon, (warmup, burn_in), codes);
    }
    let policy = learner.policy;
    let mut rng = ChaCha8Rng::seed_from_u64(job.seed);
    let mut controller = PolicyController::new(policy, !job.mean_action, "rollout".into());
    let mut recorder = Recorder::default();
    let limits = Limits { steps: Some(horizon), without_agents: true, stop: None };
    let (mut error_sum, mut error_count) = (0.0, 0usize);
    let started = std::time::Instant::now();
    let start_seconds;
    match scenes {
        Scenes::Ngsim { log, held_out, config, reactive_share } => {
            let log = if job.held_out { held_out.as_ref().unwrap_or(log) } else { log };
            let config = ScenarioConfig { agents: job.agents, background: episode_background(config.background, *reactive_share, &job), ..*config };
            let Some(window) = log.sample(&config, &mut rng) else { return Ok(Episode { trajectories: Vec::new(), error_sum, error_count, timings: RolloutTimings::default() }) };
            let first = scenario::start(env, log, &window, &config, job.seed).map_err(env_error)?;
            controller.reset(job.seed);
            start_seconds = started.elapsed().as_secs_f64();
            env.take_timings();
            let mut errors = LogErrors::new(log, &window, &config);
            episode::drive(env, Background::Log { log, window: &window, config: &config }, &mut controller, first, &limits, &mut [&mut recorder, &mut errors]).map_err(env_error)?;
            error_sum = errors.errors.iter().map(|e| e.position).sum();
            error_count = errors.errors.len();
        }
        Scenes::Oval { .. } => unreachable!("driven by oval_episode"),
        Scenes::Sumo => {
            env.set_selection(Selection::Count(job.agents));
            let first = env.reset(job.seed).map_err(env_error)?;
            controller.reset(job.seed);
            start_seconds = started.elapsed().as_secs_f64();
            env.take_timings();
            episode::drive(env, Background::Sumo, &mut controller, first, &limits, &mut [&mut recorder]).map_err(env_error)?;
        }
    }
    let timings = RolloutTimings::from_steps(&env.take_timings(), start_seconds, started.elapsed().as_secs_f64() - start_seconds);
    Ok(Episode { trajectories: recorder.trajectories, error_sum, error_count, timings })
}

/// An episode on the oval: its experts drive `warmup` steps, then `burn_in`
/// more, the burn-in demonstrations of `job.agents` cars drawn by the seed
/// among those on the track; then each of those gets its code and the
/// policy drives them for `horizon` steps among the experts.
fn oval_episode(env: &mut Environment, learner: Learner, job: Job, horizon: usize, (warmup, burn_in): (usize, usize), draw: CodeDraw) -> Result<Episode, TrainError> {
    let started = std::time::Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(job.seed);
    let first = env.reset(job.seed).map_err(env_error)?;
    let controller = PolicyController::new(learner.policy, !job.mean_action, "rollout".into());
    let mut traffic = StyledTraffic::new(controller, Vec::new(), MobilParams::default());
    traffic.reset(job.seed);
    let mut laps = LapRoutes::default();
    let warm = Limits { steps: Some(warmup), without_agents: false, stop: None };
    let (_, last) = episode::drive(env, Background::Sumo, &mut traffic, first, &warm, &mut [&mut laps]).map_err(env_error)?;
    let ids = choose_cars(&last, job.agents, &mut rng);
    let mut burn = BurnIn::new(ids.clone(), burn_in);
    let burning = Limits { steps: Some(burn_in), without_agents: false, stop: None };
    let (_, last) = episode::drive(env, Background::Sumo, &mut traffic, last, &burning, &mut [&mut laps, &mut burn]).map_err(env_error)?;
    let codes = draw_codes(draw, learner, &ids, &burn, &mut rng)?;
    for (id, code) in &codes {
        traffic.learner_mut().set_code(id, code.z);
    }
    traffic.take_over(ids.iter().cloned());
    let start_seconds = started.elapsed().as_secs_f64();
    env.take_timings();
    let mut recorder = Recorder { only: Some(ids.into_iter().collect()), codes, ..Recorder::default() };
    let limits = Limits { steps: Some(horizon), without_agents: false, stop: None };
    episode::drive(env, Background::Sumo, &mut traffic, last, &limits, &mut [&mut laps, &mut recorder]).map_err(env_error)?;
    let timings = RolloutTimings::from_steps(&env.take_timings(), start_seconds, started.elapsed().as_secs_f64() - start_seconds);
    Ok(Episode { trajectories: recorder.trajectories, error_sum: 0.0, error_count: 0, timings })
}

/// `n` of the result's cars (all if fewer), drawn by `rng` from their ids in order.
pub fn choose_cars(first: &StepResult, n: usize, rng: &mut impl Rng) -> Vec<String> {
    let mut ids: Vec<String> = first.agents.iter().filter(|a| !a.done).map(|a| a.id.clone()).collect();
    ids.sort();
    let n = n.min(ids.len());
    ids.partial_shuffle(rng, n);
    let mut chosen = ids[..n].to_vec();
    chosen.sort();
    chosen
}

/// Each learner car's code, as `draw` says; drawn in the cars' order.
pub fn draw_codes(draw: CodeDraw, learner: Learner, ids: &[String], burn: &BurnIn, rng: &mut impl Rng) -> Result<HashMap<String, Code>, TrainError> {
    let mut codes = HashMap::new();
    let uniform = |rng: &mut dyn rand::RngCore| Code { z: rng.gen_range(0..learner.policy.latent_codes().max(1)), from_prior: true };
    for id in ids {
        let code = match draw {
            CodeDraw::None => continue,
            CodeDraw::Uniform(k) => Code { z: rng.gen_range(0..k), from_prior: true },
            CodeDraw::BurnIn { prior_share } if rng.gen_bool(prior_share.clamp(0.0, 1.0)) => uniform(rng),
            CodeDraw::BurnIn { .. } => {
                let q = learner.posterior.ok_or_else(|| TrainError::Config { file: "rollout".into(), message: "Burn-InfoGAIL's rollouts need its posterior".into() })?;
                let steps = burn.of(id);
                if steps.is_empty() {
                    return Err(TrainError::Io { file: "rollout".into(), message: format!("car '{id}' has no burn-in to read its code from") });
                }
                Code { z: posterior::draw_code(&q.burn_in_log_probs(learner.policy, &steps), rng), from_prior: false }
            }
        };
        codes.insert(id.clone(), code);
    }
    Ok(codes)
}

/// The background of one episode: a replayed one turns reactive in a
/// `reactive_share` of the training episodes, drawn from the job's seed on a
/// stream of its own (the window and the cars are drawn as without it).
fn episode_background(configured: ScenarioBackground, reactive_share: f64, job: &Job) -> ScenarioBackground {
    if configured == ScenarioBackground::Replay && !job.held_out && reactive_share > 0.0 {
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(job.seed, 0x2eac7));
        if rng.gen_bool(reactive_share.min(1.0)) {
            return ScenarioBackground::Reactive;
        }
    }
    configured
}

/// Records each controlled car's transitions: what it saw, the policy's raw
/// sample, and the events and penalty inputs of the state the action led to.
#[derive(Default)]
struct Recorder {
    /// Only these cars (the policy's among experts), when set.
    only: Option<std::collections::BTreeSet<String>>,
    /// Each car's latent code.
    codes: HashMap<String, Code>,
    open: HashMap<VehicleKey, Trajectory>,
    done: Vec<(VehicleKey, Trajectory)>,
    /// Filled by `finish`, in a deterministic order.
    trajectories: Vec<Trajectory>,
}

impl Observer for Recorder {
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        let units = step.raw_actions.ok_or_else(|| EpisodeError::Observer("a rollout needs a policy's raw actions".into()))?;
        let policy_driven = |a: &&crate::env::AgentStep| !a.done && self.only.as_ref().map_or(true, |only| only.contains(&a.id));
        let driven: Vec<&crate::env::AgentStep> = step.acted_on.agents.iter().filter(policy_driven).collect();
        if driven.len() != units.len() {
            return Err(EpisodeError::Observer(format!("step {}: {} raw actions for the policy's {} cars", step.index, units.len(), driven.len())));
        }
        for (a, unit) in driven.into_iter().zip(units) {
            let obs = a.observation.features.map(|f| f as f32).to_vec();
            let transition = Transition { obs, unit: *unit, events: Events::default(), accel: 0.0, road_edge: 1.0 };
            let code = self.codes.get(&a.id).copied();
            let (code, code_from_prior) = (code.map(|c| c.z), code.is_some_and(|c| c.from_prior));
            self.open.entry(a.key).or_insert_with(|| Trajectory { steps: Vec::new(), tail: None, left: false, code, code_from_prior }).steps.push(transition);
        }
        for a in step.result.agents.iter().filter(|a| !a.new) {
            let Some(trajectory) = self.open.get_mut(&a.key) else { continue };
            // a car that left has a placeholder observation (all zeros): its last
            // transition keeps no events and no penalty inputs, and the value
            // bootstraps from the last real observation, the one it acted on
            let left = a.observation.events.left_network;
            if let (Some(last), false) = (trajectory.steps.last_mut(), left) {
                let f = &a.observation.features;
                last.events = a.observation.events;
                last.accel = f[crate::features::index::ACCEL];
                last.road_edge = f[crate::features::index::ROAD_EDGE_LEFT].min(f[crate::features::index::ROAD_EDGE_RIGHT]);
            }
            if a.done {
                let mut t = self.open.remove(&a.key).expect("just found");
                t.left = left;
                t.tail = if left { t.steps.last().map(|s| s.obs.clone()) } else { Some(a.observation.features.map(|f| f as f32).to_vec()) };
                self.done.push((a.key, t));
            }
        }
        Ok(())
    }

    fn finish(&mut self, _env: &mut Environment, last: &StepResult, _ended: Ended) -> Result<(), EpisodeError> {
        // cut by the horizon: bootstrap from the last observation
        for a in last.agents.iter().filter(|a| !a.done) {
            if let Some(mut t) = self.open.remove(&a.key) {
                t.tail = Some(a.observation.features.map(|f| f as f32).to_vec());
                self.done.push((a.key, t));
            }
        }
        let mut done: Vec<(VehicleKey, Trajectory)> = std::mem::take(&mut self.done);
        done.extend(self.open.drain());
        done.retain(|(_, t)| !t.steps.is_empty());
        // a deterministic order (HashMap iteration is not)
        done.sort_by_key(|(k, _)| *k);
        self.trajectories = done.into_iter().map(|(_, t)| t).collect();
        Ok(())
    }
}

/// Where episodes run.
pub enum Rollouts {
    Local { scenes: Box<Scenes>, env: Box<Environment> },
    Workers(WorkerPool),
}

impl Rollouts {
    /// In this process (`workers` 0 or 1) or in `workers` worker processes.
    pub fn open(config: &TrainConfig, workers: usize, out: &Path) -> Result<Rollouts, TrainError> {
        if workers <= 1 {
            let (scenes, env) = open_scenes(config)?;
            return Ok(Rollouts::Local { scenes: Box::new(scenes), env: Box::new(env) });
        }
        let config_path = config.source.clone().ok_or_else(|| TrainError::Config { file: "config".into(), message: "worker processes need the config file it was loaded from".into() })?;
        Ok(Rollouts::Workers(WorkerPool::start(&config_path, &config.overrides, workers, out)?))
    }

    /// Episodes that can run at once.
    pub fn parallelism(&self) -> usize {
        match self {
            Rollouts::Local { .. } => 1,
            Rollouts::Workers(p) => p.workers.len(),
        }
    }

    /// Makes the current learner available to the workers (files); returns their paths.
    pub fn publish(&mut self, learner: Learner) -> Result<Published, TrainError> {
        match self {
            Rollouts::Local { .. } => Ok(Published::default()),
            Rollouts::Workers(p) => {
                p.version += 1;
                let path = p.dir.join(format!("policy-{}.pt", p.version));
                learner.policy.save(&path)?;
                let posterior = learner.posterior.map(|q| {
                    let file = posterior::file_beside(&path);
                    q.save(&file).map(|_| file)
                });
                let posterior = posterior.transpose()?;
                if p.version > 1 {
                    let old = p.dir.join(format!("policy-{}.pt", p.version - 1));
                    let _ = std::fs::remove_file(posterior::file_beside(&old));
                    let _ = std::fs::remove_file(old);
                }
                Ok(Published { policy: path, posterior })
            }
        }
    }

    /// Runs the jobs; episodes come back in job order.
    pub fn collect(&mut self, learner: Learner, published: &Published, jobs: &[Job], horizon: usize) -> Result<Vec<Episode>, TrainError> {
        match self {
            Rollouts::Local { scenes, env } => jobs.iter().map(|&j| episode(env, scenes, learner, j, horizon)).collect(),
            Rollouts::Workers(p) => p.collect(published, jobs, horizon),
        }
    }
}

pub struct WorkerPool {
    config: PathBuf,
    overrides: Vec<String>,
    workers: Vec<ChildProcess>,
    dir: PathBuf,
    version: u64,
    /// Workers that died and were replaced.
    pub replaced: usize,
}

impl WorkerPool {
    fn start(config: &Path, overrides: &[String], n: usize, out: &Path) -> Result<WorkerPool, TrainError> {
        let dir = out.join("workers");
        std::fs::create_dir_all(&dir).map_err(|e| TrainError::Io { file: dir.clone(), message: e.to_string() })?;
        let workers = (0..n).map(|_| spawn(config, overrides)).collect::<Result<_, _>>()?;
        Ok(WorkerPool { config: config.to_path_buf(), overrides: overrides.to_vec(), workers, dir, version: 0, replaced: 0 })
    }

    fn collect(&mut self, published: &Published, jobs: &[Job], horizon: usize) -> Result<Vec<Episode>, TrainError> {
        let n = self.workers.len();
        let shares: Vec<Vec<(usize, Job)>> = (0..n).map(|w| jobs.iter().copied().enumerate().filter(|(i, _)| i % n == w).collect()).collect();
        let requests: Vec<Request> = shares.iter().map(|share| Request { policy: published.policy.clone(), posterior: published.posterior.clone(), jobs: share.iter().map(|(_, j)| *j).collect(), horizon }).collect();
        // every worker gets its share first, so that they all run at once
        let mut sent: Vec<Result<(), String>> = (0..n).map(|w| if shares[w].is_empty() { Ok(()) } else { self.send(w, &requests[w]) }).collect();
        let mut results: Vec<Option<Episode>> = vec![None; jobs.len()];
        for w in (0..n).filter(|&w| !shares[w].is_empty()) {
            let mut attempt = 0;
            loop {
                attempt += 1;
                let answer = std::mem::replace(&mut sent[w], Ok(())).and_then(|_| self.receive(w));
                match answer {
                    Ok(episodes) if episodes.len() == shares[w].len() => {
                        for ((i, _), e) in shares[w].iter().zip(episodes) {
                            results[*i] = Some(e);
                        }
                        break;
                    }
                    Ok(episodes) => self.replace(w, &format!("answered {} episodes for {}", episodes.len(), shares[w].len()))?,
                    Err(why) => self.replace(w, &why)?,
                }
                if attempt >= WORKER_ATTEMPTS {
                    return Err(TrainError::Io { file: self.config.clone(), message: format!("rollout worker {w} failed {attempt} times on seeds {:?}", requests[w].jobs.iter().map(|j| j.seed).collect::<Vec<_>>()) });
                }
                sent[w] = self.send(w, &requests[w]);
            }
        }
        Ok(results.into_iter().map(|e| e.expect("every job answered")).collect())
    }

    /// Writes a request to worker `w`; Err describes why it could not be.
    fn send(&mut self, w: usize, request: &Request) -> Result<(), String> {
        self.workers[w].send(&serde_json::to_string(request).expect("requests serialise"))
    }

    /// Worker `w`'s answer to its request; Err describes why it failed (died, hung, said so).
    fn receive(&mut self, w: usize) -> Result<Vec<Episode>, String> {
        let answer = self.workers[w].receive(WORKER_TIMEOUT)?;
        match serde_json::from_str::<Response>(&answer) {
            Ok(Response::Episodes(e)) => Ok(e),
            Ok(Response::Failed(why)) => Err(format!("failed: {why}")),
            Err(e) => Err(format!("answered something unreadable ({e})")),
        }
    }

    fn replace(&mut self, w: usize, why: &str) -> Result<(), TrainError> {
        crate::say_err!("warning: rollout worker {w} {why}; starting a new one and running its episodes again");
        self.workers[w].kill();
        self.workers[w] = spawn(&self.config, &self.overrides)?;
        self.replaced += 1;
        Ok(())
    }

    /// Process ids of the workers (for tests and diagnostics).
    pub fn pids(&self) -> Vec<u32> {
        self.workers.iter().map(ChildProcess::id).collect()
    }
}

fn spawn(config: &Path, overrides: &[String]) -> Result<ChildProcess, TrainError> {
    let exe = std::env::var_os("SUMO_GAIL_WORKER_EXE").map(PathBuf::from).or_else(|| std::env::current_exe().ok()).unwrap_or_else(|| PathBuf::from("sumo-gail"));
    let mut command = Command::new(&exe);
    command
        .arg("rollout-worker")
        .arg("--config")
        .arg(config)
        .args(overrides.iter().flat_map(|o| ["--set", o.as_str()]))
        // a worker's policy runs on a handful of cars: OpenBLAS's own threads
        // would only spin on the cores the simulations need
        .env("OPENBLAS_NUM_THREADS", "1")
        .stderr(Stdio::inherit());
    ChildProcess::spawn(command).map_err(|e| TrainError::Io { file: exe.clone(), message: format!("cannot start a rollout worker: {e}") })
}

/// Fault injection for tests: when this variable names a file that does not
/// exist yet, the worker creates it and aborts on its first request, as libsumo
/// does on some inputs.
pub const ABORT_ONCE_VARIABLE: &str = "SUMO_GAIL_WORKER_ABORT_ONCE";

/// The worker's side: answers requests on stdin until it closes. Its scenes
/// and features run on this thread alone (rayon's pool is this thread): the
/// step's parallel parts are too small to share, handing each to a sleeping
/// pool thread and back cost more than it saved, and the workers already
/// use every core.
pub fn serve(config: &TrainConfig) -> Result<(), TrainError> {
    rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global().map_err(env_error)?;
    let (scenes, mut env) = open_scenes(config)?;
    let abort_once = std::env::var_os(ABORT_ONCE_VARIABLE).map(PathBuf::from);
    let mut loaded: Option<(PathBuf, GaussianPolicy)> = None;
    let mut loaded_posterior: Option<(PathBuf, Posterior)> = None;
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout();
    for line in stdin.lock().lines() {
        let line = line.map_err(env_error)?;
        if let Some(marker) = abort_once.as_ref().filter(|m| !m.exists()) {
            let _ = std::fs::write(marker, b"aborted");
            std::process::abort();
        }
        let response = match serde_json::from_str::<Request>(&line) {
            Err(e) => Response::Failed(format!("unreadable request: {e}")),
            Ok(request) => {
                if loaded.as_ref().map_or(true, |(p, _)| *p != request.policy) {
                    loaded = Some((request.policy.clone(), GaussianPolicy::load(&request.policy)?));
                }
                if let Some(path) = request.posterior.as_ref().filter(|p| loaded_posterior.as_ref().map_or(true, |(l, _)| l != *p)) {
                    loaded_posterior = Some((path.clone(), Posterior::load(path, 1e-3)?));
                }
                let learner = Learner { policy: &loaded.as_ref().expect("just loaded").1, posterior: request.posterior.as_ref().and(loaded_posterior.as_ref()).map(|(_, q)| q) };
                match request.jobs.iter().map(|&j| episode(&mut env, &scenes, learner, j, request.horizon)).collect::<Result<Vec<_>, _>>() {
                    Ok(e) => Response::Episodes(e),
                    Err(e) => Response::Failed(e.to_string()),
                }
            }
        };
        writeln!(stdout, "{}", serde_json::to_string(&response).expect("responses serialise")).map_err(env_error)?;
        stdout.flush().map_err(env_error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_share_of_training_episodes_turns_reactive_by_their_seeds_alone() {
        let job = |seed: u64, held_out: bool| Job { seed, agents: 10, mean_action: false, held_out };
        let reactive = |share: f64, held_out: bool| (0..400).filter(|&s| episode_background(ScenarioBackground::Replay, share, &job(s, held_out)) == ScenarioBackground::Reactive).count();
        assert_eq!(reactive(0.0, false), 0);
        assert_eq!(reactive(1.0, false), 400);
        assert_eq!(reactive(1.0, true), 0, "the held-out evaluation stays replayed");
        let half = reactive(0.5, false);
        assert!((160..=240).contains(&half), "{half} of 400");
        // the same seed, the same draw; a reactive config stays reactive
        assert_eq!(episode_background(ScenarioBackground::Replay, 0.5, &job(7, false)), episode_background(ScenarioBackground::Replay, 0.5, &job(7, false)));
        assert_eq!(episode_background(ScenarioBackground::Reactive, 0.0, &job(7, false)), ScenarioBackground::Reactive);
    }

    #[test]
    fn a_failed_step_reaches_the_trainer_with_its_cause() {
        let cause = crate::env::EnvError::NonFiniteAction { vehicle: "car7".into(), time: 5.0, action: crate::dynamics::Action { accel: f64::NAN, turn_rate: 0.0 } };
        let error = EpisodeError::Step { step: 1, time: 5.0, source: crate::scenario::ScenarioError::Env(cause) };
        let TrainError::Io { message, .. } = env_error(error) else { panic!("an Io error") };
        assert!(message.starts_with("step 1 (t = 5.0 s): ") && message.contains("car7"), "{message}");
    }
}
