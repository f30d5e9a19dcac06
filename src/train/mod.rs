//! Training: configs and behavioural cloning (the adversarial methods build on it).
use std::path::PathBuf;

use serde::Deserialize;

use crate::demonstrations::DemoError;
use crate::policy::{Architecture, PolicyError};

pub mod bc;
pub mod critic;
pub mod gail;
pub mod rollout;
pub mod trpo;

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("config '{file}': {message}")]
    Config { file: PathBuf, message: String },
    #[error(transparent)]
    Data(#[from] DemoError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    Torch(#[from] tch::TchError),
    #[error("{file}: {message}")]
    Io { file: PathBuf, message: String },
}

/// A training config (TOML). Every number is a default here, not a constant in code.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// "bc", or "gail" / "ps-gail" / "rail" (the adversarial trainer; RAIL is `[gail.rail] enabled`).
    pub method: String,
    #[serde(default = "default_seed")]
    pub seed: u64,
    pub data: DataConfig,
    #[serde(default)]
    pub policy: PolicyConfig,
    #[serde(default)]
    pub bc: BcConfig,
    /// For "gail", "ps-gail" and "rail".
    pub gail: Option<gail::GailConfig>,
    /// The file this config was read from (rollout workers read it too).
    #[serde(skip)]
    pub source: Option<PathBuf>,
}

fn default_seed() -> u64 {
    1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// A demonstration dataset (path without extension, as `ngsim_to_sumo demos` wrote it).
    pub demonstrations: PathBuf,
    /// Share of the vehicles held out for validation.
    #[serde(default = "default_holdout")]
    pub holdout: f64,
}

fn default_holdout() -> f64 {
    0.1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyConfig {
    /// "mlp" or "gru".
    #[serde(default = "default_architecture")]
    pub architecture: String,
    /// Feed-forward layers (for "gru": before the GRU; the paper's PS-GAIL GRU has none).
    pub hidden: Option<Vec<i64>>,
    #[serde(default = "default_gru_units")]
    pub gru_units: i64,
}

fn default_architecture() -> String {
    "mlp".into()
}
fn default_gru_units() -> i64 {
    64
}

impl Default for PolicyConfig {
    fn default() -> Self {
        PolicyConfig { architecture: default_architecture(), hidden: None, gru_units: default_gru_units() }
    }
}

impl PolicyConfig {
    pub fn architecture(&self) -> Result<Architecture, String> {
        match self.architecture.as_str() {
            "mlp" => Ok(match &self.hidden {
                Some(h) => Architecture::Mlp { hidden: h.clone() },
                None => Architecture::paper_mlp(),
            }),
            "gru" => Ok(Architecture::Gru { hidden: self.hidden.clone().unwrap_or_default(), units: self.gru_units }),
            other => Err(format!("unknown policy architecture '{other}' (mlp, gru)")),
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

impl TrainConfig {
    pub fn load(path: &std::path::Path) -> Result<TrainConfig, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::Config { file: path.into(), message: e.to_string() })?;
        let mut config: TrainConfig = toml::from_str(&text).map_err(|e| TrainError::Config { file: path.into(), message: e.to_string() })?;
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
            for p in [&mut g.scenes.expert_store, &mut g.scenes.network, &mut g.scenes.sumo_config].into_iter().flatten() {
                rebase(p);
            }
        }
        if matches!(config.method.as_str(), "gail" | "ps-gail" | "rail") && config.gail.is_none() {
            return Err(TrainError::Config { file: path.into(), message: format!("method '{}' needs a [gail] section", config.method) });
        }
        config.policy.architecture().map_err(|message| TrainError::Config { file: path.into(), message })?;
        if !(0.0..1.0).contains(&config.data.holdout) {
            return Err(TrainError::Config { file: path.into(), message: format!("data.holdout {} is not within [0, 1)", config.data.holdout) });
        }
        Ok(config)
    }
}
