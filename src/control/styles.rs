//! The oval track's expert drivers of the driving-styles experiment (the
//! paper's "Disentangling Driving Styles"): IDM with MOBIL lane changes in
//! four parameterisations, high or low in speed, acceleration and headway,
//! each car's desired speed drawn from its style's Gaussian. A car's style
//! is the first part of its SUMO id (`aggressive.7`); the style is a label
//! for evaluation, never shown to a learner.
use std::collections::HashMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ControlError, Controller, IdmMobilController, IdmParams, MobilParams};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::scene::VehicleKey;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// High speed, large acceleration, small headway.
    Aggressive,
    /// Low speed, low acceleration, large headway.
    Passive,
    /// High speed and acceleration, large headway.
    Speeder,
    /// Low speed and acceleration, small headway.
    Tailgater,
}

/// A style's driver: the mean and spread of its desired speed, its IDM
/// acceleration, time headway and standstill gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StyleParams {
    pub mean_speed: f64,
    pub speed_sd: f64,
    pub max_accel: f64,
    pub time_headway: f64,
    pub min_gap: f64,
}

/// The speed limit the styles' speeds are set against, m/s (the oval's).
pub const TRACK_LIMIT: f64 = 33.0;

impl Style {
    pub const ALL: [Style; 4] = [Style::Aggressive, Style::Passive, Style::Speeder, Style::Tailgater];

    pub fn name(self) -> &'static str {
        match self {
            Style::Aggressive => "aggressive",
            Style::Passive => "passive",
            Style::Speeder => "speeder",
            Style::Tailgater => "tailgater",
        }
    }

    /// The style a SUMO id names (`aggressive.7`, `passive`), if any.
    pub fn of_id(id: &str) -> Option<Style> {
        let head = id.split('.').next().unwrap_or(id);
        Style::ALL.into_iter().find(|s| s.name() == head)
    }

    /// High: 29 m/s, 3 m/s², headway 0.7 s and 1 m; low: 21 m/s, 1 m/s²,
    /// 2.0 s and 3 m (IDM's own defaults lie between: 29 m/s, 1.5, 1.5 s, 2 m).
    pub fn params(self) -> StyleParams {
        let (fast, pushy) = match self {
            Style::Aggressive => (true, true),
            Style::Passive => (false, false),
            Style::Speeder => (true, false),
            Style::Tailgater => (false, true),
        };
        StyleParams {
            mean_speed: if fast { 29.0 } else { 21.0 },
            speed_sd: 1.5,
            max_accel: if fast { 3.0 } else { 1.0 },
            time_headway: if pushy { 0.7 } else { 2.0 },
            min_gap: if pushy { 1.0 } else { 3.0 },
        }
    }

    /// IDM's parameters for a car of this style with `desired_speed`.
    pub fn idm(self, desired_speed: f64) -> IdmParams {
        let p = self.params();
        IdmParams { desired_speed, speed_factor: desired_speed / TRACK_LIMIT, max_accel: p.max_accel, time_headway: p.time_headway, min_gap: p.min_gap, lateral_accel: 3.0, ..IdmParams::default() }
    }

    /// A car's desired speed: its style's Gaussian, drawn by `seed` and the
    /// car's id alone (the same car, the same speed), within 3 sd.
    pub fn desired_speed(self, seed: u64, id: &str) -> f64 {
        let p = self.params();
        let stream = id.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3));
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, stream));
        let z: f64 = Normal::new(0.0, 1.0).expect("a unit normal").sample(&mut rng);
        p.mean_speed + p.speed_sd * z.clamp(-3.0, 3.0)
    }
}

/// The experts: each car driven by IDM + MOBIL with its style's parameters
/// and its own desired speed (`styled` as a `--policy`).
pub struct StyledDrivers {
    seed: u64,
    mobil: MobilParams,
    drivers: HashMap<VehicleKey, IdmMobilController>,
}

impl StyledDrivers {
    pub fn new(mobil: MobilParams) -> StyledDrivers {
        StyledDrivers { seed: 0, mobil, drivers: HashMap::new() }
    }
}

impl Controller for StyledDrivers {
    fn name(&self) -> &str {
        "styled"
    }
    fn reset(&mut self, seed: u64) {
        self.seed = seed;
        self.drivers.clear();
    }
    fn wants_context(&self) -> bool {
        true
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let mut actions = Vec::with_capacity(agents.len());
        for a in agents {
            let style = Style::of_id(&a.id).ok_or_else(|| ControlError::Failed(format!("vehicle '{}' names no style (aggressive.N, passive.N, speeder.N, tailgater.N)", a.id)))?;
            let (seed, mobil) = (self.seed, self.mobil);
            let driver = self.drivers.entry(a.key).or_insert_with(|| IdmMobilController::new(style.idm(style.desired_speed(seed, &a.id)), mobil));
            actions.extend(driver.act(std::slice::from_ref(a))?);
        }
        Ok(actions)
    }
}

/// The oval's traffic with learners among the experts: the cars `learners`
/// names are driven by `learner` (a policy under training or evaluation),
/// every other by its style (`StyledDrivers`). The learners can change
/// mid-episode (`take_over`: a burn-in's experts handing their cars over).
/// Actions come back in the agents' order; the raw actions are the
/// learner's, for its cars in their order.
pub struct StyledTraffic<L: Controller> {
    experts: StyledDrivers,
    learner: L,
    learners: std::collections::BTreeSet<String>,
    name: String,
    /// The learner drove a car in the last `act` (its raw actions are that act's).
    learner_acted: bool,
}

impl<L: Controller> StyledTraffic<L> {
    pub fn new(learner: L, learners: impl IntoIterator<Item = String>, mobil: MobilParams) -> StyledTraffic<L> {
        let name = format!("styled+{}", learner.name());
        StyledTraffic { experts: StyledDrivers::new(mobil), learner, learners: learners.into_iter().collect(), name, learner_acted: false }
    }

    /// From the next step on, the learner drives these cars too.
    pub fn take_over(&mut self, ids: impl IntoIterator<Item = String>) {
        self.learners.extend(ids);
    }

    pub fn learner_mut(&mut self) -> &mut L {
        &mut self.learner
    }
}

impl<L: Controller> Controller for StyledTraffic<L> {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.experts.reset(seed);
        self.learner.reset(seed);
    }
    fn wants_context(&self) -> bool {
        true
    }
    fn feature_layout(&self) -> crate::features::FeatureLayout {
        self.learner.feature_layout()
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let (learning, expert): (Vec<(usize, &AgentStep)>, Vec<(usize, &AgentStep)>) = agents.iter().copied().enumerate().partition(|(_, a)| self.learners.contains(&a.id));
        let mut actions = vec![Action { accel: 0.0, turn_rate: 0.0 }; agents.len()];
        self.learner_acted = !learning.is_empty();
        for (group, controller) in [(learning, &mut self.learner as &mut dyn Controller), (expert, &mut self.experts as &mut dyn Controller)] {
            if group.is_empty() {
                continue;
            }
            let steps: Vec<&AgentStep> = group.iter().map(|(_, a)| *a).collect();
            for ((i, _), action) in group.iter().zip(controller.act(&steps)?) {
                actions[*i] = action;
            }
        }
        Ok(actions)
    }
    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        if self.learner_acted {
            self.learner.raw_actions()
        } else {
            Some(&[])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_four_styles_are_high_or_low_in_speed_acceleration_and_headway() {
        let (a, p, s, t) = (Style::Aggressive.params(), Style::Passive.params(), Style::Speeder.params(), Style::Tailgater.params());
        assert!(a.mean_speed > p.mean_speed && s.mean_speed > t.mean_speed && a.mean_speed == s.mean_speed);
        assert!(a.max_accel > p.max_accel && s.max_accel > t.max_accel);
        assert!(a.time_headway < s.time_headway && t.time_headway < p.time_headway && a.time_headway == t.time_headway);
        assert_eq!(Style::of_id("speeder.12"), Some(Style::Speeder));
        assert_eq!(Style::of_id("car.1"), None);
    }

    #[test]
    fn a_cars_desired_speed_is_its_own_and_the_styles_gaussian() {
        let v = Style::Passive.desired_speed(3, "passive.4");
        assert_eq!(v, Style::Passive.desired_speed(3, "passive.4"));
        assert_ne!(v, Style::Passive.desired_speed(3, "passive.5"));
        let speeds: Vec<f64> = (0..2000).map(|i| Style::Speeder.desired_speed(1, &format!("speeder.{i}"))).collect();
        let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
        let sd = (speeds.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / speeds.len() as f64).sqrt();
        assert!((mean - 29.0).abs() < 0.15 && (sd - 1.5).abs() < 0.1, "{mean} {sd}");
    }
}
