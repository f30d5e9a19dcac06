//! Controllers: what turns observations into actions. The environment hands
//! every controlled vehicle's observation to one controller per step (the
//! paper's parameter sharing: one policy drives them all).
use crate::dynamics::Action;
use crate::env::AgentStep;

mod idm;
pub use idm::{IdmController, IdmParams};

#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("unknown controller '{0}' (built in: idm; or the path of a policy file)")]
    Unknown(String),
    #[error("controller failed: {0}")]
    Failed(String),
}

/// Drives every controlled vehicle of a scene.
pub trait Controller {
    fn name(&self) -> &str;

    /// Called at the start of an episode.
    fn reset(&mut self, _seed: u64) {}

    /// One action per agent, in the order given. `agents` are the vehicles that
    /// act next: the entries of the last step result that are not done.
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError>;
}

/// A built-in controller by name.
pub fn builtin(name: &str) -> Result<Box<dyn Controller>, ControlError> {
    match name {
        "idm" => Ok(Box::new(IdmController::new(IdmParams::default()))),
        other => Err(ControlError::Unknown(other.to_string())),
    }
}
