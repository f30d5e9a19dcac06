//! An envelope: another controller whose every action a guard may bound
//! (`safe:SPEC`, `lateral:SPEC`). The inner controller sees, and is reset,
//! exactly as it would alone.
use super::{ControlError, Controller, EnvelopeUse};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::FeatureLayout;

/// What an envelope bounds, one agent's action at a time.
pub trait Guard {
    /// The spec's prefix without its colon ("safe", "lateral").
    const PREFIX: &'static str;
    /// Bounds `action`, the inner's for `agent`, whose features are in `layout`.
    fn guard(&self, action: &mut Action, agent: &AgentStep, layout: FeatureLayout);
}

pub struct Envelope<G: Guard> {
    inner: Box<dyn Controller>,
    name: String,
    guard: G,
    used: EnvelopeUse,
}

impl<G: Guard> Envelope<G> {
    pub fn new(inner: Box<dyn Controller>, guard: G) -> Envelope<G> {
        let name = format!("{}:{}", G::PREFIX, inner.name());
        Envelope { inner, name, guard, used: EnvelopeUse::new(G::PREFIX) }
    }
}

impl<G: Guard> Controller for Envelope<G> {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }
    fn wants_context(&self) -> bool {
        self.inner.wants_context()
    }
    fn feature_layout(&self) -> FeatureLayout {
        self.inner.feature_layout()
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let mut actions = self.inner.act(agents)?;
        let layout = self.inner.feature_layout();
        for (action, agent) in actions.iter_mut().zip(agents) {
            let inner = *action;
            self.guard.guard(action, agent, layout);
            self.used.note(inner, *action);
        }
        Ok(actions)
    }
    fn envelopes(&self) -> Vec<EnvelopeUse> {
        std::iter::once(self.used.clone()).chain(self.inner.envelopes()).collect()
    }
    // no raw_actions: the inner's raw samples are not what acted (no training through it)
}
