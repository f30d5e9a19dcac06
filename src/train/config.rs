//! Training configs (TOML), read once into typed values and validated there:
//! every choice is an enum, every number is checked against its range, and an
//! error names the key as the config spells it (`gail.batch = 0: ...`).
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::critic::CriticConfig;
use super::trpo::TrpoConfig;
use super::TrainError;
use crate::policy::Architecture;
use crate::scenario::{Background, SumoCarries};

/// The training method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Behavioural cloning.
    Bc,
    /// The static Gaussian baseline: one Gaussian over the expert actions.
    StaticGaussian,
    /// Gaussian mixture regression over BIC-selected features and the actions.
    MixtureRegression,
    /// The adversarial trainer: GAIL, PS-GAIL (with the agent curriculum) and
    /// RAIL (`[gail.rail] enabled`) share it.
    Gail,
    PsGail,
    Rail,
    /// InfoGAIL: a policy driven with a latent code drawn uniformly per
    /// rollout, and the mutual-information term of `[gail.latent]`.
    InfoGail,
    /// Burn-InfoGAIL: as InfoGAIL, but each car is first driven by its expert
    /// for a burn-in, and the posterior's reading of that burn-in draws its code.
    BurnInfoGail,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Bc => "bc",
            Method::StaticGaussian => "static-gaussian",
            Method::MixtureRegression => "mixture-regression",
            Method::Gail => "gail",
            Method::PsGail => "ps-gail",
            Method::Rail => "rail",
            Method::InfoGail => "info-gail",
            Method::BurnInfoGail => "burn-info-gail",
        }
    }

    /// Whether the policy reads a latent code (InfoGAIL, Burn-InfoGAIL).
    pub fn is_latent(self) -> bool {
        matches!(self, Method::InfoGail | Method::BurnInfoGail)
    }

    pub fn is_adversarial(self) -> bool {
        !matches!(self, Method::Bc | Method::StaticGaussian | Method::MixtureRegression)
    }
}

/// A training config. Every number is a default here, not a constant in code.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub method: Method,
    /// Any u64. TOML integers stop at 2^63 - 1: larger seeds are written as a
    /// string ("18446744073709551615").
    #[serde(default = "default_seed", deserialize_with = "seed_from_toml")]
    pub seed: u64,
    pub data: DataConfig,
    /// The policy to train. Optional with `--resume`, which continues the
    /// file's; without it a new policy is the paper's MLP.
    pub policy: Option<PolicyConfig>,
    #[serde(default)]
    pub bc: BcConfig,
    #[serde(default)]
    pub mixture: MixtureConfig,
    /// For the adversarial methods.
    pub gail: Option<GailConfig>,
    /// The file this config was read from (rollout workers read it too).
    #[serde(skip)]
    pub source: Option<PathBuf>,
    /// The `--set key=value` overrides applied on top of the file (workers apply them too).
    #[serde(skip)]
    pub overrides: Vec<String>,
}

fn default_seed() -> u64 {
    1
}

fn seed_from_toml<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seed {
        Integer(i64),
        Text(String),
    }
    let bad = |shown: String| serde::de::Error::custom(format!("seed = {shown}: must be a whole number from 0 to 18446744073709551615"));
    match Seed::deserialize(d)? {
        Seed::Integer(i) => u64::try_from(i).map_err(|_| bad(i.to_string())),
        Seed::Text(t) => t.trim().parse::<u64>().map_err(|_| bad(format!("\"{t}\""))),
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// A demonstration dataset (path without extension, as `ngsim_to_sumo demos` wrote it).
    pub demonstrations: PathBuf,
    /// Share of the vehicles held out for validation, in (0, 1).
    #[serde(default = "default_holdout")]
    pub holdout: f64,
}

fn default_holdout() -> f64 {
    0.1
}

/// The network family of a policy, as a config names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArchitectureKind {
    Mlp,
    Gru,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyConfig {
    #[serde(default = "default_architecture")]
    pub architecture: ArchitectureKind,
    /// Feed-forward layers (for "gru": before the GRU; the paper's PS-GAIL GRU has none).
    pub hidden: Option<Vec<i64>>,
    #[serde(default = "default_gru_units")]
    pub gru_units: i64,
}

fn default_architecture() -> ArchitectureKind {
    ArchitectureKind::Mlp
}
fn default_gru_units() -> i64 {
    64
}

impl PolicyConfig {
    pub fn architecture(&self) -> Architecture {
        match self.architecture {
            ArchitectureKind::Mlp => match &self.hidden {
                Some(h) => Architecture::Mlp { hidden: h.clone() },
                None => Architecture::paper_mlp(),
            },
            ArchitectureKind::Gru => Architecture::Gru { hidden: self.hidden.clone().unwrap_or_default(), units: self.gru_units },
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BcConfig {
    pub epochs: usize,
    /// Samples per minibatch (MLP) or sequences per minibatch (GRU).
    pub batch: usize,
    /// Sequence length for recurrent policies, steps.
    pub sequence: usize,
    pub learning_rate: f64,
}

impl Default for BcConfig {
    fn default() -> Self {
        BcConfig { epochs: 20, batch: 512, sequence: 50, learning_rate: 1e-3 }
    }
}

/// Gaussian mixture regression's settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MixtureConfig {
    pub components: usize,
    /// Features chosen at most (greedily, by BIC).
    pub max_features: usize,
    /// Training actions the mixture is fitted on (a seeded subsample: EM is quadratic in nothing but slow in many).
    pub samples: usize,
    /// EM iterations per fit.
    pub iterations: usize,
}

impl Default for MixtureConfig {
    fn default() -> Self {
        MixtureConfig { components: 4, max_features: 6, samples: 5000, iterations: 50 }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GailConfig {
    pub iterations: usize,
    /// Agent-steps per iteration.
    pub batch: usize,
    pub discount: f64,
    pub gae_lambda: f64,
    /// Control steps per episode (0.1 s each).
    pub horizon: usize,
    /// Curriculum: agents at the start, added every `curriculum_every` iterations, at most `max_agents`.
    pub agents: usize,
    pub curriculum_step: usize,
    pub curriculum_every: usize,
    pub max_agents: usize,
    pub scenes: SceneConfig,
    #[serde(default)]
    pub critic: CriticConfig,
    #[serde(default)]
    pub trpo: TrpoConfig,
    #[serde(default)]
    pub value: ValueConfig,
    #[serde(default)]
    pub rail: RailConfig,
    /// Normalised critic rewards are clipped to +-this.
    pub reward_clip: f64,
    /// Iterations between checkpoints (`policy-<iteration>.pt`); 0: none.
    pub checkpoint_every: usize,
    #[serde(default)]
    pub evaluation: TrainEvaluation,
    /// With rollout workers, the critic trains on a batch beside the policy
    /// step and the next rollouts (same numbers as one after the other).
    #[serde(default = "yes")]
    pub overlap_critic: bool,
    /// The latent code of InfoGAIL and Burn-InfoGAIL (defaults when absent).
    #[serde(default)]
    pub latent: LatentConfig,
}

/// InfoGAIL's latent code and its posterior Q(z | s, a).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LatentConfig {
    /// Values of the discrete code (the paper's 4).
    pub codes: i64,
    /// λ, the weight of the mutual-information term: a step's reward gains
    /// λ log Q(z | s, a) (from -λ log `codes` for a code Q cannot tell, to 0).
    pub mi_weight: f64,
    pub posterior_hidden: Vec<i64>,
    pub posterior_learning_rate: f64,
    /// Passes over each batch's steps per iteration.
    pub posterior_epochs: usize,
    pub posterior_batch: usize,
    /// Burn-InfoGAIL: the share of learner cars whose code is drawn from the
    /// uniform prior instead of from the posterior's reading of their
    /// burn-in; the posterior trains on those cars alone. Trained on codes it
    /// drew itself (share 0) it collapsed onto one code: the code then told
    /// it everything (the bound at log 4) and the policy nothing.
    pub prior_share: f64,
    /// Starting from a policy without a code (BC): the scale of the first
    /// layer's drawn weights on the code, in units of a fresh layer's
    /// (1/sqrt(fan-in)); 0 starts them at zero.
    pub code_init: f64,
}

impl Default for LatentConfig {
    fn default() -> Self {
        LatentConfig { codes: 4, mi_weight: 1.0, posterior_hidden: vec![128, 128], posterior_learning_rate: 1e-3, posterior_epochs: 2, posterior_batch: 256, prior_share: 0.5, code_init: 1.0 }
    }
}

fn yes() -> bool {
    true
}

/// The trainer's own yardstick: every `every` iterations (and at the first),
/// the policy's mean actions drive `scenes` fixed scenes with `agents` cars
/// each, and the mean distance to the log is logged (`eval_position_error`),
/// so that the curve is comparable across the agent curriculum. The scenes
/// are windows of `expert_store` (a held-out period) when given, else of the
/// training store.
#[derive(Debug, Clone, PartialEq, Deserialize)]
// a section given in part takes the rest from the defaults
#[serde(default, deny_unknown_fields)]
pub struct TrainEvaluation {
    /// 0: never.
    pub every: usize,
    pub scenes: usize,
    pub agents: usize,
    pub expert_store: Option<PathBuf>,
}

impl Default for TrainEvaluation {
    fn default() -> Self {
        TrainEvaluation { every: 10, scenes: 8, agents: 10, expert_store: None }
    }
}

impl TrainEvaluation {
    /// At the `k`-th adversarial iteration (from 1)?
    pub fn due(&self, k: usize) -> bool {
        self.every > 0 && self.scenes > 0 && (k == 1 || k % self.every == 0)
    }
}

/// Where episodes come from.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum SceneConfig {
    /// Windows of an expert-trajectory store, primed on the log.
    Ngsim {
        expert_store: PathBuf,
        /// The network alone, as a .sumocfg.
        network: PathBuf,
        #[serde(default = "default_background")]
        background: Background,
        /// With a replayed `background`: the share of episodes whose background
        /// is reactive instead (SUMO's drivers, reacting to the policy's cars),
        /// drawn per episode from its seed. The held-out evaluation stays replayed.
        #[serde(default)]
        reactive_share: f64,
        /// Seconds of log replay before control.
        #[serde(default = "default_prime")]
        prime: f64,
        /// What SUMO carries of a replayed background: "all", "window" or "nothing".
        #[serde(default)]
        sumo_carries: SumoCarries,
    },
    /// A SUMO scenario's own traffic.
    Sumo {
        sumo_config: PathBuf,
        /// Seconds SUMO runs alone first.
        #[serde(default)]
        warmup: f64,
    },
    /// The driving-styles oval (sumo_nets/oval): its experts drive by their
    /// styles for `warmup` steps, `agents` of them chosen at random by the
    /// episode's seed are driven by their experts for `burn_in` steps more
    /// (their burn-in demonstrations), then the policy takes them over.
    Oval {
        sumo_config: PathBuf,
        #[serde(default = "default_oval_warmup")]
        warmup: usize,
        #[serde(default = "default_burn_in")]
        burn_in: usize,
    },
}

fn default_oval_warmup() -> usize {
    300
}
fn default_burn_in() -> usize {
    50
}

fn default_background() -> Background {
    Background::Replay
}
fn default_prime() -> f64 {
    5.0
}

#[derive(Debug, Clone, Deserialize)]
// a section given in part takes the rest from the defaults
#[serde(default, deny_unknown_fields)]
pub struct ValueConfig {
    pub hidden: Vec<i64>,
    pub learning_rate: f64,
    /// Passes over the iteration's batch per refit.
    pub epochs: usize,
    /// Samples per Adam minibatch.
    #[serde(default = "default_value_batch")]
    pub batch: usize,
}

fn default_value_batch() -> usize {
    256
}

impl Default for ValueConfig {
    fn default() -> Self {
        ValueConfig { hidden: vec![64, 64], learning_rate: 1e-3, epochs: 10, batch: 256 }
    }
}

/// RAIL: penalties for collisions and off-road driving (R) and hard braking (R/2).
#[derive(Debug, Clone, Deserialize)]
// a section given in part takes the rest from the defaults
#[serde(default, deny_unknown_fields)]
pub struct RailConfig {
    pub enabled: bool,
    pub penalty: f64,
    /// Smoothed: ramps from 0 at -2 m/s^2 to R/2 at -3, and from 0 at 0.5 m from the road edge to R at -0.1 m.
    pub smooth: bool,
}

impl Default for RailConfig {
    fn default() -> Self {
        RailConfig { enabled: false, penalty: 2000.0, smooth: false }
    }
}

/// Widest layer a config may ask for (a typo like 1e9 units would exhaust memory).
const MAX_WIDTH: i64 = 4096;

/// Range checks, each naming its key.
struct Check(Vec<String>);

impl Check {
    fn at_least(&mut self, key: &str, value: usize, min: usize) {
        if value < min {
            self.0.push(format!("{key} = {value}: must be at least {min}"));
        }
    }
    fn positive(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value > 0.0) {
            self.0.push(format!("{key} = {value}: must be a finite number above 0"));
        }
    }
    fn within(&mut self, key: &str, value: f64, lo: f64, hi: f64, bounds: &str) {
        let inside = match bounds {
            "[]" => value >= lo && value <= hi,
            "[)" => value >= lo && value < hi,
            "(]" => value > lo && value <= hi,
            _ => value > lo && value < hi,
        };
        if !inside {
            let (open, close) = (bounds.chars().next().unwrap_or('('), bounds.chars().nth(1).unwrap_or(')'));
            self.0.push(format!("{key} = {value}: must be within {open}{lo}, {hi}{close}"));
        }
    }
    fn layers(&mut self, key: &str, widths: &[i64]) {
        if let Some(w) = widths.iter().find(|&&w| !(1..=MAX_WIDTH).contains(&w)) {
            self.0.push(format!("{key} = {widths:?}: every layer needs 1 to {MAX_WIDTH} units, not {w}"));
        }
    }
}

/// Sets one value of a config's TOML table from `dotted.key=value`: the value
/// is read as TOML (`100`, `0.5`, `true`, `[64, 64]`, `"replay"`), and a bare
/// word that is not TOML as a string (`background=reactive`). Tables on the
/// path are made as needed; a key the config does not know is still refused
/// when the table is read (every section denies unknown fields).
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment.split_once('=').ok_or_else(|| format!("--set {assignment}: expected key=value, e.g. gail.iterations=100"))?;
    let (key, value) = (key.trim(), value.trim());
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("--set {assignment}: '{key}' is not a dotted key like gail.critic.epochs"));
    }
    let value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").expect("the key just parsed"),
        Err(_) if !value.is_empty() && value.chars().all(|c| c.is_ascii_alphanumeric() || "-_./".contains(c)) => toml::Value::String(value.to_string()),
        Err(e) => return Err(format!("--set {assignment}: the value is not TOML: {}", e.message())),
    };
    let (last, path) = parts.split_last().expect("split yields one part at least");
    let mut at = table;
    for (i, part) in path.iter().enumerate() {
        let entry = at.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        at = entry.as_table_mut().ok_or_else(|| format!("--set {assignment}: '{}' is a value, not a section", parts[..=i].join(".")))?;
    }
    at.insert(last.to_string(), value);
    Ok(())
}

impl TrainConfig {
    pub fn load(path: &Path) -> Result<TrainConfig, TrainError> {
        TrainConfig::load_with(path, &[])
    }

    /// The config file with `--set` overrides (see `apply_override`) applied
    /// before it is read and validated, so an override is checked as the file is.
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<TrainConfig, TrainError> {
        let bad = |message: String| TrainError::Config { file: path.into(), message };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o).map_err(bad)?;
        }
        let mut config: TrainConfig = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| bad(e.to_string()))?;
        config.overrides = overrides.to_vec();
        // Data paths are relative to the config file.
        let dir = path.parent().map(|d| d.to_path_buf()).unwrap_or_default();
        let rebase = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        };
        rebase(&mut config.data.demonstrations);
        config.source = Some(path.canonicalize().unwrap_or_else(|_| path.to_path_buf()));
        if let Some(g) = config.gail.as_mut() {
            match &mut g.scenes {
                SceneConfig::Ngsim { expert_store, network, .. } => {
                    rebase(expert_store);
                    rebase(network);
                }
                SceneConfig::Sumo { sumo_config, .. } | SceneConfig::Oval { sumo_config, .. } => rebase(sumo_config),
            }
            if let Some(store) = g.evaluation.expert_store.as_mut() {
                rebase(store);
            }
        }
        config.validate().map_err(bad)?;
        Ok(config)
    }

    /// Every value within its range; the message lists each one that is not.
    pub fn validate(&self) -> Result<(), String> {
        let mut c = Check(Vec::new());
        c.within("data.holdout", self.data.holdout, 0.0, 1.0, "()");
        if let Some(p) = &self.policy {
            c.layers("policy.hidden", p.hidden.as_deref().unwrap_or_default());
            if p.architecture == ArchitectureKind::Gru {
                c.layers("policy.gru_units", &[p.gru_units]);
            }
        }
        if self.method == Method::Bc {
            let b = &self.bc;
            c.at_least("bc.epochs", b.epochs, 1);
            c.at_least("bc.batch", b.batch, 1);
            c.at_least("bc.sequence", b.sequence, 1);
            c.positive("bc.learning_rate", b.learning_rate);
        }
        if self.method == Method::MixtureRegression {
            let m = &self.mixture;
            c.at_least("mixture.components", m.components, 1);
            c.at_least("mixture.samples", m.samples, 10);
            c.at_least("mixture.iterations", m.iterations, 1);
        }
        match (&self.gail, self.method.is_adversarial()) {
            (Some(g), true) => {
                g.validate(&mut c);
                if self.method.is_latent() && !matches!(g.scenes, SceneConfig::Oval { .. }) {
                    c.0.push(format!("method \"{}\" trains on the driving-styles oval: gail.scenes.kind = \"oval\"", self.method.name()));
                }
                if self.method.is_latent() && self.policy.as_ref().is_some_and(|p| p.architecture != ArchitectureKind::Mlp) {
                    c.0.push(format!("method \"{}\" reads its latent code with an MLP policy: policy.architecture = \"mlp\"", self.method.name()));
                }
            }
            (None, true) => c.0.push(format!("method \"{}\" needs a [gail] section", self.method.name())),
            (Some(_), false) => c.0.push(format!("method \"{}\" does not use the [gail] section: remove it, or choose an adversarial method", self.method.name())),
            (None, false) => {}
        }
        if c.0.is_empty() {
            Ok(())
        } else {
            Err(c.0.join("; "))
        }
    }
}

impl GailConfig {
    fn validate(&self, c: &mut Check) {
        c.at_least("gail.iterations", self.iterations, 1);
        c.at_least("gail.batch", self.batch, 1);
        c.within("gail.discount", self.discount, 0.0, 1.0, "(]");
        c.within("gail.gae_lambda", self.gae_lambda, 0.0, 1.0, "[]");
        c.at_least("gail.horizon", self.horizon, 1);
        c.at_least("gail.agents", self.agents, 1);
        c.at_least("gail.curriculum_every", self.curriculum_every, 1);
        c.at_least("gail.max_agents", self.max_agents, self.agents);
        c.positive("gail.reward_clip", self.reward_clip);
        if self.evaluation.every > 0 {
            c.at_least("gail.evaluation.scenes", self.evaluation.scenes, 1);
            c.at_least("gail.evaluation.agents", self.evaluation.agents, 1);
        }
        match &self.scenes {
            SceneConfig::Ngsim { prime, reactive_share, .. } => {
                c.within("gail.scenes.prime", *prime, 0.0, 3600.0, "[]");
                c.within("gail.scenes.reactive_share", *reactive_share, 0.0, 1.0, "[]");
            }
            SceneConfig::Sumo { warmup, .. } => c.within("gail.scenes.warmup", *warmup, 0.0, 1e6, "[]"),
            SceneConfig::Oval { burn_in, .. } => c.at_least("gail.scenes.burn_in", *burn_in, 1),
        }
        let k = &self.critic;
        c.layers("gail.critic.hidden", &k.hidden);
        c.within("gail.critic.gradient_penalty", k.gradient_penalty, 0.0, 1e6, "[]");
        c.within("gail.critic.dropout", k.dropout, 0.0, 1.0, "[)");
        c.positive("gail.critic.learning_rate", k.learning_rate);
        c.at_least("gail.critic.epochs", k.epochs, 1);
        c.at_least("gail.critic.batch", k.batch, 1);
        c.at_least("gail.critic.replay_iterations", k.replay_iterations, 1);
        c.positive("gail.critic.clip_norm", k.clip_norm);
        let t = &self.trpo;
        c.positive("gail.trpo.max_kl", t.max_kl);
        c.at_least("gail.trpo.cg_iterations", t.cg_iterations, 1);
        c.within("gail.trpo.cg_damping", t.cg_damping, 0.0, 1e6, "[]");
        c.within("gail.trpo.backtrack_ratio", t.backtrack_ratio, 0.0, 1.0, "()");
        c.at_least("gail.trpo.max_backtracks", t.max_backtracks, 1);
        c.within("gail.trpo.fvp_subsample", t.fvp_subsample, 0.0, 1.0, "(]");
        let v = &self.value;
        c.layers("gail.value.hidden", &v.hidden);
        c.positive("gail.value.learning_rate", v.learning_rate);
        c.at_least("gail.value.epochs", v.epochs, 1);
        c.at_least("gail.value.batch", v.batch, 1);
        c.within("gail.rail.penalty", self.rail.penalty, 0.0, 1e9, "[]");
        let l = &self.latent;
        c.within("gail.latent.codes", l.codes as f64, 2.0, crate::policy::MAX_CODES as f64, "[]");
        c.within("gail.latent.mi_weight", l.mi_weight, 0.0, 1e6, "[]");
        c.layers("gail.latent.posterior_hidden", &l.posterior_hidden);
        c.positive("gail.latent.posterior_learning_rate", l.posterior_learning_rate);
        c.at_least("gail.latent.posterior_epochs", l.posterior_epochs, 1);
        c.at_least("gail.latent.posterior_batch", l.posterior_batch, 1);
        c.within("gail.latent.prior_share", l.prior_share, 0.0, 1.0, "(]");
        c.within("gail.latent.code_init", l.code_init, 0.0, 100.0, "[]");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BC: &str = "method = \"bc\"\n[data]\ndemonstrations = \"d\"\n[bc]\nepochs = 2\nbatch = 8\nsequence = 4\nlearning_rate = 0.001\n";

    fn load(text: &str) -> Result<TrainConfig, String> {
        let dir = std::env::temp_dir().join(format!("sg-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("c{}.toml", rand::random::<u64>()));
        std::fs::write(&path, text).unwrap();
        let r = TrainConfig::load(&path).map_err(|e| e.to_string());
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn a_valid_config_loads_into_typed_values() {
        let c = load(&format!("{BC}[policy]\narchitecture = \"gru\"\nhidden = []\ngru_units = 8\n")).unwrap();
        assert_eq!(c.method, Method::Bc);
        assert_eq!(c.policy.unwrap().architecture(), Architecture::Gru { hidden: vec![], units: 8 });
        assert!(c.data.demonstrations.ends_with("d") && c.data.demonstrations.is_absolute() || c.data.demonstrations.components().count() > 1);
    }

    #[test]
    fn out_of_range_values_are_named_by_their_key() {
        for (change, key) in [
            ("epochs = 2", "bc.epochs = 0"),
            ("batch = 8", "bc.batch = 0"),
            ("learning_rate = 0.001", "bc.learning_rate = -1"),
            ("learning_rate = 0.001", "bc.learning_rate = NaN"),
        ] {
            let value = key.split(" = ").nth(1).unwrap().replace("NaN", "nan");
            let text = BC.replace(change, &format!("{} = {value}", change.split(" = ").next().unwrap()));
            let err = load(&text).unwrap_err();
            assert!(err.contains(key), "{key}: {err}");
        }
        let err = load(&format!("{BC}[policy]\nhidden = [0]\n")).unwrap_err();
        assert!(err.contains("policy.hidden = [0]"), "{err}");
        let err = load(&BC.replace("demonstrations = \"d\"", "demonstrations = \"d\"\nholdout = 0")).unwrap_err();
        assert!(err.contains("data.holdout = 0"), "{err}");
    }

    #[test]
    fn the_latent_methods_train_on_the_oval_with_an_mlp() {
        let gail = "[gail]\niterations = 1\nbatch = 10\ndiscount = 0.9\ngae_lambda = 0.9\nhorizon = 5\nagents = 1\ncurriculum_step = 0\ncurriculum_every = 1\nmax_agents = 1\nreward_clip = 10.0\ncheckpoint_every = 0\n";
        let config = |method: &str, scenes: &str, extra: &str| load(&format!("method = \"{method}\"\n[data]\ndemonstrations = \"d\"\n{gail}{extra}[gail.scenes]\n{scenes}\n"));
        let oval = "kind = \"oval\"\nsumo_config = \"o.sumocfg\"";
        let c = config("burn-info-gail", oval, "").unwrap();
        assert!(c.method.is_latent());
        assert_eq!(c.gail.as_ref().unwrap().latent, LatentConfig::default());
        assert!(matches!(c.gail.unwrap().scenes, SceneConfig::Oval { warmup: 300, burn_in: 50, .. }));
        let err = config("info-gail", "kind = \"sumo\"\nsumo_config = \"s.sumocfg\"", "").unwrap_err();
        assert!(err.contains("gail.scenes.kind = \"oval\""), "{err}");
        let err = config("info-gail", oval, "[gail.latent]\ncodes = 1\nprior_share = 0\n").unwrap_err();
        assert!(err.contains("gail.latent.codes = 1") && err.contains("gail.latent.prior_share = 0"), "{err}");
        // GAIL may train on the oval too (the experiment's baseline)
        assert!(!config("gail", oval, "").unwrap().method.is_latent());
    }

    #[test]
    fn seeds_are_any_u64() {
        let with = |seed: &str| load(&BC.replace("method = \"bc\"", &format!("method = \"bc\"\nseed = {seed}")));
        assert_eq!(with("\"18446744073709551615\"").unwrap().seed, u64::MAX);
        assert_eq!(with("9223372036854775807").unwrap().seed, i64::MAX as u64);
        assert!(with("-1").unwrap_err().contains("seed = -1"));
        assert!(with("\"18446744073709551616\"").unwrap_err().contains("seed"));
    }

    #[test]
    fn choices_are_enums_and_unknown_ones_are_refused_with_the_choices() {
        let err = load(&BC.replace("\"bc\"", "\"bcc\"")).unwrap_err();
        assert!(err.contains("bcc") && err.contains("ps-gail"), "{err}");
        let err = load(&format!("{BC}[policy]\narchitecture = \"lstm\"\n")).unwrap_err();
        assert!(err.contains("lstm") && err.contains("gru"), "{err}");
        let err = load(&BC.replace("method = \"bc\"", "method = \"gail\"")).unwrap_err();
        assert!(err.contains("needs a [gail] section"), "{err}");
        // what SUMO carries of a replayed background: the training configs' choice, and a typo
        let psgail = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/psgail.toml");
        let scenes = |o: &[String]| TrainConfig::load_with(&psgail, o).map(|c| c.gail.unwrap().scenes).map_err(|e| e.to_string());
        assert!(matches!(scenes(&[]).unwrap(), SceneConfig::Ngsim { sumo_carries: SumoCarries::Nothing, .. }));
        assert!(matches!(scenes(&["gail.scenes.sumo_carries=all".into()]).unwrap(), SceneConfig::Ngsim { sumo_carries: SumoCarries::All, .. }));
        let err = scenes(&["gail.scenes.sumo_carries=windows".into()]).unwrap_err();
        assert!(err.contains("windows") && err.contains("nothing"), "{err}");
        // a share of reactive episodes: 0 unless asked for, a share, named when out of range
        assert!(matches!(scenes(&[]).unwrap(), SceneConfig::Ngsim { reactive_share, .. } if reactive_share == 0.0));
        assert!(matches!(scenes(&["gail.scenes.reactive_share=0.5".into()]).unwrap(), SceneConfig::Ngsim { reactive_share, .. } if reactive_share == 0.5));
        let err = scenes(&["gail.scenes.reactive_share=1.5".into()]).unwrap_err();
        assert!(err.contains("gail.scenes.reactive_share = 1.5"), "{err}");
    }

    #[test]
    fn overrides_set_values_and_are_checked_as_the_file_is() {
        let dir = std::env::temp_dir().join(format!("sg-config-set-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bc.toml");
        std::fs::write(&path, BC).unwrap();
        let with = |o: &[&str]| TrainConfig::load_with(&path, &o.iter().map(|s| s.to_string()).collect::<Vec<_>>()).map_err(|e| e.to_string());
        let c = with(&["bc.epochs=7", "seed = \"12\"", "policy.hidden=[16, 8]", "policy.architecture=gru"]).unwrap();
        assert_eq!((c.bc.epochs, c.seed), (7, 12));
        let p = c.policy.unwrap();
        assert_eq!((p.hidden.as_deref(), p.architecture), (Some(&[16, 8][..]), ArchitectureKind::Gru));
        assert_eq!(c.overrides.len(), 4);
        // a typo in the key, a value out of range, a value where a section is, no '='
        assert!(with(&["bc.epochz=7"]).unwrap_err().contains("epochz"));
        assert!(with(&["bc.epochs=0"]).unwrap_err().contains("bc.epochs"));
        assert!(with(&["bc.epochs.x=1"]).unwrap_err().contains("'bc.epochs' is a value"));
        assert!(with(&["bc.epochs"]).unwrap_err().contains("key=value"));
        assert!(with(&["bc.learning_rate=[1,"]).unwrap_err().contains("not TOML"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
