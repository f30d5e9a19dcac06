//! A policy as a `Controller`: one shared policy drives every controlled
//! vehicle (parameter sharing); recurrent policies keep a hidden state per vehicle.
use std::borrow::Borrow;
use std::collections::HashMap;

use tch::Tensor;

use super::GaussianPolicy;
use crate::control::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::{FeatureLayout, FEATURE_COUNT};
use crate::scene::VehicleKey;

/// A Gaussian policy's actions in its unit box, one pair per row of `mean`
/// [N, 2]: sampled with standard deviation exp(`log_std`) (from libtorch's
/// generator), or the mean.
pub fn unit_actions(mean: &Tensor, log_std: &Tensor, stochastic: bool) -> Vec<[f32; 2]> {
    let units = if stochastic { mean + log_std.exp() * Tensor::randn_like(mean) } else { mean.shallow_clone() };
    Vec::<f32>::from(&units.flatten(0, -1)).chunks_exact(2).map(|u| [u[0], u[1]]).collect()
}

/// `P` is the policy, owned (`run`) or borrowed (a training rollout).
pub struct PolicyController<P: Borrow<GaussianPolicy> = GaussianPolicy> {
    policy: P,
    /// Sample from the Gaussian (true) or act with its mean.
    stochastic: bool,
    states: HashMap<VehicleKey, Tensor>,
    name: String,
    /// The last act's unit-box outputs (sampled, or the mean).
    units: Vec<[f32; 2]>,
    /// Each car's latent code, by vehicle id (a policy that reads one).
    codes: HashMap<String, i64>,
}

impl<P: Borrow<GaussianPolicy>> PolicyController<P> {
    pub fn new(policy: P, stochastic: bool, name: String) -> PolicyController<P> {
        PolicyController { policy, stochastic, states: HashMap::new(), name, units: Vec::new(), codes: HashMap::new() }
    }

    /// The latent code vehicle `id` drives with from now on (InfoGAIL's).
    pub fn set_code(&mut self, id: &str, code: i64) {
        self.codes.insert(id.to_string(), code);
    }

    /// The mean actions of the acting cars: with their latent codes when the policy reads one.
    fn means(&mut self, agents: &[&AgentStep], obs: &Tensor) -> Result<Tensor, ControlError> {
        if self.policy().latent_codes() > 0 {
            let codes: Vec<i64> = agents.iter().map(|a| self.codes.get(&a.id).copied().ok_or_else(|| ControlError::Failed(format!("vehicle '{}' has no latent code to drive with", a.id)))).collect::<Result<_, _>>()?;
            return Ok(tch::no_grad(|| self.policy().mean_with_codes(obs, &Tensor::of_slice(&codes))));
        }
        let (mean, next) = tch::no_grad(|| {
            let state = if self.policy().is_recurrent() {
                let rows: Vec<Tensor> = agents
                    .iter()
                    .map(|a| self.states.get(&a.key).map(|s| s.shallow_clone()).unwrap_or_else(|| self.policy().zero_state(1)))
                    .collect();
                Some(Tensor::cat(&rows, 1))
            } else {
                None
            };
            self.policy().step(obs, state.as_ref())
        });
        if let Some(next) = next {
            // Keep only the current vehicles' states (one taken back after a junction starts afresh).
            self.states = agents.iter().enumerate().map(|(i, a)| (a.key, next.narrow(1, i as i64, 1).copy())).collect();
        }
        Ok(mean)
    }

    pub fn policy(&self) -> &GaussianPolicy {
        self.policy.borrow()
    }
}

impl<P: Borrow<GaussianPolicy>> Controller for PolicyController<P> {
    fn name(&self) -> &str {
        &self.name
    }

    fn feature_layout(&self) -> FeatureLayout {
        self.policy().feature_layout()
    }

    fn reset(&mut self, seed: u64) {
        self.states.clear();
        self.codes.clear();
        tch::manual_seed(seed as i64);
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        self.units.clear();
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let features: Vec<f32> = agents.iter().flat_map(|a| a.observation.features.map(|f| f as f32)).collect();
        let obs = Tensor::of_slice(&features).view([agents.len() as i64, FEATURE_COUNT as i64]);
        let mean = self.means(agents, &obs)?;
        self.units = unit_actions(&mean, self.policy().log_std(), self.stochastic);
        Ok(self.units.iter().map(|u| self.policy().from_unit([u[0] as f64, u[1] as f64])).collect())
    }

    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        Some(&self.units)
    }
}
