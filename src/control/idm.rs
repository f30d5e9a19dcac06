//! The rule-based baseline: the Intelligent Driver Model for speed and a
//! proportional lane-centering law for the turn rate (no lane changes).
//! With a driving context (see `features::context`) the speed also respects
//! the curves ahead (the curve law: at most sqrt(a_lat R) and the turn rate
//! share of the action box times R, braked for comfortably in advance) and a
//! lane that ends ahead is an obstacle to stop for.

use serde::Deserialize;

use super::{ControlError, Controller};
use crate::dynamics::{steerable_turn_rate, Action, ActionBox};
use crate::env::AgentStep;
use crate::features::context::{DrivingContext, Neighbour};
use crate::features::index;
use crate::math;

/// rad: the largest heading off the lane a car steers to for a lane change
/// (11 degrees). Without it a car changing lanes in a queue at 2 m/s aimed
/// 50 degrees off its lane, stood there across two lanes, and was run into.
pub const MAX_CHANGE_HEADING: f64 = 0.2;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    /// Comfortable lateral acceleration in curves, m/s^2.
    pub lateral_accel: f64,
    /// Share of the action box's turn rate a curve may take (the rest is for staying centred).
    pub turn_rate_share: f64,
    /// Deceleration planned for slowing before a curve, m/s^2.
    pub curve_decel: f64,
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
            lateral_accel: 2.0,
            turn_rate_share: 0.8,
            curve_decel: 1.0,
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
        self.accel_with_headway(v, v0, leader, self.params.time_headway)
    }

    /// `accel` with another desired time gap (how a driver reacts to a car that
    /// must merge in front of it: it accepts a shorter gap for a while).
    pub fn accel_with_headway(&self, v: f64, v0: f64, leader: Option<(f64, f64)>, time_headway: f64) -> f64 {
        let p = &self.params;
        let free = 1.0 - math::pow(v / v0.max(0.1), p.exponent);
        let interaction = match leader {
            Some((gap, vl)) => {
                let dv = v - vl;
                let s_star = p.min_gap + (v * time_headway + v * dv / (2.0 * (p.max_accel * p.comfort_decel).sqrt())).max(0.0);
                (s_star / gap.max(0.1)).powi(2)
            }
            None => 0.0,
        };
        p.max_accel * (free - interaction)
    }

    /// Turn rate that follows the lane's curvature and steers the heading
    /// towards a target that closes the lateral offset.
    pub fn turn_rate(&self, v: f64, offset: f64, heading_error: f64, curvature: f64) -> f64 {
        self.turn_rate_with(v, offset, heading_error, curvature, None)
    }

    /// `turn_rate` with another lateral convergence rate (a lane change's).
    /// A car turns no harder than it can steer (`steerable_turn_rate`):
    /// standing, it does not turn. It heads at most `MAX_CHANGE_HEADING` off
    /// its lane toward its target.
    pub fn turn_rate_with(&self, v: f64, offset: f64, heading_error: f64, curvature: f64, lateral_gain: Option<f64>) -> f64 {
        let p = &self.params;
        let target_heading = math::atan(-lateral_gain.unwrap_or(p.lateral_gain) * offset / v.max(1.0)).clamp(-MAX_CHANGE_HEADING, MAX_CHANGE_HEADING);
        let limit = steerable_turn_rate(v);
        (v * curvature + p.heading_gain * (target_heading - heading_error)).clamp(-limit, limit)
    }

    pub fn params(&self) -> &IdmParams {
        &self.params
    }

    /// The speed aimed for on a lane with this limit.
    pub fn desired_speed(&self, limit: f64) -> f64 {
        if limit.is_finite() && limit > 0.0 {
            limit * self.params.speed_factor
        } else {
            self.params.desired_speed
        }
    }

    /// IDM behind the nearer of `leader` and the end of the lane (a standing
    /// obstacle `lane_end` m ahead of the centre of a car `length` m long;
    /// on a lane that ends, a leader is on it before the end).
    pub fn accel_with_obstacle(&self, v: f64, v0: f64, leader: Option<(f64, f64)>, lane_end: Option<f64>, length: f64) -> f64 {
        // stop with the front a metre before the end (a truck's front is 7 m
        // ahead of its centre: a fixed margin put it past the end, on no lane)
        let end = lane_end.map(|d| ((d - 0.5 * length - 1.0).max(0.1), 0.0));
        let nearest = match (leader, end) {
            (Some(l), Some(e)) => Some(if e.0 < l.0 { e } else { l }),
            (l, e) => l.or(e),
        };
        self.accel(v, v0, nearest)
    }

    /// `accel` held back for a car about to change in ahead (`DrivingContext::cut_in`,
    /// wholly ahead): IDM behind it as if it were the leader already, braking
    /// no harder than `MAKE_ROOM_DECEL`. SUMO's drivers change within one step
    /// into a gap their own model finds safe; a follower that waits for the
    /// car to be on its lane meets it at a fraction of the gap it keeps.
    pub fn make_room(&self, v: f64, v0: f64, cut_in: Option<Neighbour>, accel: f64) -> f64 {
        match cut_in.filter(|n| n.gap > 0.0) {
            Some(n) => accel.min(self.accel(v, v0, Some((n.gap, n.speed))).max(-MAKE_ROOM_DECEL)),
            None => accel,
        }
    }

    /// The speed to cruise at: the lane's desired speed, and no more than the
    /// curves ahead allow.
    pub fn cruise_speed(&self, c: &DrivingContext, _v: f64) -> f64 {
        self.desired_speed(c.own.speed_limit).min(self.curve_speed_ahead(c))
    }

    /// The highest speed now from which every curve ahead along the route
    /// can be taken (`curve_speed` with this driver's parameters).
    pub fn curve_speed_ahead(&self, c: &DrivingContext) -> f64 {
        let p = &self.params;
        let turn = ActionBox::default().turn_rate.1 * p.turn_rate_share;
        curve_speed(&c.curvature_ahead, p.lateral_accel, turn, p.curve_decel)
    }

    /// The action of one vehicle: IDM and lane centering, with the curve law
    /// and lane ends when it has a driving context.
    pub fn action(&self, a: &AgentStep) -> Action {
        let f = &a.observation.features;
        let v = f[index::SPEED];
        match &a.context {
            Some(c) => Action {
                accel: {
                    let v0 = self.cruise_speed(c, v);
                    self.make_room(v, v0, c.cut_in, self.accel_with_obstacle(v, v0, c.own.leader.map(|l| (l.gap, l.speed)), c.own.lane_end, c.length))
                },
                turn_rate: self.turn_rate(v, c.steer.offset, c.steer.heading, c.steer.curvature),
            },
            None => {
                let v0 = a.observation.lane_speed_limit.map_or(self.params.desired_speed, |l| l * self.params.speed_factor);
                Action { accel: self.accel(v, v0, a.observation.leader), turn_rate: self.turn_rate(v, f[index::OFFSET], f[index::HEADING], f[index::CURVATURE]) }
            }
        }
    }
}

/// m/s²: the hardest a driver brakes to leave room for a car about to cut
/// in (a comfortable deceleration; a change that needs more is the
/// changer's to make safe, and the car is followed as a leader once on the lane).
pub const MAKE_ROOM_DECEL: f64 = 2.0;

/// The curve law: the highest speed now from which every curve ahead can be
/// taken. A curve of curvature k allows v_c = min(sqrt(a_lat / |k|),
/// turn_rate / |k|); d metres ahead it is reached braking at `decel` from
/// sqrt(v_c^2 + 2 decel d).
pub fn curve_speed(curvature_ahead: &[(f64, f64)], lateral_accel: f64, turn_rate: f64, decel: f64) -> f64 {
    curvature_ahead
        .iter()
        .filter(|(_, k)| k.abs() > 1e-6)
        .map(|&(d, k)| {
            let vc = (lateral_accel / k.abs()).sqrt().min(turn_rate / k.abs());
            (vc * vc + 2.0 * decel * d.max(0.0)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

impl Controller for IdmController {
    fn name(&self) -> &str {
        "idm"
    }

    fn wants_context(&self) -> bool {
        true
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        Ok(agents.iter().map(|a| self.action(a)).collect())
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
    fn the_curve_law_against_a_hand_computation() {
        // a 55 m radius loop 200 m ahead: v_c = min(sqrt(2 * 55), 0.12 * 55) = 6.6 m/s,
        // and braking at 1 m/s^2 over 200 m allows sqrt(6.6^2 + 400) = 21.06 m/s now
        let ahead: Vec<(f64, f64)> = (0..=80).map(|i| (5.0 * i as f64, if 5.0 * i as f64 >= 200.0 { -1.0 / 55.0 } else { 0.0 })).collect();
        let v = curve_speed(&ahead, 2.0, 0.12, 1.0);
        assert!((v - (6.6f64 * 6.6 + 400.0).sqrt()).abs() < 1e-9, "{v}");
        // in the loop itself: the curve speed
        assert!((curve_speed(&[(0.0, 1.0 / 55.0)], 2.0, 0.12, 1.0) - 6.6).abs() < 1e-9);
        // a gentle curve (R = 2000 m): the lateral limit sqrt(2 * 2000) = 63 m/s, the turn rate 0.12 * 2000 = 240
        assert!((curve_speed(&[(0.0, 1.0 / 2000.0)], 2.0, 0.12, 1.0) - 4000f64.sqrt()).abs() < 1e-9);
        assert_eq!(curve_speed(&[(0.0, 0.0)], 2.0, 0.12, 1.0), f64::INFINITY, "straight: no limit");
    }

    #[test]
    fn a_lane_end_is_a_standing_obstacle() {
        let c = IdmController::new(IdmParams::default());
        let free = c.accel_with_obstacle(20.0, 27.0, None, None, 5.0);
        let ending = c.accel_with_obstacle(20.0, 27.0, None, Some(40.0), 5.0);
        assert!(free > 0.0 && ending < -2.0, "{free} {ending}");
        // a truck stops with its front, not its centre, short of the end
        let truck = c.accel_with_obstacle(10.0, 27.0, None, Some(20.0), 15.0);
        assert_eq!(truck, c.accel(10.0, 27.0, Some((11.5, 0.0))));
        assert!(truck < c.accel_with_obstacle(10.0, 27.0, None, Some(20.0), 5.0));
        // a leader nearer than the end decides
        assert_eq!(c.accel_with_obstacle(20.0, 27.0, Some((10.0, 20.0)), Some(40.0), 5.0), c.accel(20.0, 27.0, Some((10.0, 20.0))));
    }

    #[test]
    fn room_is_made_for_a_car_cutting_in_ahead_braking_no_harder_than_comfortable() {
        let c = IdmController::new(IdmParams::default());
        let own = c.accel(25.0, 30.0, None);
        let cut_in = |gap: f64, speed: f64| Some(Neighbour { key: crate::scene::VehicleKey(1), gap, speed });
        // far ahead and as fast: nothing changes much, never more than behind it
        let far = c.make_room(25.0, 30.0, cut_in(55.0, 25.0), own);
        assert!(far <= own && far > own - 1.0, "{far} {own}");
        // close ahead and slower: the follower brakes, at most MAKE_ROOM_DECEL
        assert_eq!(c.make_room(25.0, 30.0, cut_in(8.0, 20.0), own), -MAKE_ROOM_DECEL);
        let moderate = c.make_room(25.0, 30.0, cut_in(50.0, 24.0), own);
        assert!(moderate < 0.0 && moderate > -MAKE_ROOM_DECEL, "{moderate}");
        // alongside (the gap overlaps) it must wait behind: the ego keeps on
        assert_eq!(c.make_room(25.0, 30.0, cut_in(-1.0, 20.0), own), own);
        // a harder need of the ego's own is kept
        assert_eq!(c.make_room(25.0, 30.0, cut_in(30.0, 24.0), -5.0), -5.0);
        assert_eq!(c.make_room(25.0, 30.0, None, own), own);
    }

    #[test]
    fn lane_centering_turns_back_towards_the_centre() {
        use crate::dynamics::MAX_LATERAL_ACCEL;
        let c = IdmController::new(IdmParams::default());
        // left of centre and parallel: turn right (negative)
        assert!(c.turn_rate(20.0, 0.5, 0.0, 0.0) < 0.0);
        // on the centre, pointing left: turn right
        assert!(c.turn_rate(20.0, 0.0, 0.05, 0.0) < 0.0);
        // on the centre, aligned, in a bend: follow the bend
        assert!((c.turn_rate(20.0, 0.0, 0.0, 0.002) - 0.04).abs() < 1e-12);
        // standing, it does not turn; slowly, no tighter than the minimum radius
        assert_eq!(c.turn_rate(0.0, 1.0, 0.3, 0.0), 0.0);
        assert!((c.turn_rate(0.6, 1.0, 0.3, 0.0).abs() - steerable_turn_rate(0.6)).abs() < 1e-12);
        // a change in a queue aims no more than MAX_CHANGE_HEADING off the lane:
        // from 3.5 m left of the target at 2 m/s, the turn rate that holds that heading is 0
        assert!(c.turn_rate(2.0, 3.5, -MAX_CHANGE_HEADING, 0.0).abs() < 1e-12);
        // at 5 m/s the uncapped aim, atan(0.4 x 3.5 / 5) = 0.27 rad, is capped at 0.2
        let gain = IdmParams::default().heading_gain;
        assert!((c.turn_rate(5.0, 3.5, -0.1, 0.0) - gain * (-MAX_CHANGE_HEADING + 0.1)).abs() < 1e-12);
        // fast, no harder than the lateral acceleration a driver turns with
        assert!((c.turn_rate(35.0, 0.0, 0.0, 0.01).abs() - MAX_LATERAL_ACCEL / 35.0).abs() < 1e-12);
    }
}
