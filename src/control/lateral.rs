//! A lateral envelope around another controller. The learned drivers' own
//! collisions are mostly sideways (drifting into a neighbour, a lane change
//! into an occupied gap) and they leave the road where its curves are tighter
//! than their training road's; the action box turns at most 0.15 rad/s, so a
//! drift started too late cannot be stopped in time. The envelope caps the
//! turn rate toward a side at what still lets the drift stop before the
//! nearest neighbour beside the car or the road edge on that side (turning
//! back at the box's full rate), moves a car already past the road edge's
//! margin (one that lagged in a curve) back out of it instead of on along
//! it, holds the heading within 0.1 rad of the
//! lane's, and keeps the car slow enough in a tight curve that following it
//! leaves a fifth of the turn rate (and of the lateral acceleration a car
//! turns with) for corrections, and turns no harder than the car can steer
//! at its speed (`dynamics::steerable_turn_rate`). Elsewhere the inner
//! controller's action passes unchanged. (IDM's curve law, braking ahead of
//! every curve, was tried in its place: the learned drivers then stopped at
//! the cloverleaf's loop and left the road more; docs/fidelity/experiments.md.)

use super::envelope::{Envelope, Guard};
use crate::dynamics::{steerable_turn_rate, Action, MAX_LATERAL_ACCEL, POLICY_STEP as STEP};
use crate::env::AgentStep;
use crate::features::index::{CURVATURE, HEADING, LIDAR_RANGE, ROAD_EDGE_LEFT, ROAD_EDGE_RIGHT, SPEED};
use crate::features::lidar::{beam_angle, BEAMS, MAX_RANGE};
use crate::features::FeatureLayout;
use crate::math;

/// How far ahead the drift is judged at the commanded acceleration, s.
const SPEED_HORIZON: f64 = 1.0;
/// The largest heading relative to the lane the envelope lets a car take, rad
/// (6 degrees: a lane change at 20 m/s moving sideways at 2 m/s).
const MAX_HEADING: f64 = 0.1;
/// m/s: how fast a car that has come within the margin of the road edge
/// moves back out of it, sideways.
const RETURN_SPEED: f64 = 0.6;
/// The share of the box's turn rate a curve may take at most, the rest kept
/// for correcting a drift.
const CURVE_SHARE: f64 = 0.8;

/// How the envelope judges room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralParams {
    /// The highest turn rate, rad/s (the action box's).
    pub max_turn_rate: f64,
    /// Side clearance kept to a neighbour's box, m.
    pub neighbour_margin: f64,
    /// How far the car's centre may come to the road edge, m (the evaluation
    /// counts off road 0.1 m beyond it).
    pub edge_margin: f64,
    /// A neighbour counts as beside when the beam's hit lies within this much
    /// of the ego's centre along its heading, beyond half its length, m.
    pub beside_reach: f64,
}

impl Default for LateralParams {
    fn default() -> Self {
        LateralParams { max_turn_rate: crate::dynamics::ActionBox::default().turn_rate.1, neighbour_margin: 0.3, edge_margin: 0.3, beside_reach: 2.0 }
    }
}

/// Room to the left and the right, m: how far the ego's side can move before
/// it touches a neighbour's box beside it (from the lidar beams' hits) or its
/// centre comes within the margin of the road edge.
pub fn lateral_room(features: &[f64], layout: FeatureLayout, p: &LateralParams) -> (f64, f64) {
    let (half_length, half_width) = (0.5 * features[3], 0.5 * features[4]);
    let mut left = features[ROAD_EDGE_LEFT] - p.edge_margin;
    let mut right = features[ROAD_EDGE_RIGHT] - p.edge_margin;
    for b in 0..BEAMS {
        let range = features[LIDAR_RANGE + b];
        if range >= MAX_RANGE {
            continue;
        }
        let angle = beam_angle(b, layout);
        let (along, across) = (range * math::cos(angle), range * math::sin(angle));
        if along.abs() > half_length + p.beside_reach {
            continue;
        }
        let gap = across.abs() - half_width - p.neighbour_margin;
        if across > 0.0 {
            left = left.min(gap);
        } else {
            right = right.min(gap);
        }
    }
    (left, right)
}

/// The turn rate range, rad/s, that keeps a car at `speed` (drifting as if at
/// `drift_speed`, at least `speed`) with heading `heading` relative to its
/// lane (curvature `curvature`, both positive to the left) able to stop its
/// drift within `room` on each side after this step, and its heading within
/// `MAX_HEADING` of the lane's; on a side already past its room, back out
/// of it at `RETURN_SPEED` where `back_out` says so, else only not further.
/// Drifting toward a side at heading psi and turning back at `rate` (the box's
/// turn rate, plus or minus what the lane's curve turns), the 0.1 s steps
/// cover at most v psi dt + v psi^2 / (2 rate) more: the largest heading
/// allowed after this step is the root of that bound at the room left.
pub fn turn_rate_limits(speed: f64, drift_speed: f64, heading: f64, curvature: f64, room: (f64, f64), back_out: (bool, bool), max_turn: f64) -> (f64, f64) {
    let curve = speed.max(0.0) * curvature;
    let v = drift_speed.max(speed).max(0.0);
    // turning back, the lane's curve helps or hinders at the speed to come
    let (back_left, back_right) = (max_turn + v * curvature, max_turn - v * curvature);
    let allowed = |room: f64, toward: f64, back_rate: f64, back_out: bool| -> f64 {
        let after_step = room - v * math::sin(toward) * STEP;
        if v < 1e-3 {
            return MAX_HEADING;
        }
        if after_step <= 0.0 {
            // already past the margin: on along it, or where the road edge
            // is that side's limit (a curve it lagged in), back out of it
            return if back_out { -(RETURN_SPEED / v).min(MAX_HEADING) } else { 0.0 };
        }
        let (a, b) = (v / (2.0 * back_rate.max(1e-3)), v * STEP);
        ((-b + (b * b + 4.0 * a * after_step).sqrt()) / (2.0 * a)).min(MAX_HEADING)
    };
    // the relative heading after the step: psi + (omega - v kappa) dt
    let upper = ((allowed(room.0, heading, back_left, back_out.0) - heading) / STEP + curve).clamp(-max_turn, max_turn);
    let lower = ((-allowed(room.1, -heading, back_right, back_out.1) - heading) / STEP + curve).clamp(-max_turn, max_turn);
    if upper < lower {
        // no room either side: hold the middle
        let mid = 0.5 * (upper + lower);
        (mid, mid)
    } else {
        (lower, upper)
    }
}

/// The highest speed in a curve of `curvature` (1/m) that leaves a fifth of
/// the turn rate `max_turn` and of the lateral acceleration a car turns with
/// (`MAX_LATERAL_ACCEL`) for correcting a drift.
pub fn tight_curve_speed(curvature: f64, max_turn: f64) -> f64 {
    let k = curvature.abs().max(1e-9);
    (CURVE_SHARE * max_turn / k).min((CURVE_SHARE * MAX_LATERAL_ACCEL / k).sqrt())
}

/// The lateral envelope around a controller.
pub type Lateral = Envelope<LateralParams>;

impl Guard for LateralParams {
    const PREFIX: &'static str = "lateral";
    fn guard(&self, action: &mut Action, agent: &AgentStep, layout: FeatureLayout) {
        let f = &agent.observation.features;
        let speed = f[SPEED];
        let room = lateral_room(f, layout, self);
        // a car speeding up drifts faster than its speed now says: judge by
        // the speed a second ahead at the commanded acceleration
        let max_accel = crate::dynamics::ActionBox::default().accel.1;
        let drift_speed = speed + action.accel.clamp(0.0, max_accel) * SPEED_HORIZON;
        // past the road edge's margin the car moves back; past a
        // neighbour's it only stops closing (moving away from a replayed car
        // that drifts into it took cars off the road)
        let back_out = (f[ROAD_EDGE_LEFT] < self.edge_margin, f[ROAD_EDGE_RIGHT] < self.edge_margin);
        // no harder than the car can steer (the box allows more when slow or fast)
        let max_turn = self.max_turn_rate.min(steerable_turn_rate(speed));
        let (lower, upper) = turn_rate_limits(speed, drift_speed, f[HEADING], f[CURVATURE], room, back_out, max_turn);
        action.turn_rate = action.turn_rate.clamp(lower, upper).clamp(-max_turn, max_turn);
        // where the lane curves so tightly that following it takes most of the
        // box's turn rate or of the lateral acceleration a car turns with, no
        // turn is left to correct a drift: no faster there
        action.accel = action.accel.min((tight_curve_speed(f[CURVATURE], self.max_turn_rate) - speed) / STEP);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::FEATURE_COUNT;

    /// A 4.5 x 1.8 m car in the middle of a 3.6 m lane with a lane each side.
    fn car_features() -> [f64; FEATURE_COUNT] {
        let mut f = [0.0; FEATURE_COUNT];
        f[3] = 4.5;
        f[4] = 1.8;
        f[SPEED] = 20.0;
        f[ROAD_EDGE_LEFT] = 5.4;
        f[ROAD_EDGE_RIGHT] = 5.4;
        for b in 0..BEAMS {
            f[LIDAR_RANGE + b] = MAX_RANGE;
        }
        f
    }

    #[test]
    fn room_is_the_nearest_of_the_road_edge_and_a_neighbour_beside() {
        let p = LateralParams::default();
        let mut f = car_features();
        let (l, r) = lateral_room(&f, FeatureLayout::V2, &p);
        assert!((l - (5.4 - p.edge_margin)).abs() < 1e-12 && (r - l).abs() < 1e-12, "{l} {r}");
        // layout 2: beam 15 (index 14) points left; a box side 2.5 m to the left
        f[LIDAR_RANGE + 14] = 2.5;
        let (l, r) = lateral_room(&f, FeatureLayout::V2, &p);
        assert!((l - (2.5 - 0.9 - p.neighbour_margin)).abs() < 1e-9, "{l}");
        assert!((r - (5.4 - p.edge_margin)).abs() < 1e-12);
        // a car 30 m ahead (beam 10, index 9) is not beside
        f[LIDAR_RANGE + 9] = 30.0;
        assert_eq!(lateral_room(&f, FeatureLayout::V2, &p), (l, r));
        // in layout 1 the same beam index points right
        let (l1, r1) = lateral_room(&f, FeatureLayout::V1, &p);
        assert!((r1 - (2.5 - 0.9 - p.neighbour_margin)).abs() < 1e-9 && l1 > 5.0, "{l1} {r1}");
    }

    /// Drives the relative-heading model with the limits applied, turning as
    /// hard toward the left as allowed, and returns the largest leftward drift.
    fn drift_when_pushing_left(speed: f64, heading: f64, room: f64, curvature: f64) -> f64 {
        let max_turn = 0.15;
        let (mut psi, mut y, mut most) = (heading, 0.0f64, 0.0f64);
        for _ in 0..600 {
            let (_, upper) = turn_rate_limits(speed, speed, psi, curvature, (room - y, 10.0 + y), (false, false), max_turn);
            y += speed * math::sin(psi) * STEP;
            psi += (upper - speed * curvature) * STEP;
            most = most.max(y);
        }
        most
    }

    #[test]
    fn a_car_pushing_toward_a_side_stops_before_it() {
        for (speed, heading, room) in [(20.0, 0.0, 1.0), (30.0, 0.03, 1.5), (10.0, 0.1, 0.8), (5.0, 0.0, 0.2)] {
            let most = drift_when_pushing_left(speed, heading, room, 0.0);
            // within one step's integration error of the room
            assert!(most <= room + speed * 0.015 * STEP, "v {speed} psi {heading}: drifted {most} into {room}");
            assert!(most > 0.5 * room, "v {speed}: the envelope should let it use its room, drifted {most} of {room}");
        }
        // in a left curve the lane turns toward the drift: the same holds
        let most = drift_when_pushing_left(15.0, 0.02, 1.0, 0.005);
        assert!(most <= 1.0 + 15.0 * 0.015 * STEP, "{most}");
    }

    #[test]
    fn a_car_past_the_margin_moves_back_out_of_it() {
        // parallel to its lane in the cloverleaf's loop (R = 55 m, turning
        // right), 0.4 m past the margin on the outside, pushing outward as
        // hard as allowed: it comes back inside at about RETURN_SPEED
        let (speed, curvature, max_turn) = (6.6, -1.0 / 55.0, 0.15);
        let (mut psi, mut y) = (0.0f64, 0.4f64);
        let mut lowest = y;
        for _ in 0..30 {
            let (_, upper) = turn_rate_limits(speed, speed, psi, curvature, (-y, 10.0 + y), (true, false), max_turn);
            y += speed * math::sin(psi) * STEP;
            psi += (upper - speed * curvature) * STEP;
            lowest = lowest.min(y);
        }
        assert!(lowest < 0.0, "3 s on it is still {lowest} m past the margin");
        // and no faster sideways than RETURN_SPEED (the heading it is let take back)
        assert!(psi.abs() <= (RETURN_SPEED / speed).min(MAX_HEADING) + max_turn * STEP, "{psi}");
        // past a neighbour's margin instead: it only stops closing
        let (_, upper) = turn_rate_limits(speed, speed, 0.0, curvature, (-0.4, 10.0), (false, false), max_turn);
        assert!((upper - speed * curvature).abs() < 1e-12, "{upper}");
    }

    #[test]
    fn a_tight_curve_is_taken_no_faster_than_leaves_room_to_correct() {
        // the cloverleaf's loop, R = 55 m: 0.8 x 0.15 x 55 = 6.6 m/s by the
        // turn rate, sqrt(0.8 x 4 x 55) = 13.3 by the lateral acceleration
        assert!((tight_curve_speed(-1.0 / 55.0, 0.15) - 6.6).abs() < 1e-9);
        // a motorway curve, R = 600 m: the lateral acceleration's 43.8 m/s binds, not 72 m/s
        assert!((tight_curve_speed(1.0 / 600.0, 0.15) - (0.8f64 * 4.0 * 600.0).sqrt()).abs() < 1e-9);
        // straight: no limit to speak of
        assert!(tight_curve_speed(0.0, 0.15) > 1e4);
    }

    #[test]
    fn with_room_on_both_sides_nothing_is_capped() {
        let (lower, upper) = turn_rate_limits(25.0, 25.0, 0.0, 0.0, (3.0, 3.0), (false, false), 0.15);
        assert_eq!((lower, upper), (-0.15, 0.15));
        // no room left at all: turn away as hard as the box allows
        let (lower, upper) = turn_rate_limits(25.0, 25.0, 0.05, 0.0, (-0.1, 3.0), (false, false), 0.15);
        assert_eq!((lower, upper), (-0.15, -0.15));
        // standing still: any turn (a turn without speed moves nothing sideways)
        assert_eq!(turn_rate_limits(0.0, 0.0, 0.0, 0.0, (0.5, 0.5), (false, false), 0.15), (-0.15, 0.15));
        // but a car about to speed up is judged at the speed it will have
        let (_, standing) = turn_rate_limits(0.0, 0.0, 0.05, 0.0, (0.05, 3.0), (false, false), 0.15);
        let (_, starting) = turn_rate_limits(0.0, 4.0, 0.05, 0.0, (0.05, 3.0), (false, false), 0.15);
        assert!(starting < 0.0 && standing == 0.15, "{standing} {starting}");
        // however much room there is, the heading stays within MAX_HEADING of the lane's
        let (lower, upper) = turn_rate_limits(20.0, 20.0, MAX_HEADING, 0.0, (50.0, 50.0), (false, false), 0.15);
        assert!(upper.abs() < 1e-12 && lower == -0.15, "{lower} {upper}");
    }
}
