//! The driving-styles experiment's demonstrations: the oval track's experts
//! (`control::StyledDrivers`) drive for a warm-up, then every car's
//! trajectory is cut into demonstrations of `length` steps (5 s at 10 Hz),
//! each sample the 66 features the environment computes and the expert's
//! action (clipped into the action box, as `demonstrations::extract` does).
//! The first `train` demonstrations in time order are the training set, the
//! next `validation` the validation set, written in the demonstrations
//! format (`demonstrations`); a demonstration's id names its car and chunk
//! (`tailgater.4#2`): its style is the id's first part, a label for
//! evaluation only.
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::control::{Controller, MobilParams, Style, StyledDrivers};
use crate::demonstrations::{self, DemoError, DemoWriter};
use crate::dynamics::{Action, ActionBox};
use crate::env::{EnvConfig, Environment, Selection};
use crate::episode::{self, Background, EpisodeError, Limits, Observer, Step};
use crate::features::{index, FEATURE_COUNT};

/// What to generate.
#[derive(Debug, Clone)]
pub struct StyleDemoConfig {
    /// The oval with its experts (sumo_nets/oval/oval.sumocfg).
    pub sumocfg: PathBuf,
    pub seed: u64,
    /// 0.1 s steps the experts drive before recording (the styles sort themselves out).
    pub warmup_steps: usize,
    pub train: usize,
    pub validation: usize,
    /// Steps per demonstration.
    pub length: usize,
}

impl Default for StyleDemoConfig {
    /// The paper's: 960 and 480 demonstrations of 50 steps.
    fn default() -> Self {
        StyleDemoConfig { sumocfg: "sumo_nets/oval/oval.sumocfg".into(), seed: 1, warmup_steps: 600, train: 960, validation: 480, length: 50 }
    }
}

/// One finished demonstration.
struct Demo {
    id: String,
    start: f64,
    samples: Vec<(f32, [f32; FEATURE_COUNT], [f32; 2])>,
}

/// Records every expert's samples after the warm-up, cut into demonstrations.
struct Recorder<'a> {
    /// Demonstrations finished so far (the episode's stop reads it).
    finished: &'a std::cell::Cell<usize>,
    warmup: usize,
    length: usize,
    open: HashMap<String, (usize, Vec<(f32, [f32; FEATURE_COUNT], [f32; 2])>)>,
    done: Vec<Demo>,
    action_box: ActionBox,
}

impl Observer for Recorder<'_> {
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        if step.index < self.warmup {
            return Ok(());
        }
        let acting = step.acted_on.agents.iter().filter(|a| !a.done);
        for (agent, action) in acting.zip(step.actions) {
            let features = agent.observation.features.map(|v| v as f32);
            let clipped = self.action_box.clip(*action);
            let (chunk, samples) = self.open.entry(agent.id.clone()).or_insert_with(|| (0, Vec::new()));
            samples.push((step.acted_on.time as f32, features, [clipped.accel as f32, clipped.turn_rate as f32]));
            if samples.len() == self.length {
                let samples = std::mem::take(samples);
                let id = format!("{}#{chunk}", agent.id);
                *chunk += 1;
                self.done.push(Demo { id, start: samples[0].0 as f64, samples });
                self.finished.set(self.done.len());
            }
        }
        Ok(())
    }
}

/// A demonstration's step: the observation and the expert's action (clipped into the box).
pub type DemoStep = ([f32; FEATURE_COUNT], crate::dynamics::Action);

/// One demonstration of the styles' datasets: its id (`passive.3#7`), its
/// car, the car's true style (for scoring only), the time of its last
/// sample, and its steps (observations and the expert's clipped actions).
#[derive(Debug, Clone)]
pub struct StyleDemo {
    pub id: String,
    pub car: String,
    pub style: Style,
    pub last_time: f64,
    pub steps: Vec<DemoStep>,
}

/// The demonstrations of a styles dataset (`OUT/styles-validation`), in the file's order.
pub fn read_demos(path: &Path) -> Result<Vec<StyleDemo>, DemoError> {
    let (meta, records) = demonstrations::open(path)?;
    let mut demos: Vec<StyleDemo> = Vec::with_capacity(meta.vehicles.len());
    for id in &meta.vehicles {
        let car = id.split_once('#').map_or(id.as_str(), |(car, _)| car).to_string();
        let style = Style::of_id(&car).ok_or_else(|| DemoError::Io { file: path.to_path_buf(), message: format!("demonstration '{id}' names no style (aggressive.N#k, ...)") })?;
        demos.push(StyleDemo { id: id.clone(), car, style, last_time: f64::NAN, steps: Vec::new() });
    }
    for r in records {
        let r = r?;
        let d = demos.get_mut(r.vehicle as usize).ok_or_else(|| DemoError::Io { file: path.to_path_buf(), message: format!("a record of demonstration {} of {}", r.vehicle, meta.vehicles.len()) })?;
        d.steps.push((r.features, Action { accel: r.action[0] as f64, turn_rate: r.action[1] as f64 }));
        d.last_time = r.time as f64;
    }
    if let Some(d) = demos.iter().find(|d| d.steps.is_empty()) {
        return Err(DemoError::Io { file: path.to_path_buf(), message: format!("demonstration '{}' has no samples", d.id) });
    }
    Ok(demos)
}

/// The oval's edges in driving order.
const LAP: [&str; 4] = ["south", "east", "north", "west"];

/// Keeps every car's route one lap ahead: a route of many laps holds its
/// edges more than once, and SUMO 1.15 aborts in its lane-change model
/// (MSLCM_LC2013::_wantsChange, `curr.lane != nullptr`) once a car the
/// environment moves enters such an edge again; the committed routes are one
/// lap, whose end the drivers' context would see coming (the remaining route
/// is what a forced lane change is judged by). Each time a car enters an
/// edge its route becomes that edge and the three after it.
#[derive(Default)]
pub struct LapRoutes {
    edge_of: HashMap<i32, usize>,
}

impl LapRoutes {
    fn update(&mut self, env: &mut Environment) -> Result<(), crate::env::EnvError> {
        for i in 0..env.scene().len() {
            let record = *env.record(i).expect("a record per scene vehicle");
            let Some(lane) = record.lane else { continue };
            let id = &env.road().lane(lane).id;
            let Some(at) = LAP.iter().position(|e| id.rsplit_once('_').is_some_and(|(edge, _)| edge == *e)) else { continue };
            if self.edge_of.insert(record.handle.0, at) != Some(at) {
                let route: Vec<String> = (0..LAP.len()).map(|k| LAP[(at + k) % LAP.len()].to_string()).collect();
                env.simulation().set_route(record.handle, &route)?;
            }
        }
        Ok(())
    }
}

impl Observer for LapRoutes {
    fn start(&mut self, env: &mut Environment, _first: &crate::env::StepResult) -> Result<(), EpisodeError> {
        self.update(env).map_err(|e| EpisodeError::Observer(e.to_string()))
    }
    fn step(&mut self, env: &mut Environment, _step: &Step) -> Result<(), EpisodeError> {
        self.update(env).map_err(|e| EpisodeError::Observer(e.to_string()))
    }
}

/// Each chosen car's last `length` steps of (observation, expert action
/// clipped into the action box): the burn-in demonstration a learner that
/// takes the car over reads its style from.
pub struct BurnIn {
    ids: std::collections::BTreeSet<String>,
    length: usize,
    action_box: ActionBox,
    pub steps: HashMap<String, std::collections::VecDeque<DemoStep>>,
}

impl BurnIn {
    pub fn new(ids: impl IntoIterator<Item = String>, length: usize) -> BurnIn {
        BurnIn { ids: ids.into_iter().collect(), length, action_box: ActionBox::default(), steps: HashMap::new() }
    }

    /// Car `id`'s burn-in, oldest step first (empty if it was not seen).
    pub fn of(&self, id: &str) -> Vec<DemoStep> {
        self.steps.get(id).map(|s| s.iter().copied().collect()).unwrap_or_default()
    }
}

impl Observer for BurnIn {
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        for (agent, action) in step.acted_on.agents.iter().filter(|a| !a.done).zip(step.actions) {
            if !self.ids.contains(&agent.id) {
                continue;
            }
            let kept = self.steps.entry(agent.id.clone()).or_default();
            kept.push_back((agent.observation.features.map(|v| v as f32), self.action_box.clip(*action)));
            if kept.len() > self.length {
                kept.pop_front();
            }
        }
        Ok(())
    }
}

/// The oval's environment: every car observed with its driving context
/// (the experts' IDM + MOBIL read it), SUMO's messages to the log.
pub fn open_oval(sumocfg: &Path, seed: u64) -> Result<(Environment, crate::env::StepResult), crate::env::EnvError> {
    let mut env_config = EnvConfig::new(sumocfg);
    env_config.seed = seed;
    env_config.selection = Selection::All;
    env_config.driving_context = true;
    env_config.quiet_sumo = true;
    Environment::open(env_config)
}

/// Per style, over its demonstrations' samples: the mean speed (m/s), the
/// headway it keeps when it follows (the 10th percentile of its time gap
/// where a leader is seen, s: the mean mixes in free driving, where slow
/// styles see nobody ahead) and the mean absolute acceleration (m/s²).
#[derive(Debug, Clone, Serialize)]
pub struct StyleSummary {
    pub demonstrations: usize,
    pub mean_speed: f64,
    pub following_time_gap: f64,
    pub mean_accel_abs: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct StyleDemoReport {
    /// What made them: the oval's config, the seed, the warm-up and the
    /// demonstrations' length (the styles evaluation drives the same oval
    /// again to take the validation cars over where their demonstrations end).
    pub sumocfg: PathBuf,
    pub seed: u64,
    pub warmup_steps: usize,
    pub length: usize,
    pub train: BTreeMap<String, StyleSummary>,
    pub validation: BTreeMap<String, StyleSummary>,
    pub cars: usize,
    pub simulated_seconds: f64,
}

fn summarise(demos: &[Demo]) -> BTreeMap<String, StyleSummary> {
    let mut out = BTreeMap::new();
    for style in Style::ALL {
        let of: Vec<&Demo> = demos.iter().filter(|d| Style::of_id(&d.id) == Some(style)).collect();
        let samples: Vec<&[f32; FEATURE_COUNT]> = of.iter().flat_map(|d| d.samples.iter().map(|s| &s.1)).collect();
        let mean = |f: &dyn Fn(&[f32; FEATURE_COUNT]) -> f64| samples.iter().map(|s| f(s)).sum::<f64>() / samples.len().max(1) as f64;
        let mut gaps: Vec<f64> = samples.iter().filter(|s| s[index::TIMEGAP_MISSING] < 0.5).map(|s| s[index::TIMEGAP] as f64).collect();
        gaps.sort_by(f64::total_cmp);
        out.insert(
            style.name().to_string(),
            StyleSummary {
                demonstrations: of.len(),
                mean_speed: mean(&|s| s[index::SPEED] as f64),
                following_time_gap: gaps.get(gaps.len() / 10).copied().unwrap_or(f64::NAN),
                mean_accel_abs: mean(&|s| (s[index::ACCEL] as f64).abs()),
            },
        );
    }
    out
}

/// Drives the oval and writes `OUT/styles-train.{bin,json}`,
/// `OUT/styles-validation.{bin,json}` and `OUT/styles-summary.json`.
pub fn generate(config: &StyleDemoConfig, out: &Path) -> Result<StyleDemoReport, DemoError> {
    let io = |file: &Path| { let file = file.to_path_buf(); move |e: std::io::Error| DemoError::Io { file: file.clone(), message: e.to_string() } };
    std::fs::create_dir_all(out).map_err(io(out))?;
    let (mut env, first) = open_oval(&config.sumocfg, config.seed)?;
    let mut experts = StyledDrivers::new(MobilParams::default());
    experts.reset(config.seed);
    let wanted = config.train + config.validation;
    // the cars record in step, so a round of demonstrations (one a car)
    // finishes within one step: stopping once enough are done cuts none
    let finished = std::cell::Cell::new(0);
    let mut recorder = Recorder { finished: &finished, warmup: config.warmup_steps, length: config.length, open: HashMap::new(), done: Vec::new(), action_box: ActionBox::default() };
    let round_done = || finished.get() >= wanted;
    let steps = config.warmup_steps + wanted * config.length;
    let limits = Limits { steps: Some(steps), without_agents: false, stop: Some(&round_done) };
    episode::drive(&mut env, Background::Sumo, &mut experts, first, &limits, &mut [&mut LapRoutes::default(), &mut recorder]).map_err(|e| DemoError::Io { file: config.sumocfg.clone(), message: e.to_string() })?;
    let simulated_seconds = env.time();
    env.close()?;
    let cars = recorder.open.len();
    let mut demos = recorder.done;
    if demos.len() < wanted {
        return Err(DemoError::Io { file: config.sumocfg.clone(), message: format!("{} demonstrations of {} steps in {steps} steps, {wanted} asked for", demos.len(), config.length) });
    }
    demos.sort_by(|a, b| a.start.total_cmp(&b.start).then_with(|| a.id.cmp(&b.id)));
    let validation = demos.split_off(config.train);
    let validation = &validation[..config.validation];
    for (name, set) in [("styles-train", &demos[..]), ("styles-validation", validation)] {
        let mut writer = DemoWriter::create(&out.join(name), &config.sumocfg)?;
        for d in set {
            for (time, features, action) in &d.samples {
                writer.push(&d.id, *time, *features, *action)?;
            }
        }
        writer.finish()?;
    }
    let report = StyleDemoReport { sumocfg: config.sumocfg.clone(), seed: config.seed, warmup_steps: config.warmup_steps, length: config.length, train: summarise(&demos), validation: summarise(validation), cars, simulated_seconds };
    let path = out.join("styles-summary.json");
    crate::output::write(&path, (serde_json::to_string_pretty(&report).expect("serialises") + "\n").as_bytes()).map_err(io(&path))?;
    Ok(report)
}
