//! A safe-speed envelope around another controller: its acceleration is
//! capped where keeping it would leave the car unable to stop behind its
//! leader if the leader braked hard (Krauss's safe speed, the rule SUMO's own
//! drivers follow). Elsewhere the inner controller's action passes unchanged,
//! so a learned driver keeps its own speeds, gaps and lane changes and only
//! its rear-end collisions are taken away; cut-ins and side-swipes are not.
use super::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::index::SPEED;

/// The envelope's assumptions: how hard both cars can brake and how long the
/// driver takes to react.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafeSpeedParams {
    /// m/s², positive.
    pub decel: f64,
    /// s.
    pub reaction: f64,
}

impl Default for SafeSpeedParams {
    /// SUMO's passenger-car deceleration; a reaction time below Krauss's 1 s,
    /// so that the envelope binds only at gaps tighter than drivers keep.
    fn default() -> Self {
        SafeSpeedParams { decel: 4.5, reaction: 0.5 }
    }
}

/// The policy step, s: the cap is the acceleration that reaches the safe
/// speed in one step.
const STEP: f64 = 0.1;

/// The highest acceleration that keeps a car at `speed` with a bumper `gap`
/// to a leader at `leader_speed` at or under its safe speed after one step.
pub fn safe_accel(speed: f64, gap: f64, leader_speed: f64, p: &SafeSpeedParams) -> f64 {
    let mean = 0.5 * (speed + leader_speed);
    let safe = leader_speed + (gap - leader_speed * p.reaction) / (mean / p.decel + p.reaction);
    (safe.max(0.0) - speed) / STEP
}

pub struct SafeSpeed {
    inner: Box<dyn Controller>,
    name: String,
    params: SafeSpeedParams,
}

impl SafeSpeed {
    pub fn new(inner: Box<dyn Controller>, params: SafeSpeedParams) -> SafeSpeed {
        let name = format!("safe:{}", inner.name());
        SafeSpeed { inner, name, params }
    }
}

impl Controller for SafeSpeed {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }
    fn wants_context(&self) -> bool {
        self.inner.wants_context()
    }
    fn feature_layout(&self) -> crate::features::FeatureLayout {
        self.inner.feature_layout()
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let mut actions = self.inner.act(agents)?;
        for (action, agent) in actions.iter_mut().zip(agents) {
            if let Some((gap, leader_speed)) = agent.observation.leader {
                let speed = agent.observation.features[SPEED];
                action.accel = action.accel.min(safe_accel(speed, gap, leader_speed, &self.params));
            }
        }
        Ok(actions)
    }
    // no raw_actions: the inner's raw samples are not what acted (no training through it)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_binds_only_where_a_hard_brake_ahead_could_not_be_answered() {
        let p = SafeSpeedParams::default();
        // 20 m/s behind a leader at 20 m/s, 30 m apart (1.5 s): free to accelerate
        assert!(safe_accel(20.0, 30.0, 20.0, &p) > 10.0);
        // the same at 5 m (0.25 s): must brake
        assert!(safe_accel(20.0, 5.0, 20.0, &p) < 0.0);
        // at the safe speed itself the cap is zero: v = vl + (g - vl tau) / (v / b + tau)
        let (v, tau, b) = (10.0, p.reaction, p.decel);
        let gap = v * tau;
        assert!(safe_accel(v, gap, v, &p).abs() < 1e-9);
        // closing on a stopped car 2 m ahead at 5 m/s: brake to a stop at once
        assert!((safe_accel(5.0, 2.0, 0.0, &p) - (2.0 / (2.5 / b + tau) - 5.0) / STEP).abs() < 1e-9);
        // overlapping (negative gap) with a standing leader: the cap is a full stop
        assert_eq!(safe_accel(3.0, -0.5, 0.0, &p), -3.0 / STEP);
    }
}
