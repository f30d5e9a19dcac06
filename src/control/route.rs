//! A route envelope around another controller (`route:SPEC`). A learned
//! driver's 66 features show neither its route nor where its lane ends, so
//! on a network with ramps it drives past the end of an acceleration lane
//! (SUMO then puts it on no lane) and misses its exit. Where the road forces
//! a lane change (its lane ends, or its route leaves by another lane, within
//! MOBIL's urgency distance), IDM + MOBIL's strategic change drives the car
//! until it is made; elsewhere the inner controller drives, and no car is let
//! closer to its lane's end than it could still stop at. MOBIL here makes no
//! discretionary changes: the inner's lane choice stays its own, but a change
//! the inner starts into a gap that is not safe (the car would be too fast
//! for its new leader, or its new follower for it: the learned drivers' own
//! collisions on the test networks were mostly these) is steered back. A
//! follower closing in that would run into the car unless it braked (a
//! replayed car does not) has the car speed up out of its way, as far as the
//! road ahead allows (its leader, its lane's end, the limit, the curves).
//! Nor is the inner let drift into a lane that leaves the route sooner than
//! the car could change back (MOBIL's `change_distance`, which grows with
//! the speed and the changes needed).

use super::mobil::IdmMobilController;
use super::{limit_accel, safe_accel, ControlError, Controller, EnvelopeUse, IdmParams, MobilParams, SafeSpeedParams};
use crate::dynamics::{Action, POLICY_STEP as STEP};
use crate::env::AgentStep;
use crate::features::context::{LaneView, Steering};
use crate::features::index::SPEED;
use crate::features::FeatureLayout;
use crate::math;

/// m: how far before a lane's end the front of a car stops at the latest.
const END_MARGIN: f64 = 1.0;
/// s: a drift is judged by where it takes the car this far ahead.
const DRIFT_HORIZON: f64 = 1.5;
/// m/s²: the hardest braking a change the inner chose may ask of the car or
/// its new follower (MOBIL's safe deceleration; a forced change: MOBIL's
/// forced one).
const CHANGE_DECEL: f64 = 2.5;
/// m: the smallest bumper gap a change may leave ahead or behind.
const CHANGE_GAP: f64 = 2.0;
/// m: the gap a follower closing in is to be kept at, at the least.
const REAR_MARGIN: f64 = 0.5;
/// m/s²: the speeding up that gets a car out of a follower's way: at most
/// this, and only when the follower, keeping its speed, needs more than
/// `REAR_TRIGGER` of it (a follower that brakes for the car never asks it;
/// at 0.5 m/s² SUMO's drivers, who brake late, set it off often enough to
/// add jerk and error in reactive traffic).
const REAR_MAX: f64 = 2.0;
const REAR_TRIGGER: f64 = 1.0;

pub struct Route {
    inner: Box<dyn Controller>,
    strategic: IdmMobilController,
    name: String,
    /// How hard a car may brake for its lane's end (the safe-speed model's).
    stop: SafeSpeedParams,
    /// m/s²: what a forced change may ask (MOBIL's `forced_decel`).
    forced_decel: f64,
    /// How close a car speeding up out of a follower's way may come to its
    /// leader: Krauss's safe speed at SUMO's 1 s reaction, a gap it can keep
    /// without braking hard.
    comfort: SafeSpeedParams,
    used: EnvelopeUse,
}

impl Route {
    pub fn new(inner: Box<dyn Controller>, idm: IdmParams, mobil: MobilParams) -> Route {
        let name = format!("route:{}", inner.name());
        // an infinite threshold: no change is ever worth it by choice alone
        let strategic = IdmMobilController::new(idm, MobilParams { threshold: f64::INFINITY, ..mobil });
        let stop = SafeSpeedParams::default();
        Route { inner, strategic, name, stop, forced_decel: mobil.forced_decel, comfort: SafeSpeedParams { reaction: 1.0, ..stop }, used: EnvelopeUse::new("route") }
    }
}

/// The highest acceleration that lets a car at `speed`, `half_length` m from
/// front to centre, still stop `END_MARGIN` m before an end `lane_end` m ahead
/// of its centre.
pub fn lane_end_accel(speed: f64, half_length: f64, lane_end: f64, p: &SafeSpeedParams) -> f64 {
    safe_accel(speed, lane_end - half_length - END_MARGIN, 0.0, p)
}

/// The side (+1 left, -1 right) whose lane marking the car's side crosses
/// within `DRIFT_HORIZON` at its offset and heading relative to its lane, if any.
pub fn drifting_toward(speed: f64, steer: &Steering, lane_width: f64, half_width: f64) -> Option<i32> {
    let ahead = steer.offset + speed.max(0.0) * math::sin(steer.heading) * DRIFT_HORIZON;
    let marking = 0.5 * lane_width - half_width;
    (ahead.abs() > marking).then(|| if ahead > 0.0 { 1 } else { -1 })
}

/// The lowest acceleration for a car at `speed` with a follower at
/// `follower = (gap, speed)` closing in without braking: the one that keeps
/// it `REAR_MARGIN` m away (the speed difference gone before the gap is; at
/// most `REAR_MAX`), where that is over `REAR_TRIGGER`. (Also keeping the
/// car from braking harder than 2.5 m/s² with any follower closing in was
/// tried: at merges it then braked too little for a car coming alongside.)
pub fn rear_accel(speed: f64, follower: Option<(f64, f64)>) -> Option<f64> {
    let (gap, follower_speed) = follower?;
    let closing = follower_speed - speed;
    if closing <= 0.0 {
        return None;
    }
    let room = gap - REAR_MARGIN;
    let needed = if room > 0.0 { closing * closing / (2.0 * room) } else { f64::INFINITY };
    (needed > REAR_TRIGGER).then(|| needed.min(REAR_MAX))
}

/// Whether a car at `speed` may move into `target`: enough gap to its new
/// leader and follower, neither braking harder than `decel` (m/s², positive)
/// for a step to be at its safe speed (Krauss's, as `safe_accel`) behind the
/// other: a change is made only at a speed already about safe for it.
pub fn change_is_safe(speed: f64, target: &LaneView, decel: f64, p: &SafeSpeedParams) -> bool {
    let leader_ok = target.leader.map_or(true, |l| l.gap > CHANGE_GAP && safe_accel(speed, l.gap, l.speed, p) >= -decel);
    let follower_ok = target.follower.map_or(true, |f| f.gap > CHANGE_GAP && safe_accel(f.speed, f.gap, speed, p) >= -decel);
    leader_ok && follower_ok
}

impl Controller for Route {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
        self.strategic.reset(seed);
    }
    fn wants_context(&self) -> bool {
        true
    }
    fn feature_layout(&self) -> FeatureLayout {
        self.inner.feature_layout()
    }
    fn envelopes(&self) -> Vec<EnvelopeUse> {
        std::iter::once(self.used.clone()).chain(self.inner.envelopes()).collect()
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let mut actions = self.inner.act(agents)?;
        let inner = actions.clone();
        // MOBIL keeps its state (a change under way) for every agent, so a
        // forced change it starts is carried through
        let strategic = self.strategic.act(agents)?;
        for ((action, forced), agent) in actions.iter_mut().zip(strategic).zip(agents) {
            let Some(c) = agent.context.as_ref() else { continue };
            let f = &agent.observation.features;
            let speed = f[SPEED];
            // how hard a change may make the car or its new follower brake:
            // MOBIL's safe braking for one the inner chose, its forced braking
            // for one the road forces
            let mut decel = CHANGE_DECEL;
            if self.strategic.change_forced(c, speed) {
                *action = forced;
                decel = self.forced_decel;
            } else {
                if let Some(end) = c.own.lane_end {
                    action.accel = action.accel.min(lane_end_accel(speed, 0.5 * f[3], end, &self.stop));
                }
                // asked to let a car whose lane ends merge in: hold back as MOBIL would
                if self.strategic.is_yielding(agent.key) {
                    action.accel = action.accel.min(forced.accel);
                }
                // where lanes overlap at a diverge and the car is located on
                // the one its route does not take, its features follow that
                // lane: keep to the route's (as MOBIL steers)
                if c.steer.route_lane {
                    action.turn_rate = forced.turn_rate;
                }
            }
            // a follower about to run into the car (one that does not brake:
            // a replayed car), with room ahead: out of its way
            if let Some(mut floor) = rear_accel(speed, c.own.follower.map(|f| (f.gap, f.speed))) {
                if let Some(l) = c.own.leader {
                    floor = floor.min(safe_accel(speed, l.gap - self.stop.min_gap, l.speed, &self.comfort));
                }
                if let Some(end) = c.own.lane_end {
                    floor = floor.min(lane_end_accel(speed, 0.5 * f[3], end, &self.stop));
                }
                floor = floor.min(limit_accel(speed, c.own.speed_limit, &self.stop));
                // nor into a curve faster than it can be taken (IDM's curve law)
                floor = floor.min((self.strategic.idm().curve_speed_ahead(c) - speed) / STEP);
                action.accel = action.accel.max(floor);
            }
            // a drift toward a lane with no safe gap, or one that takes the car
            // off its route sooner than it could change back: back to the own
            // lane's centre
            if let Some(side) = drifting_toward(speed, &c.steer, c.own.width, 0.5 * f[4]) {
                let target = if side > 0 { c.left.as_ref() } else { c.right.as_ref() };
                let leaves_route = |t: &LaneView| t.route_offset.unsigned_abs() > c.own.route_offset.unsigned_abs() && t.route_remaining < self.strategic.change_distance(speed, t.route_offset.unsigned_abs());
                if target.is_some_and(|t| !change_is_safe(speed, t, decel, &self.stop) || leaves_route(t)) {
                    let back = self.strategic.idm().turn_rate(speed, c.steer.offset, c.steer.heading, c.steer.curvature);
                    action.turn_rate = if side > 0 { action.turn_rate.min(back) } else { action.turn_rate.max(back) };
                }
            }
        }
        for (before, after) in inner.iter().zip(&actions) {
            self.used.note(*before, *after);
        }
        Ok(actions)
    }
    // no raw_actions: the inner's raw samples are not what acted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_car_is_let_no_closer_to_its_lane_end_than_it_can_stop_at() {
        let p = SafeSpeedParams::default();
        // far from the end: free to drive on
        assert!(lane_end_accel(20.0, 2.25, 150.0, &p) > 10.0);
        // 20 m/s with 30 m to the end: must brake at once
        assert!(lane_end_accel(20.0, 2.25, 30.0, &p) < -4.0);
        // standing with the front at the margin: not a step further
        assert!(lane_end_accel(0.0, 2.25, 2.25 + END_MARGIN, &p).abs() < 1e-9);
    }

    #[test]
    fn a_car_gets_out_of_the_way_of_a_follower_closing_in() {
        // no follower, or one not closing: nothing
        assert_eq!(rear_accel(10.0, None), None);
        assert_eq!(rear_accel(10.0, Some((5.0, 10.0))), None);
        // 2 m/s faster 4.5 m back: 4 / (2 x 4) = 0.5 m/s² to match it, under the trigger
        assert_eq!(rear_accel(10.0, Some((4.5, 12.0))), None);
        // 3 m/s faster 3 m back: 9 / (2 x 2.5) = 1.8 m/s² matches it 0.5 m apart
        assert!((rear_accel(10.0, Some((3.0, 13.0))).unwrap() - 1.8).abs() < 1e-12);
        // 5 m/s faster 3 m back needs 5 m/s²: at most REAR_MAX
        assert_eq!(rear_accel(10.0, Some((3.0, 15.0))), Some(REAR_MAX));
        // already touching
        assert_eq!(rear_accel(10.0, Some((0.2, 11.0))), Some(REAR_MAX));
    }

    #[test]
    fn a_drift_is_judged_by_where_it_takes_the_car() {
        // a 3.6 m lane, a 1.8 m car: the side crosses the marking beyond 0.9 m off centre
        let steer = |offset: f64, heading: f64| Steering { offset, heading, curvature: 0.0, route_lane: false };
        assert_eq!(drifting_toward(20.0, &steer(0.0, 0.0), 3.6, 0.9), None);
        assert_eq!(drifting_toward(20.0, &steer(0.5, 0.0), 3.6, 0.9), None);
        // 20 m/s heading 0.02 rad left: 0.6 m more in 1.5 s
        assert_eq!(drifting_toward(20.0, &steer(0.5, 0.02), 3.6, 0.9), Some(1));
        assert_eq!(drifting_toward(20.0, &steer(-0.5, -0.02), 3.6, 0.9), Some(-1));
        // standing, a heading moves nothing
        assert_eq!(drifting_toward(0.0, &steer(0.5, 0.05), 3.6, 0.9), None);
    }

    #[test]
    fn a_change_needs_a_gap_the_car_and_its_new_follower_can_keep() {
        use crate::features::context::Neighbour;
        use crate::scene::VehicleKey;
        let p = SafeSpeedParams::default();
        let lane = |leader: Option<(f64, f64)>, follower: Option<(f64, f64)>| LaneView {
            leader: leader.map(|(gap, speed)| Neighbour { key: VehicleKey(1), gap, speed }),
            follower: follower.map(|(gap, speed)| Neighbour { key: VehicleKey(2), gap, speed }),
            ..LaneView::free()
        };
        assert!(change_is_safe(20.0, &lane(None, None), CHANGE_DECEL, &p));
        // 22 m/s into a gap 15 m behind a car at 10 m/s: not safe
        assert!(!change_is_safe(22.0, &lane(Some((15.0, 10.0)), None), CHANGE_DECEL, &p));
        // 40 m behind a car at 20 m/s, a follower 30 m back at 20 m/s: safe
        assert!(change_is_safe(20.0, &lane(Some((40.0, 20.0)), Some((30.0, 20.0))), CHANGE_DECEL, &p));
        // a follower 10 m back closing at 25 m/s on a car at 15 m/s: not safe
        assert!(!change_is_safe(15.0, &lane(None, Some((10.0, 25.0))), CHANGE_DECEL, &p));
        // a forced change may ask more: 40 m behind a car at 15 m/s the safe
        // speed is 22.05 m/s; at 22.4 m/s a step's braking of 3.5 m/s² reaches it
        assert!(!change_is_safe(22.4, &lane(Some((40.0, 15.0)), None), CHANGE_DECEL, &p));
        assert!(change_is_safe(22.4, &lane(Some((40.0, 15.0)), None), 4.5, &p));
        // too close whatever the speeds
        assert!(!change_is_safe(10.0, &lane(Some((1.0, 10.0)), None), CHANGE_DECEL, &p));
    }
}
