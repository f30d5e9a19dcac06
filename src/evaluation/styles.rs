//! The driving-styles experiment's evaluation (the paper's "Disentangling
//! Driving Styles"): every model takes cars of the oval over where their
//! validation demonstrations end (the burn-in), drives them among the
//! experts, and is measured against what the experts did from there (the
//! oval's expert-only run, the same seed): RMSE of speed and position over
//! the horizon, and the emergent rates, through the same episode loop,
//! counters and report as the evaluation against the log. Beyond the paper:
//! how well a model's latent code recovers the true style, by a
//! nearest-centroid classifier from code to style, fitted on the training
//! demonstrations' codes and scored on the validation ones, with its
//! confusion matrix.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{EmergentCounter, EmergentTotals, EvalConfig, ModelReport, SceneResult, SceneResults};
use crate::control::{ControlError, Controller, MobilParams, StyledTraffic};
use crate::demonstrations::DemoError;
use crate::dynamics::{Action, ActionBox};
use crate::env::{AgentStep, Environment};
use crate::episode::{self, Background, EpisodeError, Limits, Observer, Step, TruthError};
use crate::math;
use crate::policy::{GaussianPolicy, PolicyController};
use crate::scenario::{Background as ScenarioBackground, ScenarioConfig, SumoCarries};
use crate::style_demos::{read_demos, BurnIn, DemoStep, LapRoutes, StyleDemo};
use crate::train::posterior::{self, Posterior};
use crate::train::rollout::{draw_codes, CodeDraw, Learner};
use crate::train::vae::{DriverVae, VaeDriver};
use crate::control::Style;

#[derive(Debug, thiserror::Error)]
pub enum StyleEvalError {
    #[error(transparent)]
    Data(#[from] DemoError),
    #[error(transparent)]
    Episode(#[from] EpisodeError),
    #[error("{file}: {message}")]
    File { file: PathBuf, message: String },
    #[error("{0}")]
    Model(String),
}

/// What made a styles dataset (`styles-summary.json`'s head: the oval, the
/// seed, the warm-up, the demonstrations' length).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct StyleProvenance {
    pub sumocfg: PathBuf,
    pub seed: u64,
    pub warmup_steps: usize,
    pub length: usize,
}

/// What `styles demos` wrote in `dir`: what made it and the training and
/// validation demonstrations.
pub struct StyleData {
    pub report: StyleProvenance,
    pub train: Vec<StyleDemo>,
    pub validation: Vec<StyleDemo>,
}

impl StyleData {
    pub fn open(dir: &Path) -> Result<StyleData, StyleEvalError> {
        let summary = dir.join("styles-summary.json");
        let text = std::fs::read_to_string(&summary).map_err(|e| StyleEvalError::File { file: summary.clone(), message: format!("{e} (`sumo-gail styles demos --out {}` writes it)", dir.display()) })?;
        let report: StyleProvenance = serde_json::from_str(&text).map_err(|e| StyleEvalError::File { file: summary.clone(), message: e.to_string() })?;
        Ok(StyleData { report, train: read_demos(&dir.join("styles-train"))?, validation: read_demos(&dir.join("styles-validation"))? })
    }
}

/// A model of the experiment, by what its file holds: a policy without a
/// code (GAIL), one with a code and its posterior beside it (InfoGAIL draws
/// the code uniformly, Burn-InfoGAIL from the posterior's reading of the
/// burn-in), or the VAE driver (its encoder's mean of the burn-in).
pub enum StyleModel {
    Gail(GaussianPolicy),
    InfoGail { policy: GaussianPolicy, posterior: Option<Posterior> },
    BurnInfoGail { policy: GaussianPolicy, posterior: Posterior },
    Vae(DriverVae),
}

impl StyleModel {
    pub fn load(path: &Path) -> Result<StyleModel, StyleEvalError> {
        let policy = match GaussianPolicy::load(path) {
            Ok(p) => p,
            Err(policy_error) => {
                return DriverVae::load(path).map(StyleModel::Vae).map_err(|vae_error| StyleEvalError::File { file: path.to_path_buf(), message: format!("neither a policy ({policy_error}) nor a VAE driver ({vae_error})") });
            }
        };
        if policy.latent_codes() == 0 {
            return Ok(StyleModel::Gail(policy));
        }
        let beside = posterior::file_beside(path);
        let posterior = if beside.is_file() { Some(Posterior::load(&beside, 1e-3).map_err(|e| StyleEvalError::File { file: beside.clone(), message: e.to_string() })?) } else { None };
        match (policy.meta().training.method.as_str(), posterior) {
            ("burn-info-gail", Some(posterior)) => Ok(StyleModel::BurnInfoGail { policy, posterior }),
            ("burn-info-gail", None) => Err(StyleEvalError::File { file: beside, message: "missing: a Burn-InfoGAIL policy reads its burn-in with the posterior its training wrote beside it".into() }),
            (_, posterior) => Ok(StyleModel::InfoGail { policy, posterior }),
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            StyleModel::Gail(_) => "GAIL",
            StyleModel::InfoGail { .. } => "InfoGAIL",
            StyleModel::BurnInfoGail { .. } => "Burn-InfoGAIL",
            StyleModel::Vae(_) => "VAE",
        }
    }

    fn driver(&self, stochastic: bool) -> Driver {
        match self {
            StyleModel::Gail(policy) | StyleModel::InfoGail { policy, .. } | StyleModel::BurnInfoGail { policy, .. } => Driver::Policy(PolicyController::new(policy, stochastic, self.kind().into())),
            StyleModel::Vae(vae) => Driver::Vae(VaeDriver::new(vae, stochastic)),
        }
    }

    /// Gives each taken-over car its code, from its burn-in where the model reads one.
    fn assign_codes(&self, driver: &mut Driver, ids: &[String], burn: &BurnIn, rng: &mut ChaCha8Rng) -> Result<(), StyleEvalError> {
        let mut policy_codes = |policy, posterior, draw| draw_codes(draw, Learner { policy, posterior }, ids, burn, rng).map_err(|e| StyleEvalError::Model(e.to_string()));
        match (self, driver) {
            (StyleModel::Gail(_), _) => {}
            (StyleModel::InfoGail { policy, .. }, Driver::Policy(c)) => policy_codes(policy, None, CodeDraw::Uniform(policy.latent_codes()))?.into_iter().for_each(|(id, code)| c.set_code(&id, code.z)),
            // at test time every car's code is its burn-in's
            (StyleModel::BurnInfoGail { policy, posterior }, Driver::Policy(c)) => policy_codes(policy, Some(posterior), CodeDraw::BurnIn { prior_share: 0.0 })?.into_iter().for_each(|(id, code)| c.set_code(&id, code.z)),
            (StyleModel::Vae(vae), Driver::Vae(d)) => {
                for id in ids {
                    let code = vae_code(vae, &burn.of(id));
                    d.set_code(id, code.into_iter().map(|v| v as f32).collect());
                }
            }
            _ => unreachable!("a model's driver is its own kind"),
        }
        Ok(())
    }

    /// The code a burn-in gives (the posterior's log-probabilities, the
    /// VAE's mean), for the style-recovery classifier; None without a code reader.
    pub fn code_of(&self, steps: &[DemoStep]) -> Option<Vec<f64>> {
        match self {
            StyleModel::Gail(_) | StyleModel::InfoGail { posterior: None, .. } => None,
            StyleModel::InfoGail { policy, posterior: Some(q) } | StyleModel::BurnInfoGail { policy, posterior: q } => Some(q.burn_in_log_probs(policy, steps)),
            StyleModel::Vae(vae) => Some(vae_code(vae, steps)),
        }
    }
}

/// The VAE encoder's mean for one demonstration's steps.
fn vae_code(vae: &DriverVae, steps: &[DemoStep]) -> Vec<f64> {
    let steps: Vec<(Vec<f32>, [f32; 2])> = steps.iter().map(|(obs, action)| (obs.to_vec(), ActionBox::default().to_unit(action))).collect();
    vae.net().code(&steps).into_iter().map(f64::from).collect()
}

/// A model's driver of the taken-over cars.
enum Driver {
    Policy(PolicyController),
    Vae(VaeDriver),
}

impl Driver {
    fn inner(&mut self) -> &mut dyn Controller {
        match self {
            Driver::Policy(c) => c,
            Driver::Vae(c) => c,
        }
    }
    fn inner_ref(&self) -> &dyn Controller {
        match self {
            Driver::Policy(c) => c,
            Driver::Vae(c) => c,
        }
    }
}

impl Controller for Driver {
    fn name(&self) -> &str {
        self.inner_ref().name()
    }
    fn reset(&mut self, seed: u64) {
        self.inner().reset(seed)
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        self.inner().act(agents)
    }
    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        self.inner_ref().raw_actions()
    }
}

/// How the takeovers run.
#[derive(Debug, Clone)]
pub struct StyleEvalConfig {
    /// Control steps after the takeover (0.1 s each).
    pub horizon: usize,
    /// Car takeovers to run per model (each validation demonstration's car
    /// once, then again, until there are this many).
    pub rollouts: usize,
    /// Cars taken over at once (from the same moment's demonstrations,
    /// spread over the track; the rest stay experts).
    pub per_episode: usize,
    pub stochastic: bool,
    pub bootstrap: usize,
}

impl StyleEvalConfig {
    pub fn validate(&self) -> Result<(), String> {
        if self.horizon == 0 || self.rollouts == 0 || self.per_episode == 0 {
            return Err(format!("the horizon ({} steps), the takeovers ({}) and the cars taken over at once ({}) must be 1 or more", self.horizon, self.rollouts, self.per_episode));
        }
        Ok(())
    }
}

/// One episode of takeovers: the validation demonstrations (indices) whose
/// cars are taken over at once, where they all end.
#[derive(Debug, Clone, PartialEq)]
pub struct TakeoverEpisode {
    pub index: usize,
    pub demos: Vec<usize>,
}

/// The episodes: the demonstrations grouped by their end, each group split
/// into episodes of at most `per_episode` cars (every k-th car by id, so an
/// episode's cars spread over the track), the whole list repeated until
/// `rollouts` takeovers; the last episode is cut to reach exactly that many.
pub fn plan(demos: &[StyleDemo], per_episode: usize, rollouts: usize) -> Vec<TakeoverEpisode> {
    let mut by_end: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, d) in demos.iter().enumerate() {
        by_end.entry((d.last_time * 10.0).round() as i64).or_default().push(i);
    }
    let mut pass: Vec<Vec<usize>> = Vec::new();
    for group in by_end.values_mut() {
        group.sort_by(|a, b| demos[*a].car.cmp(&demos[*b].car));
        let parts = group.len().div_ceil(per_episode.max(1));
        pass.extend((0..parts).map(|p| group.iter().copied().skip(p).step_by(parts).collect::<Vec<usize>>()));
    }
    let mut episodes = Vec::new();
    let mut taken = 0;
    while taken < rollouts && !pass.is_empty() {
        for demos in &pass {
            if taken >= rollouts {
                break;
            }
            let demos: Vec<usize> = demos.iter().copied().take(rollouts - taken).collect();
            taken += demos.len();
            episodes.push(TakeoverEpisode { index: episodes.len(), demos });
        }
    }
    episodes
}

/// Where every car of the oval's expert-only run was: (x, y, speed) by car
/// id and time (in 0.1 s).
#[derive(Default)]
pub struct Truth {
    at: HashMap<(String, i64), (f64, f64, f64)>,
}

fn tenths(time: f64) -> i64 {
    (time * 10.0).round() as i64
}

impl Observer for Truth {
    fn step(&mut self, env: &mut Environment, _step: &Step) -> Result<(), EpisodeError> {
        let t = tenths(env.time());
        for a in env.agents() {
            self.at.insert((a.id.clone(), t), (a.state.x, a.state.y, a.state.speed));
        }
        Ok(())
    }
}

/// The expert-only run of the oval from `seed` until `until` s.
pub fn expert_truth(env: &mut Environment, seed: u64, until: f64) -> Result<Truth, StyleEvalError> {
    let first = env.reset(seed).map_err(EpisodeError::from)?;
    let mut traffic = StyledTraffic::new(crate::control::ConstantVelocity, Vec::new(), MobilParams::default());
    traffic.reset(seed);
    let (mut laps, mut truth) = (LapRoutes::default(), Truth::default());
    let steps = ((until - first.time) / 0.1).round().max(0.0) as usize;
    let limits = Limits { steps: Some(steps), without_agents: false, stop: None };
    episode::drive(env, Background::Sumo, &mut traffic, first, &limits, &mut [&mut laps, &mut truth])?;
    Ok(truth)
}

/// The taken-over cars' errors against their experts' run, after every step.
struct TakeoverErrors<'a> {
    truth: &'a Truth,
    cars: HashSet<String>,
    errors: Vec<TruthError>,
}

impl Observer for TakeoverErrors<'_> {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        let t = tenths(env.time());
        for a in env.agents().iter().filter(|a| self.cars.contains(&a.id)) {
            let Some(&(x, y, speed)) = self.truth.at.get(&(a.id.clone(), t)) else { continue };
            self.errors.push(TruthError { vehicle: a.id.clone(), step: step.index, position: math::hypot(a.state.x - x, a.state.y - y), speed: (a.state.speed - speed).abs(), lane_offset: None });
        }
        Ok(())
    }
}

/// One model's takeovers: each episode drives the experts from `seed` to
/// where its demonstrations end (checking that the cars' burn-ins are those
/// demonstrations), gives the cars their codes and lets the model drive them
/// for the horizon. Episode k's action noise and codes come from (seed, k).
/// `stop` is asked before every episode (the results so far are kept).
#[allow(clippy::too_many_arguments)]
pub fn run_model(env: &mut Environment, data: &StyleData, truth: &Truth, episodes: &[TakeoverEpisode], model: &StyleModel, config: &StyleEvalConfig, progress: &mut dyn FnMut(usize), stop: &dyn Fn() -> bool) -> Result<SceneResults, StyleEvalError> {
    let seed = data.report.seed;
    let mut out = SceneResults::default();
    for episode in episodes.iter().take_while(|_| !stop()) {
        let demos: Vec<&StyleDemo> = episode.demos.iter().map(|&d| &data.validation[d]).collect();
        let ids: Vec<String> = demos.iter().map(|d| d.car.clone()).collect();
        let first = env.reset(seed).map_err(EpisodeError::from)?;
        let mut traffic = StyledTraffic::new(model.driver(config.stochastic), Vec::new(), MobilParams::default());
        traffic.reset(seed);
        tch::manual_seed(crate::seed::derive(seed, 0x57e1_0000 + episode.index as u64) as i64);
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, 0x57e2_0000 + episode.index as u64));
        let (mut laps, mut burn) = (LapRoutes::default(), BurnIn::new(ids.clone(), data.report.length));
        let steps = ((demos[0].last_time - first.time) / 0.1).round() as usize + 1;
        let burning = Limits { steps: Some(steps), without_agents: false, stop: None };
        let (_, last) = episode::drive(env, Background::Sumo, &mut traffic, first, &burning, &mut [&mut laps, &mut burn])?;
        for d in &demos {
            check_burn_in(d, &burn.of(&d.car))?;
        }
        model.assign_codes(traffic.learner_mut(), &ids, &burn, &mut rng)?;
        traffic.take_over(ids.iter().cloned());
        let cars: HashSet<String> = ids.iter().cloned().collect();
        let mut errors = TakeoverErrors { truth, cars: cars.clone(), errors: Vec::new() };
        let mut counter = EmergentCounter { only: Some(cars), ..EmergentCounter::default() };
        let limits = Limits { steps: Some(config.horizon), without_agents: false, stop: None };
        episode::drive(env, Background::Sumo, &mut traffic, last, &limits, &mut [&mut laps, &mut errors, &mut counter])?;
        let mut totals = EmergentTotals::default();
        totals.add(&counter);
        out.scenes.push(SceneResult { index: episode.index, errors: errors.errors, totals });
        progress(ids.len());
    }
    Ok(out)
}

/// The burn-in the episode recorded must be the validation demonstration
/// (the oval is deterministic for a seed): otherwise the demonstrations were
/// made by another oval, seed or build.
fn check_burn_in(demo: &StyleDemo, burn: &[DemoStep]) -> Result<(), StyleEvalError> {
    let same = burn.len() == demo.steps.len() && burn.iter().zip(&demo.steps).all(|((a, _), (b, _))| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-3 * (1.0 + y.abs())));
    if same {
        Ok(())
    } else {
        Err(StyleEvalError::Model(format!("validation demonstration '{}' is not what its car drove in this oval run (made from another oval, seed or build? make them again with `sumo-gail styles demos`)", demo.id)))
    }
}

/// A model's report over its takeovers (the evaluation's own report: RMSE
/// per horizon step with bootstrap intervals over episodes, the emergent
/// rates), counting takeovers as its rollouts.
pub fn report(name: &str, results: SceneResults, config: &StyleEvalConfig, seed: u64) -> ModelReport {
    let takeovers: usize = results.scenes.iter().map(|s| s.totals.vehicles).sum();
    let scenario = ScenarioConfig { prime: 0.0, horizon: config.horizon as f64 * 0.1, agents: config.per_episode, background: ScenarioBackground::Reactive, sumo_carries: SumoCarries::All };
    let eval = EvalConfig { scenario, scenes: results.scenes.len(), rollouts: 1, seed, bootstrap: config.bootstrap };
    let mut r = super::report(name, results, &eval);
    r.rollouts = takeovers;
    r
}

/// How well `model`'s code recovers the style: None for a model without one.
pub fn style_recovery(model: &StyleModel, data: &StyleData) -> Option<StyleRecovery> {
    let codes = |demos: &[StyleDemo]| demos.iter().map(|d| model.code_of(&d.steps).map(|c| (c, d.style))).collect::<Option<Vec<_>>>();
    Some(nearest_centroid(&codes(&data.train)?, &codes(&data.validation)?))
}

/// Accuracy and confusion (rows: the true style, columns: the predicted one,
/// in `Style::ALL`'s order).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StyleRecovery {
    pub accuracy: f64,
    pub confusion: [[usize; 4]; 4],
}

fn index(s: Style) -> usize {
    Style::ALL.iter().position(|t| *t == s).expect("every style is in ALL")
}

/// Fits each style's mean code on `train` and labels every `test` code with
/// the nearest mean (squared Euclidean distance; a style absent from
/// `train` is never predicted).
pub fn nearest_centroid(train: &[(Vec<f64>, Style)], test: &[(Vec<f64>, Style)]) -> StyleRecovery {
    let dim = train.first().map_or(0, |(c, _)| c.len());
    let mut sums = [(); 4].map(|_| (vec![0.0; dim], 0usize));
    for (code, style) in train {
        let (sum, n) = &mut sums[index(*style)];
        for (s, c) in sum.iter_mut().zip(code) {
            *s += c;
        }
        *n += 1;
    }
    let centres: Vec<Option<Vec<f64>>> = sums.iter().map(|(sum, n)| (*n > 0).then(|| sum.iter().map(|s| s / *n as f64).collect())).collect();
    let mut confusion = [[0usize; 4]; 4];
    for (code, style) in test {
        let distance = |c: &Vec<f64>| c.iter().zip(code).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        let predicted = centres.iter().enumerate().filter_map(|(k, c)| c.as_ref().map(|c| (k, distance(c)))).min_by(|a, b| a.1.total_cmp(&b.1)).map_or(0, |(k, _)| k);
        confusion[index(*style)][predicted] += 1;
    }
    let correct: usize = (0..4).map(|k| confusion[k][k]).sum();
    StyleRecovery { accuracy: correct as f64 / test.len().max(1) as f64, confusion }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo(car: &str, last_time: f64) -> StyleDemo {
        StyleDemo { id: format!("{car}#0"), car: car.into(), style: Style::of_id(car).unwrap(), last_time, steps: Vec::new() }
    }

    #[test]
    fn takeovers_are_planned_by_the_demonstrations_end_spread_over_the_cars_and_repeated_to_the_count() {
        // 5 cars ending at 65 s, 3 at 70 s
        let demos: Vec<StyleDemo> = ["passive.1", "passive.2", "speeder.1", "speeder.2", "tailgater.1"].iter().map(|c| demo(c, 64.9)).chain(["aggressive.1", "aggressive.2", "passive.3"].iter().map(|c| demo(c, 69.9))).collect();
        let episodes = plan(&demos, 2, 10);
        let cars: usize = episodes.iter().map(|e| e.demos.len()).sum();
        assert_eq!(cars, 10, "exactly the takeovers asked for");
        assert!(episodes.iter().all(|e| (1..=2).contains(&e.demos.len())));
        // every episode's cars end at the same moment
        assert!(episodes.iter().all(|e| e.demos.iter().all(|&d| demos[d].last_time == demos[e.demos[0]].last_time)));
        // the first pass takes every demonstration once, then it repeats
        let first_pass: std::collections::BTreeSet<usize> = episodes.iter().take(5).flat_map(|e| e.demos.iter().copied()).collect();
        assert_eq!(first_pass.len(), 8);
        assert_eq!(episodes[5].demos, episodes[0].demos);
        // every third car of the five (3 episodes), not neighbours in id order
        assert_eq!(episodes[0].demos, vec![0, 3]);
        assert_eq!(episodes.iter().map(|e| e.index).collect::<Vec<_>>(), (0..episodes.len()).collect::<Vec<_>>());
    }

    #[test]
    fn codes_near_their_styles_mean_are_recovered_and_the_confusion_counts_the_rest() {
        let train = vec![(vec![0.0, 0.0], Style::Aggressive), (vec![0.2, 0.0], Style::Aggressive), (vec![5.0, 5.0], Style::Passive), (vec![-5.0, 5.0], Style::Speeder)];
        let test = vec![(vec![0.1, 0.3], Style::Aggressive), (vec![4.0, 4.0], Style::Passive), (vec![-4.0, 6.0], Style::Speeder), (vec![4.5, 5.5], Style::Tailgater)];
        let r = nearest_centroid(&train, &test);
        assert_eq!(r.accuracy, 0.75);
        assert_eq!(r.confusion[0][0], 1);
        assert_eq!(r.confusion[3][1], 1, "a tailgater taken for the passive centre (no tailgater was trained on)");
    }
}
