//! A safe-speed envelope around another controller: its acceleration is
//! capped where keeping it would leave the car unable to stop behind its
//! leader if the leader braked hard (Krauss's safe speed, the rule SUMO's own
//! drivers follow), and on a free road (no leader near or closing) it brakes
//! no harder than gently: the learned drivers, off their congested training
//! road, brake hard for nothing and are run into from behind. Nor does it let
//! a car go faster than a fifth over its lane's limit (the learned drivers do
//! not see the limit: off their training road they sped up on a 22 m/s ramp to
//! 33 m/s); above that it slows gently. Behind a leader it brakes no harder
//! than the gap asks (the learned drivers brake late, then at the action
//! box's limit for seconds), begins braking for a slower leader early and
//! gently (the safe speed of drivers who brake at only 2.5 m/s²), and stops
//! a metre behind a standing one. Elsewhere the
//! inner controller's action passes unchanged, so a learned driver keeps its
//! own speeds, gaps and lane changes; cut-ins and side-swipes are not taken
//! away.
use super::envelope::{Envelope, Guard};
use crate::dynamics::{Action, POLICY_STEP as STEP};
use crate::env::AgentStep;
use crate::features::index::SPEED;
use crate::features::FeatureLayout;

/// The envelope's assumptions: how hard both cars can brake and how long the
/// driver takes to react.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafeSpeedParams {
    /// m/s², positive.
    pub decel: f64,
    /// s.
    pub reaction: f64,
    /// The hardest braking on a free road, m/s², positive.
    pub free_decel: f64,
    /// A road is free when the leader is farther than this time gap (s)
    /// plus `FREE_GAP`, and not slower by more than `FREE_CLOSING`.
    pub free_headway: f64,
    /// The highest speed as a multiple of the lane's limit.
    pub limit_factor: f64,
    /// m/s², positive: the hardest braking behind a leader that does not
    /// need more (see `leader_brake`).
    pub comfort_decel: f64,
    /// m: the bumper gap kept to a standing leader (at 0.1 s steps a car
    /// creeping up to a zero gap touches its leader's box).
    pub min_gap: f64,
}

impl Default for SafeSpeedParams {
    /// SUMO's passenger-car deceleration; a reaction time below Krauss's 1 s,
    /// so that the envelope binds only at gaps tighter than drivers keep.
    /// The free road's braking: 1.5 m/s², a comfortable deceleration.
    /// The speed: 1.2 times the limit, two standard deviations of SUMO's
    /// passenger cars' speed factor above it. The standing gap: 1 m, under
    /// the 2-3 m people leave in a queue, so that it binds only at the last.
    fn default() -> Self {
        SafeSpeedParams { decel: 4.5, reaction: 0.5, free_decel: 1.5, free_headway: 3.0, limit_factor: 1.2, comfort_decel: 2.5, min_gap: 1.0 }
    }
}


/// m: the free road's gap beyond its time gap.
const FREE_GAP: f64 = 5.0;
/// m/s: a leader slower than the car by more than this is not a free road.
const FREE_CLOSING: f64 = 2.0;

/// Whether a car at `speed` has a free road: no leader, or one far ahead
/// (`free_headway` s at 1 m/s or more, plus 5 m) that it does not close on
/// faster than 2 m/s.
pub fn free_road(speed: f64, leader: Option<(f64, f64)>, p: &SafeSpeedParams) -> bool {
    match leader {
        Some((gap, leader_speed)) => gap > p.free_headway * speed.max(1.0) + FREE_GAP && leader_speed >= speed - FREE_CLOSING,
        None => true,
    }
}

/// The highest acceleration that keeps a car at `speed` at or under
/// `limit_factor` times the lane's `limit`; above it, gentle braking.
pub fn limit_accel(speed: f64, limit: f64, p: &SafeSpeedParams) -> f64 {
    ((p.limit_factor * limit - speed) / STEP).max(-p.free_decel)
}

/// How much braking a leader can ask for beyond what it needs: a margin
/// on the constant deceleration that reaches its speed before the gap closes.
const BRAKE_MARGIN: f64 = 2.0;

/// The hardest braking (m/s², positive) behind a leader at `leader_speed`,
/// `gap` m ahead: `BRAKE_MARGIN` times the constant deceleration that brings
/// the car to the leader's speed `min_gap` m behind it, and no less than
/// `comfort_decel`. The learned drivers brake late and then at the action
/// box's 4 m/s² for seconds, far harder than the gap asks.
pub fn leader_brake(speed: f64, gap: f64, leader_speed: f64, p: &SafeSpeedParams) -> f64 {
    let closing = speed - leader_speed;
    let room = gap - p.min_gap;
    if closing <= 0.0 {
        return p.comfort_decel;
    }
    if room <= 0.0 {
        return f64::INFINITY;
    }
    (BRAKE_MARGIN * closing * closing / (2.0 * room)).max(p.comfort_decel)
}

/// The highest acceleration that keeps a car at `speed` with a bumper `gap`
/// to a leader at `leader_speed` at or under its safe speed after one step.
pub fn safe_accel(speed: f64, gap: f64, leader_speed: f64, p: &SafeSpeedParams) -> f64 {
    let mean = 0.5 * (speed + leader_speed);
    let safe = leader_speed + (gap - leader_speed * p.reaction) / (mean / p.decel + p.reaction);
    (safe.max(0.0) - speed) / STEP
}

/// The anticipating cap: the safe speed of drivers who brake at only
/// `comfort_decel`, approached braking no harder than that. It begins
/// slowing a car closing on a queue early and gently, where the hard cap
/// (`safe_accel`) would let it come on and then brake at `decel`. A car
/// following at the speed of its leader keeps the same gap under both
/// (Krauss's gap at equal speeds, speed x reaction, does not depend on the
/// braking).
pub fn gentle_accel(speed: f64, gap: f64, leader_speed: f64, p: &SafeSpeedParams) -> f64 {
    safe_accel(speed, gap, leader_speed, &SafeSpeedParams { decel: p.comfort_decel, ..*p }).max(-p.comfort_decel)
}

/// The safe-speed envelope around a controller.
pub type SafeSpeed = Envelope<SafeSpeedParams>;

impl Guard for SafeSpeedParams {
    const PREFIX: &'static str = "safe";
    fn guard(&self, action: &mut Action, agent: &AgentStep, _layout: FeatureLayout) {
        let speed = agent.observation.features[SPEED];
        let leader = agent.observation.leader;
        // (what the inner asks on a free road is floored, a nested lateral
        // envelope's curve speed included: hard braking there did more harm;
        // behind a leader, at what the leader asks)
        if free_road(speed, leader, self) {
            action.accel = action.accel.max(-self.free_decel);
        } else if let Some((gap, leader_speed)) = leader {
            action.accel = action.accel.max(-leader_brake(speed, gap, leader_speed, self));
        }
        if let Some(limit) = agent.observation.lane_speed_limit {
            action.accel = action.accel.min(limit_accel(speed, limit, self));
        }
        if let Some((gap, leader_speed)) = leader {
            action.accel = action.accel.min(gentle_accel(speed, gap - self.min_gap, leader_speed, self));
            action.accel = action.accel.min(safe_accel(speed, gap - self.min_gap, leader_speed, self));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_free_road_is_one_without_a_near_or_much_slower_leader() {
        let p = SafeSpeedParams::default();
        assert!(free_road(20.0, None, &p));
        // 20 m/s: free beyond 3 s x 20 + 5 = 65 m, if the leader is not 2 m/s slower
        assert!(free_road(20.0, Some((70.0, 19.0)), &p));
        assert!(!free_road(20.0, Some((60.0, 25.0)), &p));
        assert!(!free_road(20.0, Some((90.0, 17.0)), &p), "closing at 3 m/s");
        // standing: the time gap counts at 1 m/s
        assert!(free_road(0.0, Some((9.0, 0.0)), &p) && !free_road(0.0, Some((7.0, 0.0)), &p));
    }

    #[test]
    fn no_faster_than_a_fifth_over_the_limit_and_above_it_gentle_braking() {
        let p = SafeSpeedParams::default();
        // a 20 m/s lane: 24 m/s at most
        assert!(limit_accel(20.0, 20.0, &p) > 10.0);
        assert!((limit_accel(23.9, 20.0, &p) - 1.0).abs() < 1e-9, "reaches 24 m/s in the step");
        assert_eq!(limit_accel(30.0, 20.0, &p), -p.free_decel);
    }

    #[test]
    fn behind_a_leader_no_braking_harder_than_the_gap_asks() {
        let p = SafeSpeedParams::default();
        // not closing: comfortable braking at most
        assert_eq!(leader_brake(10.0, 20.0, 12.0, &p), p.comfort_decel);
        // 6 m/s faster, 19 m ahead: 36 / (2 x 18) = 1 m/s² reaches its speed 1 m behind; twice that is under the comfort
        assert_eq!(leader_brake(12.0, 19.0, 6.0, &p), p.comfort_decel);
        // 10 m/s faster, 11 m ahead: 100 / 20 = 5 m/s², twice that
        assert!((leader_brake(15.0, 11.0, 5.0, &p) - 10.0).abs() < 1e-12);
        // within the standing gap: any braking
        assert_eq!(leader_brake(5.0, 0.8, 0.0, &p), f64::INFINITY);
    }

    #[test]
    fn the_gentle_cap_brakes_early_and_gently_for_a_slower_leader() {
        let p = SafeSpeedParams::default();
        // 15 m/s, 40 m behind a standing car: the hard cap lets it on, the gentle one slows it
        assert!(safe_accel(15.0, 40.0, 0.0, &p) > 0.0);
        let gentle = gentle_accel(15.0, 40.0, 0.0, &p);
        assert!(gentle < 0.0 && gentle >= -p.comfort_decel, "{gentle}");
        // much too close: no harder than comfortable (the hard cap takes over)
        assert_eq!(gentle_accel(15.0, 10.0, 0.0, &p), -p.comfort_decel);
        assert!(safe_accel(15.0, 10.0, 0.0, &p) < -p.comfort_decel);
        // at equal speeds, the hard cap's own gap (speed x reaction) is the gentle one's as well
        assert!(gentle_accel(10.0, 10.0 * p.reaction, 10.0, &p).abs() < 1e-9);
    }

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
