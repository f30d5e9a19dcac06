//! Gaussian driving policies (tch): an MLP or a GRU network gives the mean of
//! a diagonal Gaussian over the two actions, with a learned log standard
//! deviation. Observations are z-scored from the expert data (clipped at 10
//! sigma) and actions live in [-1, 1], scaled to the action box; both
//! transforms are carried inside the policy, so a policy file is all a user
//! needs.

use serde::{Deserialize, Serialize};
use tch::nn::{self, RNN};
use tch::{Device, Kind, Tensor};

use crate::dynamics::{Action, ActionBox};
use crate::features::{FEATURE_COUNT, FEATURE_LAYOUT_VERSION, FEATURE_NAMES};
use crate::math;

pub mod baseline;
mod controller;
mod inference;
pub mod net;
pub mod styles_net;
pub mod mixture;
mod file;
mod spec;
mod torchscript;
pub use file::weights_checksum;
pub use torchscript::TorchScriptController;
pub use controller::{action_noise, unit_actions, PolicyController};
pub use inference::{sample_units, PolicyNet};

/// Equal-length sequences of (observation, action) steps as tensors:
/// observations [N, T, 66] and actions [N, T, 2] in `action_box`'s [-1, 1]
/// units (what the posterior and the VAE read a demonstration as).
pub fn step_tensors(sequences: &[&[([f32; FEATURE_COUNT], Action)]], action_box: &ActionBox) -> (Tensor, Tensor) {
    let (n, t) = (sequences.len() as i64, sequences.first().map_or(0, |s| s.len()) as i64);
    assert!(sequences.iter().all(|s| s.len() as i64 == t), "sequences of one length");
    let obs: Vec<f32> = sequences.iter().flat_map(|s| s.iter().flat_map(|(o, _)| o.iter().copied())).collect();
    let units: Vec<f32> = sequences.iter().flat_map(|s| s.iter().flat_map(|(_, a)| action_box.to_unit(a))).collect();
    (Tensor::of_slice(&obs).view([n, t, FEATURE_COUNT as i64]), Tensor::of_slice(&units).view([n, t, 2]))
}
pub use spec::{load_controller, spec_file, ControllerOptions, SpecError, BUILTIN};

pub const ACTIONS: i64 = 2;
/// z-scored observations are clipped to this many standard deviations.
pub const NORMALIZATION_CLIP: f32 = 10.0;

#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("policy file '{file}': {message}")]
    File { file: std::path::PathBuf, message: String },
    #[error(transparent)]
    Torch(#[from] tch::TchError),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Architecture {
    /// Feed-forward layers (ELU) to the Gaussian mean.
    Mlp { hidden: Vec<i64> },
    /// Feed-forward layers (ELU, possibly none), then a GRU, to the Gaussian mean.
    Gru { hidden: Vec<i64>, units: i64 },
}

impl std::fmt::Display for Architecture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let layers = |h: &[i64]| h.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("-");
        match self {
            Architecture::Mlp { hidden } => write!(f, "an MLP ({} units)", layers(hidden)),
            Architecture::Gru { hidden, units } if hidden.is_empty() => write!(f, "a GRU of {units} units"),
            Architecture::Gru { hidden, units } => write!(f, "a GRU of {units} units after an MLP ({} units)", layers(hidden)),
        }
    }
}

impl Architecture {
    /// The paper's MLP: five layers from 256 down to 32, ELU.
    pub fn paper_mlp() -> Architecture {
        Architecture::Mlp { hidden: vec![256, 128, 64, 64, 32] }
    }
    /// PS-GAIL's recurrent policy: a GRU of 64 units.
    pub fn paper_gru() -> Architecture {
        Architecture::Gru { hidden: Vec::new(), units: 64 }
    }
    pub fn is_recurrent(&self) -> bool {
        matches!(self, Architecture::Gru { .. })
    }
}

/// Per-feature mean and standard deviation of the expert observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl Normalization {
    pub fn identity() -> Normalization {
        Normalization { mean: vec![0.0; FEATURE_COUNT], std: vec![1.0; FEATURE_COUNT] }
    }

    /// From observation rows; standard deviations are floored so constant
    /// features (a fleet of one car length) do not blow up.
    pub fn fit<'a>(rows: impl Iterator<Item = &'a [f32; FEATURE_COUNT]>) -> Normalization {
        let (mut sum, mut sq, mut n) = (vec![0.0f64; FEATURE_COUNT], vec![0.0f64; FEATURE_COUNT], 0usize);
        for r in rows {
            for k in 0..FEATURE_COUNT {
                sum[k] += r[k] as f64;
                sq[k] += (r[k] as f64).powi(2);
            }
            n += 1;
        }
        let n = n.max(1) as f64;
        let mean: Vec<f32> = sum.iter().map(|s| (s / n) as f32).collect();
        let std = sq.iter().zip(&mean).map(|(q, m)| ((q / n - (*m as f64).powi(2)).max(0.0).sqrt().max(1e-3)) as f32).collect();
        Normalization { mean, std }
    }
}

/// Where a policy came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainingInfo {
    pub method: String,
    pub data: String,
    pub iterations: usize,
    pub seed: u64,
    /// Free-form metrics at the end of training (held-out NLL, ...).
    #[serde(default)]
    pub metrics: std::collections::BTreeMap<String, f64>,
}

/// Everything a policy file says about itself besides the weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyMeta {
    pub format: String,
    pub feature_layout_version: u32,
    pub feature_names: Vec<String>,
    pub architecture: Architecture,
    pub normalization: Normalization,
    pub action_box: ActionBox,
    pub training: TrainingInfo,
    /// InfoGAIL's latent codes: the policy reads a one-hot code of this many
    /// beside the observation (0: none, the other methods' policies).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub latent_codes: i64,
}

fn is_zero(n: &i64) -> bool {
    *n == 0
}

/// Most latent codes a policy file may describe.
pub const MAX_CODES: i64 = 64;

/// Widest layer a policy file may describe.
const MAX_WIDTH: i64 = 4096;

impl PolicyMeta {
    /// What building and running the network relies on: layer widths, one
    /// normalisation value per feature, a proper action box.
    pub fn validate(&self) -> Result<(), String> {
        let (hidden, units) = match &self.architecture {
            Architecture::Mlp { hidden } => (hidden, None),
            Architecture::Gru { hidden, units } => (hidden, Some(*units)),
        };
        if let Some(w) = hidden.iter().copied().chain(units).find(|w| !(1..=MAX_WIDTH).contains(w)) {
            return Err(format!("a layer of {w} units (1 to {MAX_WIDTH})"));
        }
        if !(0..=MAX_CODES).contains(&self.latent_codes) {
            return Err(format!("{} latent codes (0 to {MAX_CODES})", self.latent_codes));
        }
        if self.latent_codes > 0 && (hidden.is_empty() || units.is_some()) {
            return Err("latent codes need a feed-forward policy (an MLP) to read them".into());
        }
        let n = &self.normalization;
        if n.mean.len() != FEATURE_COUNT || n.std.len() != FEATURE_COUNT {
            return Err(format!("normalisation for {} / {} features, not {FEATURE_COUNT}", n.mean.len(), n.std.len()));
        }
        if n.mean.iter().any(|m| !m.is_finite()) || n.std.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err("a normalisation mean that is not finite or a standard deviation that is not above 0".into());
        }
        let b = &self.action_box;
        for (name, (lo, hi)) in [("acceleration", b.accel), ("turn rate", b.turn_rate)] {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!("an action box of [{lo}, {hi}] for the {name}"));
            }
        }
        Ok(())
    }
}

/// A Gaussian policy. Not `Sync` (tch tensors are not): one per thread.
pub struct GaussianPolicy {
    vs: nn::VarStore,
    layers: Vec<nn::Linear>,
    gru: Option<nn::GRU>,
    head: nn::Linear,
    log_std: Tensor,
    mean: Tensor,
    std: Tensor,
    meta: PolicyMeta,
}

/// A linear layer's output in one fused call (libtorch's addmm), where tch's
/// `Linear::forward` makes a transpose, a product and a sum: a rollout's policy
/// forward at 100 cars was a fifth of its step.
fn affine(layer: &nn::Linear, x: &Tensor) -> Tensor {
    x.linear(&layer.ws, layer.bs.as_ref())
}

impl GaussianPolicy {
    /// A freshly initialised policy (weights seeded by `seed`).
    pub fn new(architecture: Architecture, normalization: Normalization, action_box: ActionBox, seed: u64) -> GaussianPolicy {
        tch::manual_seed(seed as i64);
        Self::build(Self::fresh_meta(architecture, normalization, action_box, 0))
    }

    /// A freshly initialised policy that also reads a one-hot latent code of
    /// `codes` values (InfoGAIL); its architecture must be an MLP.
    pub fn with_latent_codes(architecture: Architecture, normalization: Normalization, action_box: ActionBox, codes: i64, seed: u64) -> Result<GaussianPolicy, PolicyError> {
        let meta = Self::fresh_meta(architecture, normalization, action_box, codes);
        meta.validate().map_err(|message| PolicyError::File { file: "(new policy)".into(), message })?;
        tch::manual_seed(seed as i64);
        Ok(Self::build(meta))
    }

    /// `self` (an MLP without a code) made to read a one-hot code of `codes`
    /// values (InfoGAIL starting from a behavioural-cloning policy): every
    /// weight is its own, and the first layer's weights on the code are drawn
    /// by `seed` as a fresh layer's are (uniform within 1/sqrt(fan-in)), or
    /// zero with `code_scale` 0 (then it drives exactly as before, whatever
    /// the code). Drawn, each code starts out driving a little differently:
    /// from zero weights the posterior had nothing to tell apart and the
    /// policy no reason to start (docs/results.md, "Driving styles").
    pub fn reading_codes(&self, codes: i64, code_scale: f64, seed: u64) -> Result<GaussianPolicy, PolicyError> {
        let bad = |message: String| PolicyError::File { file: "(policy given a latent code)".into(), message };
        if self.meta.latent_codes > 0 {
            return Err(bad(format!("it reads a latent code of {} values already", self.meta.latent_codes)));
        }
        let mut meta = self.meta.clone();
        meta.latent_codes = codes;
        meta.validate().map_err(bad)?;
        let widened = Self::build(meta);
        tch::manual_seed(seed as i64);
        let own: std::collections::HashMap<String, Tensor> = self.vs.variables().into_iter().collect();
        tch::no_grad(|| {
            for (name, mut t) in widened.vs.variables() {
                let from = &own[&name];
                if from.size() == t.size() {
                    t.copy_(from);
                } else {
                    // fc0.weight: [h, 66] into [h, 66 + codes]
                    let bound = code_scale / (t.size()[1] as f64).sqrt();
                    let drawn = Tensor::rand(&t.size(), (Kind::Float, Device::Cpu)) * (2.0 * bound) - bound;
                    t.copy_(&drawn);
                    t.narrow(1, 0, from.size()[1]).copy_(from);
                }
            }
        });
        Ok(widened)
    }

    fn fresh_meta(architecture: Architecture, normalization: Normalization, action_box: ActionBox, latent_codes: i64) -> PolicyMeta {
        PolicyMeta {
            format: file::FORMAT.to_string(),
            feature_layout_version: FEATURE_LAYOUT_VERSION,
            feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            architecture,
            normalization,
            action_box,
            training: TrainingInfo::default(),
            latent_codes,
        }
    }

    /// How many latent codes it reads (0: none).
    pub fn latent_codes(&self) -> i64 {
        self.meta.latent_codes
    }

    fn build(meta: PolicyMeta) -> GaussianPolicy {
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let (hidden, units) = match &meta.architecture {
            Architecture::Mlp { hidden } => (hidden.clone(), None),
            Architecture::Gru { hidden, units } => (hidden.clone(), Some(*units)),
        };
        let mut layers = Vec::new();
        // the first layer reads the code beside the observation: its weights
        // on the one-hot are the code's learned embedding
        let mut width = FEATURE_COUNT as i64 + meta.latent_codes;
        for (i, &h) in hidden.iter().enumerate() {
            layers.push(nn::linear(&root / format!("fc{i}"), width, h, Default::default()));
            width = h;
        }
        let gru = units.map(|u| {
            let g = nn::gru(&root / "gru", width, u, nn::RNNConfig { batch_first: true, ..Default::default() });
            width = u;
            g
        });
        let head = nn::linear(&root / "mean", width, ACTIONS, nn::LinearConfig { ws_init: nn::Init::Uniform { lo: -0.01, up: 0.01 }, ..Default::default() });
        let log_std = root.var("log_std", &[ACTIONS], nn::Init::Const(-0.5));
        let mean = Tensor::of_slice(&meta.normalization.mean);
        let std = Tensor::of_slice(&meta.normalization.std);
        GaussianPolicy { vs, layers, gru, head, log_std, mean, std, meta }
    }

    /// The feature layout it was trained on (checked when the file was read).
    pub fn feature_layout(&self) -> crate::features::FeatureLayout {
        crate::features::FeatureLayout::from_version(self.meta.feature_layout_version).unwrap_or_default()
    }

    pub fn meta(&self) -> &PolicyMeta {
        &self.meta
    }

    pub fn set_training_info(&mut self, info: TrainingInfo) {
        self.meta.training = info;
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    pub fn is_recurrent(&self) -> bool {
        self.gru.is_some()
    }

    /// Learned log standard deviation of the actions (in [-1, 1] units).
    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// Observations as the network reads them: normalised, clipped.
    pub fn normalize(&self, obs: &Tensor) -> Tensor {
        ((obs - &self.mean) / &self.std).clamp(-NORMALIZATION_CLIP as f64, NORMALIZATION_CLIP as f64)
    }

    fn trunk(&self, obs: &Tensor) -> Tensor {
        self.layers.iter().fold(self.normalize(obs), |x, l| affine(l, &x).elu())
    }

    /// Mean actions of observations [N, 66] driven with latent codes [N]
    /// (int64, each below `latent_codes`).
    pub fn mean_with_codes(&self, obs: &Tensor, codes: &Tensor) -> Tensor {
        let input = Tensor::cat(&[self.normalize(obs), codes.one_hot(self.meta.latent_codes).to_kind(Kind::Float)], -1);
        let x = self.layers.iter().fold(input, |x, l| affine(l, &x).elu());
        affine(&self.head, &x)
    }

    /// Mean actions of a batch of observations [N, 66] (feed-forward policies)
    /// or of whole sequences [B, T, 66] from a zero state (recurrent ones).
    pub fn mean(&self, obs: &Tensor) -> Tensor {
        let x = self.trunk(obs);
        match &self.gru {
            None => affine(&self.head, &x),
            Some(g) => {
                let (out, _) = g.seq(&x);
                affine(&self.head, &out)
            }
        }
    }

    /// One step of a recurrent policy for N agents: observations [N, 66] and
    /// states [1, N, units] (None: zeros). Feed-forward policies ignore the state.
    pub fn step(&self, obs: &Tensor, state: Option<&Tensor>) -> (Tensor, Option<Tensor>) {
        let x = self.trunk(obs);
        match &self.gru {
            None => (affine(&self.head, &x), None),
            Some(g) => {
                let n = obs.size()[0];
                let s = state.map(|s| s.shallow_clone()).unwrap_or_else(|| g.zero_state(n).0);
                let next = g.step(&x, &nn::GRUState(s));
                let h = next.value();
                (affine(&self.head, &h), Some(next.0))
            }
        }
    }

    /// The initial recurrent state of `n` agents, [1, n, units] (an empty
    /// tensor for feed-forward policies).
    pub fn zero_state(&self, n: i64) -> Tensor {
        match &self.gru {
            Some(g) => g.zero_state(n).0,
            None => Tensor::zeros(&[1, n, 0], tch::kind::FLOAT_CPU),
        }
    }

    /// Log-density of actions (in [-1, 1] units) under N(mean, exp(log_std)^2),
    /// summed over the action dimensions.
    pub fn log_prob(&self, mean: &Tensor, actions: &Tensor) -> Tensor {
        let z = (actions - mean) / self.log_std.exp(); // a tensor
        let per_dim: Tensor = -0.5 * z.square() - &self.log_std - 0.5 * math::ln(2.0 * std::f64::consts::PI);
        per_dim.sum_dim_intlist(Some(&[-1i64][..]), false, Kind::Float)
    }

    /// Physical action -> policy units ([-1, 1] over the box).
    pub fn to_unit(&self, a: &Action) -> [f32; 2] {
        self.meta.action_box.to_unit(a)
    }

    /// Policy units -> physical action (clipped to the box).
    pub fn from_unit(&self, u: [f64; 2]) -> Action {
        self.meta.action_box.from_unit(u)
    }
}
