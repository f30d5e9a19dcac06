//! Controllers: what turns observations into actions. The environment hands
//! every controlled vehicle's observation to one controller per step (the
//! paper's parameter sharing: one policy drives them all).
use crate::dynamics::Action;
use crate::env::AgentStep;

mod idm;
mod mobil;
mod envelope;
mod lateral;
mod route;
mod safe_speed;
mod styles;
pub use idm::{curve_speed, IdmController, IdmParams};
pub use mobil::{IdmMobilController, MobilParams};
pub use envelope::{Envelope, Guard};
pub use lateral::{lateral_room, turn_rate_limits, Lateral, LateralParams};
pub use route::{lane_end_accel, Route};
pub use safe_speed::{free_road, limit_accel, safe_accel, SafeSpeed, SafeSpeedParams};
pub use styles::{Style, StyleParams, StyledDrivers, StyledTraffic, TRACK_LIMIT};

#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("unknown controller '{0}' (built in: idm-mobil, idm, styled)")]
    Unknown(String),
    #[error("controller failed: {0}")]
    Failed(String),
    #[error("driver parameters '{file}': {message}")]
    Params { file: std::path::PathBuf, message: String },
}

/// The rule-based drivers' parameters, as a small TOML file gives them:
/// `[idm]` and `[mobil]` tables, every key optional (the defaults are the
/// documented ones).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriverParams {
    pub idm: IdmParams,
    pub mobil: MobilParams,
}

impl DriverParams {
    pub fn load(path: &std::path::Path) -> Result<DriverParams, ControlError> {
        let bad = |message: String| ControlError::Params { file: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        let p: DriverParams = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        p.validate().map_err(bad)?;
        Ok(p)
    }

    /// Every value finite and in its range.
    pub fn validate(&self) -> Result<(), String> {
        let (i, m) = (&self.idm, &self.mobil);
        let positive = [
            ("idm.desired_speed", i.desired_speed),
            ("idm.speed_factor", i.speed_factor),
            ("idm.time_headway", i.time_headway),
            ("idm.max_accel", i.max_accel),
            ("idm.comfort_decel", i.comfort_decel),
            ("idm.exponent", i.exponent),
            ("idm.lateral_gain", i.lateral_gain),
            ("idm.heading_gain", i.heading_gain),
            ("idm.lateral_accel", i.lateral_accel),
            ("idm.turn_rate_share", i.turn_rate_share),
            ("idm.curve_decel", i.curve_decel),
            ("mobil.safe_decel", m.safe_decel),
            ("mobil.lateral_gain", m.lateral_gain),
            ("mobil.urgency_distance", m.urgency_distance),
            ("mobil.forced_decel", m.forced_decel),
            ("mobil.forced_headway", m.forced_headway),
        ];
        let at_least_zero = [("idm.min_gap", i.min_gap), ("mobil.politeness", m.politeness), ("mobil.threshold", m.threshold), ("mobil.min_gap", m.min_gap), ("mobil.cooldown", m.cooldown)];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{key} = {v}: must be a finite number above 0"));
            }
        }
        for (key, v) in at_least_zero {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{key} = {v}: must be a finite number, 0 or more"));
            }
        }
        if !m.right_bias.is_finite() {
            return Err(format!("mobil.right_bias = {}: must be finite", m.right_bias));
        }
        if i.turn_rate_share > 1.0 {
            return Err(format!("idm.turn_rate_share = {}: a share of the action box, at most 1", i.turn_rate_share));
        }
        Ok(())
    }
}

/// Drives every controlled vehicle of a scene.
pub trait Controller {
    fn name(&self) -> &str;

    /// Called at the start of an episode.
    fn reset(&mut self, _seed: u64) {}

    /// Whether it decides from a `DrivingContext` (neighbouring lanes, route,
    /// curves ahead): the environment computes one per agent and step then.
    fn wants_context(&self) -> bool {
        false
    }

    /// Which computation of the 66 features it reads (a policy file says
    /// which it was trained on; the rule-based drivers read none of the
    /// layout-dependent ones that matter and take the current one).
    fn feature_layout(&self) -> crate::features::FeatureLayout {
        crate::features::FeatureLayout::default()
    }

    /// One action per agent, in the order given. `agents` are the vehicles that
    /// act next: the entries of the last step result that are not done.
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError>;

    /// The raw outputs behind the last `act`'s actions, one per agent the
    /// controller's policy drove (every agent, or a `StyledTraffic`'s learner
    /// cars, in their order), when it has them (a policy's Gaussian sample
    /// before the action box: what a training rollout records).
    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        None
    }

    /// What each envelope around the inner controller did so far (outermost
    /// first); none for a controller that is no envelope.
    fn envelopes(&self) -> Vec<EnvelopeUse> {
        Vec::new()
    }
}

/// How often an envelope changed its inner controller's action, and by how
/// much: what the envelope, not the driver inside it, decided.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvelopeUse {
    /// Its spec prefix: "route", "safe", "lateral".
    pub envelope: String,
    /// Actions it saw, and those it changed.
    pub actions: usize,
    pub changed: usize,
    /// Sums of |the change| over the actions it changed: m/s², rad/s.
    pub accel_change: f64,
    pub turn_rate_change: f64,
}

impl EnvelopeUse {
    pub fn new(envelope: &str) -> EnvelopeUse {
        EnvelopeUse { envelope: envelope.to_string(), ..EnvelopeUse::default() }
    }

    /// Accounts for one action: the inner's and what the envelope made of it,
    /// both as they would act (in the action box: a policy's raw output may
    /// lie far outside it, and what the box cuts off is no envelope's doing).
    pub fn note(&mut self, inner: Action, outer: Action) {
        let action_box = crate::dynamics::ActionBox::default();
        let (inner, outer) = (action_box.clip(inner), action_box.clip(outer));
        self.actions += 1;
        let (da, dw) = ((outer.accel - inner.accel).abs(), (outer.turn_rate - inner.turn_rate).abs());
        if da > 1e-9 || dw > 1e-9 {
            self.changed += 1;
            self.accel_change += da;
            self.turn_rate_change += dw;
        }
    }

    /// What it did between `earlier` (an account of the same envelope) and now.
    pub fn since(&self, earlier: &EnvelopeUse) -> EnvelopeUse {
        EnvelopeUse {
            envelope: self.envelope.clone(),
            actions: self.actions - earlier.actions,
            changed: self.changed - earlier.changed,
            accel_change: self.accel_change - earlier.accel_change,
            turn_rate_change: self.turn_rate_change - earlier.turn_rate_change,
        }
    }

    /// Adds accounts to `total`, envelope by envelope (by name, first seen first).
    pub fn add_all(total: &mut Vec<EnvelopeUse>, more: &[EnvelopeUse]) {
        for m in more {
            match total.iter_mut().find(|t| t.envelope == m.envelope) {
                Some(t) => {
                    t.actions += m.actions;
                    t.changed += m.changed;
                    t.accel_change += m.accel_change;
                    t.turn_rate_change += m.turn_rate_change;
                }
                None => total.push(m.clone()),
            }
        }
    }

    /// The share of the actions it changed.
    pub fn share(&self) -> f64 {
        self.changed as f64 / self.actions.max(1) as f64
    }

    /// "route 12.3 % of actions (mean change 0.81 m/s², 0.0100 rad/s)".
    pub fn describe(&self) -> String {
        let n = self.changed.max(1) as f64;
        format!("{} {:.1} % of actions (mean change {:.2} m/s², {:.4} rad/s)", self.envelope, 100.0 * self.share(), self.accel_change / n, self.turn_rate_change / n)
    }
}

/// The constant-velocity baseline: every car keeps its speed and heading
/// (no acceleration, no turning), as the paper's simplest reference.
pub struct ConstantVelocity;

impl Controller for ConstantVelocity {
    fn name(&self) -> &str {
        "constant-velocity"
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        Ok(vec![Action { accel: 0.0, turn_rate: 0.0 }; agents.len()])
    }
}

/// A built-in controller by name.
pub fn builtin(name: &str) -> Result<Box<dyn Controller>, ControlError> {
    builtin_with(name, DriverParams::default())
}

/// A built-in controller by name, with its parameters.
pub fn builtin_with(name: &str, params: DriverParams) -> Result<Box<dyn Controller>, ControlError> {
    match name {
        "idm" => Ok(Box::new(IdmController::new(params.idm))),
        "idm-mobil" => Ok(Box::new(IdmMobilController::new(params.idm, params.mobil))),
        "styled" => Ok(Box::new(StyledDrivers::new(params.mobil))),
        other => Err(ControlError::Unknown(other.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_envelope_counts_the_actions_it_changed_inside_the_action_box() {
        let mut used = EnvelopeUse::new("safe");
        let a = |accel: f64, turn_rate: f64| Action { accel, turn_rate };
        used.note(a(1.0, 0.0), a(1.0, 0.0));
        used.note(a(1.0, 0.0), a(-2.0, 0.0));
        // both outside the box the same way: what acts is the same
        used.note(a(50.0, 0.0), a(9.0, 0.0));
        used.note(a(0.0, 0.1), a(0.0, 0.0));
        assert_eq!((used.actions, used.changed), (4, 2));
        assert!((used.accel_change - 3.0).abs() < 1e-12 && (used.turn_rate_change - 0.1).abs() < 1e-12);
        assert!((used.share() - 0.5).abs() < 1e-12);
        assert!(used.describe().starts_with("safe 50.0 % of actions (mean change 1.50 m/s², 0.0500 rad/s)"), "{}", used.describe());
        // accounts of parts add up to the whole, and the part since a point is the rest
        let half = EnvelopeUse { actions: 2, changed: 1, accel_change: 3.0, ..EnvelopeUse::new("safe") };
        let rest = used.since(&half);
        assert_eq!((rest.actions, rest.changed), (2, 1));
        let mut total = vec![EnvelopeUse::new("route")];
        EnvelopeUse::add_all(&mut total, &[half, rest]);
        assert_eq!(total.len(), 2);
        assert_eq!((total[1].envelope.as_str(), total[1].actions, total[1].changed), ("safe", 4, 2));
        assert!((total[1].turn_rate_change - 0.1).abs() < 1e-12);
    }
}
