//! The rule-based baseline: the Intelligent Driver Model for speed and a
//! proportional lane-centering law for the turn rate (no lane changes).
use super::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::index;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdmParams {
    /// Desired speed when the lane has no limit, m/s.
    pub desired_speed: f64,
    /// Fraction of the lane speed limit the driver aims for.
    pub speed_factor: f64,
    /// Desired time headway, s.
    pub time_headway: f64,
    /// Jam distance, m.
    pub min_gap: f64,
    /// Maximum acceleration, m/s^2.
    pub max_accel: f64,
    /// Comfortable deceleration, m/s^2.
    pub comfort_decel: f64,
    pub exponent: f64,
    /// Lateral convergence rate: the heading aims to close the offset at this rate, 1/s.
    pub lateral_gain: f64,
    /// Heading-error gain of the turn-rate law, 1/s.
    pub heading_gain: f64,
}

impl Default for IdmParams {
    fn default() -> Self {
        IdmParams {
            desired_speed: 29.0,
            speed_factor: 1.0,
            time_headway: 1.5,
            min_gap: 2.0,
            max_accel: 1.5,
            comfort_decel: 2.0,
            exponent: 4.0,
            lateral_gain: 0.4,
            heading_gain: 2.0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct IdmController {
    params: IdmParams,
}

impl IdmController {
    pub fn new(params: IdmParams) -> Self {
        IdmController { params }
    }

    /// IDM acceleration for own speed v, desired speed v0, and the leader (gap, speed).
    pub fn accel(&self, v: f64, v0: f64, leader: Option<(f64, f64)>) -> f64 {
        let p = &self.params;
        let free = 1.0 - (v / v0.max(0.1)).powf(p.exponent);
        let interaction = match leader {
            Some((gap, vl)) => {
                let dv = v - vl;
                let s_star = p.min_gap + (v * p.time_headway + v * dv / (2.0 * (p.max_accel * p.comfort_decel).sqrt())).max(0.0);
                (s_star / gap.max(0.1)).powi(2)
            }
            None => 0.0,
        };
        p.max_accel * (free - interaction)
    }

    /// Turn rate that follows the lane's curvature and steers the heading
    /// towards a target that closes the lateral offset.
    pub fn turn_rate(&self, v: f64, offset: f64, heading_error: f64, curvature: f64) -> f64 {
        let p = &self.params;
        let target_heading = (-p.lateral_gain * offset / v.max(1.0)).atan();
        v * curvature + p.heading_gain * (target_heading - heading_error)
    }
}

impl Controller for IdmController {
    fn name(&self) -> &str {
        "idm"
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        Ok(agents
            .iter()
            .map(|a| {
                let f = &a.observation.features;
                let v = f[index::SPEED];
                let v0 = a.observation.lane_speed_limit.map_or(self.params.desired_speed, |l| l * self.params.speed_factor);
                Action {
                    accel: self.accel(v, v0, a.observation.leader),
                    turn_rate: self.turn_rate(v, f[index::OFFSET], f[index::HEADING], f[index::CURVATURE]),
                }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idm_accelerates_on_a_free_road_and_brakes_behind_a_slow_leader() {
        let c = IdmController::new(IdmParams::default());
        assert!(c.accel(10.0, 29.0, None) > 1.4);
        assert!(c.accel(29.0, 29.0, None).abs() < 1e-9);
        assert!(c.accel(20.0, 29.0, Some((10.0, 5.0))) < -3.0);
        // equilibrium gap at equal speeds: s* = s0 + v T
        let v = 15.0;
        let gap = 2.0 + v * 1.5;
        let a = c.accel(v, 29.0, Some((gap, v)));
        assert!((a - 1.5 * (1.0 - (v / 29.0f64).powi(4) - 1.0)).abs() < 1e-9);
    }

    #[test]
    fn lane_centering_turns_back_towards_the_centre() {
        let c = IdmController::new(IdmParams::default());
        // left of centre and parallel: turn right (negative)
        assert!(c.turn_rate(20.0, 0.5, 0.0, 0.0) < 0.0);
        // on the centre, pointing left: turn right
        assert!(c.turn_rate(20.0, 0.0, 0.05, 0.0) < 0.0);
        // on the centre, aligned, in a bend: follow the bend
        assert!((c.turn_rate(20.0, 0.0, 0.0, 0.002) - 0.04).abs() < 1e-12);
    }
}
