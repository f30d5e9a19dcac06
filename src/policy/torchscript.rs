//! Policies trained elsewhere (PyTorch), loaded as TorchScript.
//!
//! Contract: a TorchScript module (saved with `torch.jit.save`, libtorch 1.13
//! format) with
//! * `forward(obs: Tensor) -> Tensor`: `obs` is float32 [N, 66], the raw
//!   features in `FEATURE_NAMES` order (any normalisation happens inside the
//!   module); the result is float32 [N, 2], the action (acceleration m/s^2,
//!   turn rate rad/s), which sumo-gail clips to the action box;
//! * `feature_layout_version() -> int`: 2 for the reference's features
//!   (this build's `FEATURE_LAYOUT_VERSION`), 1 for this project's first
//!   layout; the environment computes the layout the module declares.
//! Stateless: a recurrent policy would carry its state across calls itself.
//! Unlike sumo-gail's own policy files (`inference`), a module runs inside
//! libtorch, whose kernels are chosen per processor: its runs reproduce on
//! one machine, not necessarily across machines.
use std::path::Path;

use tch::{CModule, IValue, Tensor};

use super::PolicyError;
use crate::control::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::{FeatureLayout, FEATURE_COUNT};

pub struct TorchScriptController {
    module: CModule,
    name: String,
    layout: FeatureLayout,
}

impl TorchScriptController {
    pub fn load(path: &Path) -> Result<TorchScriptController, PolicyError> {
        let bad = |message: String| PolicyError::File { file: path.into(), message };
        let module = CModule::load(path).map_err(|e| bad(format!("not a TorchScript module ({e})")))?;
        let layout = match module.method_is::<IValue>("feature_layout_version", &[]) {
            Ok(IValue::Int(v)) => u32::try_from(v)
                .ok()
                .and_then(FeatureLayout::from_version)
                .ok_or_else(|| bad(format!("made for feature layout {v}, this build observes layouts 1 and 2 (2: the reference's)")))?,
            _ => return Err(bad("a TorchScript policy must define feature_layout_version() -> int (see src/policy/torchscript.rs)".into())),
        };
        Ok(TorchScriptController { module, name: path.display().to_string(), layout })
    }

    /// Actions for a batch of observations [N, 66].
    pub fn actions(&self, obs: &Tensor) -> Result<Vec<Action>, ControlError> {
        let out = tch::no_grad(|| self.module.forward_ts(&[obs])).map_err(|e| ControlError::Failed(format!("{}: {e}", self.name)))?;
        let n = obs.size()[0];
        if out.size() != [n, 2] {
            return Err(ControlError::Failed(format!("{}: forward returned shape {:?}, the contract is [{n}, 2]", self.name, out.size())));
        }
        let values = Vec::<f32>::from(&out.to_kind(tch::Kind::Float).flatten(0, -1));
        Ok(values.chunks_exact(2).map(|a| Action { accel: a[0] as f64, turn_rate: a[1] as f64 }).collect())
    }
}

impl Controller for TorchScriptController {
    fn name(&self) -> &str {
        &self.name
    }

    fn feature_layout(&self) -> FeatureLayout {
        self.layout
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let features: Vec<f32> = agents.iter().flat_map(|a| a.observation.features.map(|f| f as f32)).collect();
        self.actions(&Tensor::of_slice(&features).view([agents.len() as i64, FEATURE_COUNT as i64]))
    }
}
