//! A policy as a `Controller`: one shared policy drives every controlled
//! vehicle (parameter sharing); recurrent policies keep a hidden state per
//! vehicle. It drives through the plain-Rust network (`PolicyNet`), so a run
//! gives the same bits on every machine; sampled actions come from a ChaCha
//! generator seeded by the episode.
use std::borrow::Borrow;
use std::collections::HashMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::Tensor;

use super::inference::{sample_units, PolicyNet};
use super::GaussianPolicy;
use crate::control::{ControlError, Controller};
use crate::dynamics::{Action, ActionBox};
use crate::env::AgentStep;
use crate::features::{FeatureLayout, FEATURE_COUNT};
use crate::scene::VehicleKey;

/// A Gaussian policy's actions in its unit box, one pair per row of `mean`
/// [N, 2]: sampled with standard deviation exp(`log_std`) (from libtorch's
/// generator), or the mean. For libtorch models (the VAE driver).
pub fn unit_actions(mean: &Tensor, log_std: &Tensor, stochastic: bool) -> Vec<[f32; 2]> {
    let units = if stochastic { mean + log_std.exp() * Tensor::randn_like(mean) } else { mean.shallow_clone() }; // a tensor
    Vec::<f32>::from(&units.flatten(0, -1)).chunks_exact(2).map(|u| [u[0], u[1]]).collect()
}

/// The generator of a learned driver's sampled actions in the episode of
/// `seed`: a stream of its own (an episode's window and cars are drawn from
/// `seed` itself).
pub fn action_noise(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, 0xac7_1015e))
}

pub struct PolicyController {
    net: PolicyNet,
    layout: FeatureLayout,
    action_box: ActionBox,
    /// Sample from the Gaussian (a generator) or act with its mean (None).
    rng: Option<ChaCha8Rng>,
    states: HashMap<VehicleKey, Vec<f32>>,
    name: String,
    /// The last act's unit-box outputs (sampled, or the mean).
    units: Vec<[f32; 2]>,
    /// Each car's latent code, by vehicle id (a policy that reads one).
    codes: HashMap<String, i64>,
}

impl PolicyController {
    /// The policy's network is copied out of it: the policy may be dropped or trained on.
    pub fn new(policy: impl Borrow<GaussianPolicy>, stochastic: bool, name: String) -> PolicyController {
        let policy = policy.borrow();
        PolicyController {
            net: PolicyNet::of(policy),
            layout: policy.feature_layout(),
            action_box: policy.meta().action_box,
            rng: stochastic.then(|| ChaCha8Rng::seed_from_u64(0)),
            states: HashMap::new(),
            name,
            units: Vec::new(),
            codes: HashMap::new(),
        }
    }

    /// The latent code vehicle `id` drives with from now on (InfoGAIL's).
    pub fn set_code(&mut self, id: &str, code: i64) {
        self.codes.insert(id.to_string(), code);
    }

    /// The mean actions of the acting cars: with their latent codes when the
    /// policy reads one, each recurrent state advanced.
    fn means(&mut self, agents: &[&AgentStep]) -> Result<Vec<[f32; 2]>, ControlError> {
        let observations: Vec<[f32; FEATURE_COUNT]> = agents.iter().map(|a| a.observation.features.map(|f| f as f32)).collect();
        let mut codes = Vec::new();
        if self.net.latent_codes() > 0 {
            for a in agents {
                let code = self.codes.get(&a.id).copied().ok_or_else(|| ControlError::Failed(format!("vehicle '{}' has no latent code to drive with", a.id)))?;
                codes.push(usize::try_from(code).ok().filter(|c| *c < self.net.latent_codes()).ok_or_else(|| ControlError::Failed(format!("vehicle '{}': latent code {code} of {}", a.id, self.net.latent_codes())))?);
            }
        }
        let units = self.net.state_units();
        // a feed-forward policy has no state to look up per car and step
        let mut states: Vec<f32> = if units == 0 { Vec::new() } else { agents.iter().flat_map(|a| self.states.get(&a.key).cloned().unwrap_or_else(|| vec![0.0; units])).collect() };
        let means = self.net.means(&observations, &codes, &mut states);
        if units > 0 {
            // Keep only the current vehicles' states (one taken back after a junction starts afresh).
            self.states = agents.iter().zip(states.chunks_exact(units)).map(|(a, s)| (a.key, s.to_vec())).collect();
        }
        Ok(means)
    }
}

impl Controller for PolicyController {
    fn name(&self) -> &str {
        &self.name
    }

    fn feature_layout(&self) -> FeatureLayout {
        self.layout
    }

    fn reset(&mut self, seed: u64) {
        self.states.clear();
        self.codes.clear();
        if let Some(rng) = &mut self.rng {
            *rng = action_noise(seed);
        }
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        self.units.clear();
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let means = self.means(agents)?;
        self.units = sample_units(&means, self.net.log_std(), self.rng.as_mut());
        Ok(self.units.iter().map(|u| self.action_box.from_unit([u[0] as f64, u[1] as f64])).collect())
    }

    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        Some(&self.units)
    }
}
