//! Actions and vehicle motion: the (acceleration, turn rate) action box and the
//! unicycle model integrated with Euler substeps, as in the paper's simulator.

use crate::math;

/// A controlled vehicle's command for one policy step.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Action {
    /// m/s^2
    pub accel: f64,
    /// rad/s, counter-clockwise positive
    pub turn_rate: f64,
}

/// The box actions are clipped to.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActionBox {
    pub accel: (f64, f64),
    pub turn_rate: (f64, f64),
}

impl Default for ActionBox {
    /// The reference code's box: [-4, 4] m/s^2 x [-0.15, 0.15] rad/s.
    fn default() -> Self {
        ActionBox { accel: (-4.0, 4.0), turn_rate: (-0.15, 0.15) }
    }
}

impl ActionBox {
    /// Clips an action into the box; a non-finite component becomes 0 (so a
    /// broken policy output cannot teleport a vehicle). The environment
    /// refuses or counts non-finite actions before they get here.
    pub fn clip(&self, a: Action) -> Action {
        let c = |v: f64, (lo, hi): (f64, f64)| if v.is_finite() { v.clamp(lo, hi) } else { 0.0 };
        Action { accel: c(a.accel, self.accel), turn_rate: c(a.turn_rate, self.turn_rate) }
    }

    /// Physical action -> policy units ([-1, 1] over the box, clipped).
    pub fn to_unit(&self, a: &Action) -> [f32; 2] {
        let unit = |v: f64, (lo, hi): (f64, f64)| (((2.0 * v - (lo + hi)) / (hi - lo)).clamp(-1.0, 1.0)) as f32;
        [unit(a.accel, self.accel), unit(a.turn_rate, self.turn_rate)]
    }

    /// Policy units -> physical action (clipped to the box).
    pub fn from_unit(&self, u: [f64; 2]) -> Action {
        let phys = |v: f64, (lo, hi): (f64, f64)| lo + (v.clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo);
        Action { accel: phys(u[0], self.accel), turn_rate: phys(u[1], self.turn_rate) }
    }
}

/// A passenger car's wheelbase (m) and its road wheels' largest steering
/// angle (rad, 24 degrees): the tightest turn it makes, L / tan(delta), is
/// about 6 m of radius.
pub const WHEELBASE: f64 = 2.7;
pub const MAX_STEER: f64 = 0.42;
/// m/s²: the most lateral acceleration a driver turns with (tyres hold about
/// 8; drivers on a motorway stay well under half of that).
pub const MAX_LATERAL_ACCEL: f64 = 4.0;

/// The highest turn rate (rad/s, either way) a car at `speed` can steer: the
/// steering angle's curvature limit at low speed, the lateral acceleration's
/// at high speed. (The action box's 0.15 rad/s is what a policy commands; at
/// 0.9 m/s the steering and above 27 m/s the lateral limit is tighter.)
pub fn steerable_turn_rate(speed: f64) -> f64 {
    let speed = speed.max(0.0);
    let curvature = math::tan(MAX_STEER) / WHEELBASE;
    (speed * curvature).min(MAX_LATERAL_ACCEL / speed.max(1e-9))
}

/// m: the bumper gap an emergency stop aims to keep to its leader.
const EMERGENCY_MARGIN: f64 = 0.2;

/// The braking beyond the action box that a car does on its own: where even
/// the box's hardest braking (`box_decel`, m/s², positive) could no longer
/// keep a car at `speed` from running into its leader (`leader`: bumper gap
/// and speed, the leader keeping its speed), it brakes as hard as just
/// reaches the leader's speed `EMERGENCY_MARGIN` m behind it, up to its
/// vType's `emergency_decel`. None where the box's braking is enough, or
/// `accel` brakes as hard already. (A car's brakes are not the policy's box:
/// SUMO's own drivers brake to their emergencyDecel.)
pub fn emergency_accel(accel: f64, speed: f64, leader: Option<(f64, f64)>, box_decel: f64, emergency_decel: f64) -> Option<f64> {
    let (gap, leader_speed) = leader?;
    let closing = speed - leader_speed;
    if closing <= 0.0 || emergency_decel <= box_decel {
        return None;
    }
    let room = gap - EMERGENCY_MARGIN;
    let needed = if room > 0.0 { closing * closing / (2.0 * room) } else { f64::INFINITY };
    if needed <= box_decel {
        return None;
    }
    let brake = -needed.min(emergency_decel);
    (brake < accel).then_some(brake)
}

/// The state the unicycle model integrates: centre position, heading, speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleState {
    pub x: f64,
    pub y: f64,
    /// Radians counter-clockwise from +x.
    pub heading: f64,
    pub speed: f64,
}

/// The paper's substep count per 0.1 s policy step.
pub const SUBSTEPS_PER_POLICY_STEP: usize = 4;
pub const POLICY_STEP: f64 = 0.1;

impl UnicycleState {
    /// Integrates `duration` seconds in `substeps` explicit Euler steps:
    /// x += v cos(th) dt, y += v sin(th) dt, th += w dt, v += a dt, all from the
    /// values at the start of the substep. Speed does not go below zero: SUMO
    /// vehicles cannot reverse, so a braking vehicle stops.
    pub fn advance(self, action: Action, duration: f64, substeps: usize) -> UnicycleState {
        let n = substeps.max(1);
        let dt = duration / n as f64;
        let mut s = self;
        for _ in 0..n {
            let (x, y) = (s.x + s.speed * math::cos(s.heading) * dt, s.y + s.speed * math::sin(s.heading) * dt);
            let heading = crate::angle::wrap_angle(s.heading + action.turn_rate * dt);
            let speed = (s.speed + action.accel * dt).max(0.0);
            s = UnicycleState { x, y, heading, speed };
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn clip_to_the_box() {
        let b = ActionBox::default();
        assert_eq!(b.clip(Action { accel: 9.0, turn_rate: -1.0 }), Action { accel: 4.0, turn_rate: -0.15 });
        assert_eq!(b.clip(Action { accel: f64::NAN, turn_rate: 0.1 }), Action { accel: 0.0, turn_rate: 0.1 });
    }

    #[test]
    fn straight_line_with_constant_acceleration() {
        let s = UnicycleState { x: 0.0, y: 0.0, heading: 0.0, speed: 10.0 };
        let e = s.advance(Action { accel: 2.0, turn_rate: 0.0 }, 0.1, 4);
        // Euler: x = sum over 4 substeps of v_k dt, v_k = 10 + 2 * 0.025 k
        let expected_x: f64 = (0..4).map(|k| (10.0 + 2.0 * 0.025 * k as f64) * 0.025).sum();
        assert_abs_diff_eq!(e.x, expected_x, epsilon = 1e-12);
        assert_abs_diff_eq!(e.speed, 10.2, epsilon = 1e-12);
        assert_abs_diff_eq!(e.y, 0.0);
    }

    #[test]
    fn turning_follows_the_euler_recursion_and_approaches_the_circle() {
        let s = UnicycleState { x: 0.0, y: 0.0, heading: 0.0, speed: 10.0 };
        let a = Action { accel: 0.0, turn_rate: 0.1 };
        // one policy step by hand
        let mut h = 0.0f64;
        let (mut x, mut y) = (0.0, 0.0);
        for _ in 0..4 {
            x += 10.0 * math::cos(h) * 0.025;
            y += 10.0 * math::sin(h) * 0.025;
            h += 0.1 * 0.025;
        }
        let e = s.advance(a, 0.1, 4);
        assert_abs_diff_eq!(e.x, x, epsilon = 1e-12);
        assert_abs_diff_eq!(e.y, y, epsilon = 1e-12);
        assert_abs_diff_eq!(e.heading, 0.01, epsilon = 1e-12);
        // 10 s of steps: close to the exact circle of radius v / w = 100 m
        let mut s2 = s;
        for _ in 0..100 {
            s2 = s2.advance(a, 0.1, 4);
        }
        let (cx, cy) = (100.0 * math::sin(1f64), 100.0 * (1.0 - math::cos(1f64)));
        assert!(math::hypot(s2.x - cx, s2.y - cy) < 0.3, "{s2:?}");
    }

    #[test]
    fn a_car_steers_no_tighter_than_its_wheels_nor_harder_than_its_driver_turns() {
        // standing: no turn; slow: the 6 m radius of full steer
        assert_eq!(steerable_turn_rate(0.0), 0.0);
        let radius = WHEELBASE / math::tan(MAX_STEER);
        assert!((radius - 6.0).abs() < 0.1, "{radius}");
        assert_abs_diff_eq!(steerable_turn_rate(1.0), 1.0 / radius, epsilon = 1e-12);
        // fast: 4 m/s² of lateral acceleration, 0.12 rad/s at 33.3 m/s
        assert_abs_diff_eq!(steerable_turn_rate(100.0 / 3.0), 0.12, epsilon = 1e-12);
        // where the two meet, sqrt(4 x 6) = 4.9 m/s, both give the same
        let v = (MAX_LATERAL_ACCEL * radius).sqrt();
        assert_abs_diff_eq!(v / radius, MAX_LATERAL_ACCEL / v, epsilon = 1e-9);
        assert_abs_diff_eq!(steerable_turn_rate(v), v / radius, epsilon = 1e-9);
    }

    #[test]
    fn a_car_brakes_beyond_the_box_only_where_the_box_cannot_stop_it() {
        let (box_decel, emergency) = (4.0, 9.0);
        // no leader, or one not slower: nothing
        assert_eq!(emergency_accel(1.0, 20.0, None, box_decel, emergency), None);
        assert_eq!(emergency_accel(1.0, 20.0, Some((5.0, 21.0)), box_decel, emergency), None);
        // 10 m/s faster, 20.2 m back: 100 / (2 x 20) = 2.5 m/s², the box suffices
        assert_eq!(emergency_accel(1.0, 20.0, Some((20.2, 10.0)), box_decel, emergency), None);
        // 10 m/s faster, 10.2 m back: 5 m/s² just reaches its speed, whatever the action
        assert!((emergency_accel(1.0, 20.0, Some((10.2, 10.0)), box_decel, emergency).unwrap() + 5.0).abs() < 1e-12);
        assert!((emergency_accel(-4.0, 20.0, Some((10.2, 10.0)), box_decel, emergency).unwrap() + 5.0).abs() < 1e-12);
        // an action braking as hard already is left alone
        assert_eq!(emergency_accel(-6.0, 20.0, Some((10.2, 10.0)), box_decel, emergency), None);
        // hopeless, or already touching: the vehicle's hardest
        assert_eq!(emergency_accel(0.0, 30.0, Some((3.0, 0.0)), box_decel, emergency), Some(-emergency));
        assert_eq!(emergency_accel(0.0, 5.0, Some((0.1, 0.0)), box_decel, emergency), Some(-emergency));
        // a vType that cannot brake harder than the box: nothing to add
        assert_eq!(emergency_accel(0.0, 30.0, Some((3.0, 0.0)), box_decel, 4.0), None);
    }

    #[test]
    fn braking_stops_at_zero_speed() {
        let s = UnicycleState { x: 0.0, y: 0.0, heading: 0.0, speed: 0.1 };
        let e = s.advance(Action { accel: -4.0, turn_rate: 0.0 }, 0.1, 4);
        assert_eq!(e.speed, 0.0);
        assert!(e.x > 0.0 && e.x < 0.01);
    }
}
