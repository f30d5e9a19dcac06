//! Training: configs, behavioural cloning, and the adversarial methods built on it.
use std::path::{Path, PathBuf};

use crate::demonstrations::DemoError;
use crate::policy::{GaussianPolicy, Normalization, PolicyError};

pub mod baseline;
pub mod bc;
pub mod config;
pub mod critic;
pub mod curves;
pub mod gail;
pub mod posterior;
pub mod rollout;
pub mod trpo;
pub mod vae;
pub mod value;

pub use config::{ArchitectureKind, BcConfig, DataConfig, GailConfig, LatentConfig, Method, MixtureConfig, PolicyConfig, RailConfig, SceneConfig, TrainConfig, TrainEvaluation, ValueConfig};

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

/// The policy file `--resume` names, if the config can continue it: its
/// architecture must be the config's `[policy]` when the config has one.
pub fn resumable(config: &TrainConfig, path: &Path) -> Result<GaussianPolicy, TrainError> {
    let p = GaussianPolicy::load(path)?;
    // training observes (and its demonstrations hold) the current layout only
    if p.feature_layout().version() != crate::features::FEATURE_LAYOUT_VERSION {
        return Err(TrainError::Config {
            file: path.to_path_buf(),
            message: format!(
                "was trained on feature layout {}; training observes layout {} (the reference's features): start from a new policy (BC) instead of resuming this one",
                p.feature_layout().version(),
                crate::features::FEATURE_LAYOUT_VERSION
            ),
        });
    }
    if let Some(w) = config.policy.as_ref().map(PolicyConfig::architecture).filter(|w| *w != p.meta().architecture) {
        return Err(TrainError::Config {
            file: config.source.clone().unwrap_or_default(),
            message: format!(
                "--resume '{}' is {}, but [policy] asks for {w}: remove [policy] to continue the file's, or train a new policy without --resume",
                path.display(),
                p.meta().architecture
            ),
        });
    }
    Ok(p)
}

/// The policy a run starts from, and the iterations (or epochs) it already
/// has: the `--resume` file's, whose architecture must be the config's
/// `[policy]` when the config has one; or a new one (the config's, or the
/// paper's MLP), normalised by `normalization`.
pub(crate) fn initial_policy(config: &TrainConfig, resume: Option<&Path>, normalization: impl FnOnce() -> Normalization) -> Result<(GaussianPolicy, usize), TrainError> {
    let wanted = config.policy.as_ref().map(PolicyConfig::architecture);
    match resume {
        Some(path) => {
            let p = resumable(config, path)?;
            let done = p.meta().training.iterations;
            if config.method.is_latent() && p.latent_codes() == 0 {
                // a behavioural-cloning start: the code's weights are drawn (`LatentConfig::code_init`)
                let latent = config.gail.as_ref().map_or_else(LatentConfig::default, |g| g.latent.clone());
                return Ok((p.reading_codes(latent.codes, latent.code_init, config.seed)?, done));
            }
            Ok((p, done))
        }
        None => {
            let architecture = wanted.unwrap_or_else(crate::policy::Architecture::paper_mlp);
            let action_box = crate::dynamics::ActionBox::default();
            if config.method.is_latent() {
                let codes = config.gail.as_ref().map_or(LatentConfig::default().codes, |g| g.latent.codes);
                return Ok((GaussianPolicy::with_latent_codes(architecture, normalization(), action_box, codes, config.seed)?, 0));
            }
            Ok((GaussianPolicy::new(architecture, normalization(), action_box, config.seed), 0))
        }
    }
}

/// A random order of `0..n` as an index tensor, from a seeded generator of the
/// caller's (not libtorch's global one, which the critic's thread may be using).
pub(crate) fn permutation(n: i64, rng: &mut impl rand::Rng) -> tch::Tensor {
    use rand::seq::SliceRandom;
    let mut order: Vec<i64> = (0..n).collect();
    order.shuffle(rng);
    tch::Tensor::of_slice(&order)
}
