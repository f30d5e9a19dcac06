//! Time-derivative features from successive scenes: acceleration, jerk, and
//! global and lane-relative (Frenet) turn and angular rates, by backward
//! differences over the 0.1 s policy step, as the paper's extractor does.
use std::collections::HashMap;

use crate::angle::wrap_angle;
use crate::scene::{Scene, VehicleKey};

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    pub accel: f64,
    pub jerk: f64,
    pub turn_rate: f64,
    pub angular_rate: f64,
    pub frenet_turn_rate: f64,
    pub frenet_angular_rate: f64,
    /// Rate of change of the speed along the lane, v cos(lane-relative heading)
    /// (the reference's acceleration of the vehicle two ahead).
    pub frenet_accel: f64,
}

#[derive(Debug, Clone, Copy)]
struct Track {
    speed: f64,
    heading: f64,
    lane_heading: Option<f64>,
    /// v cos(lane heading), or v off the lanes.
    along_lane: f64,
    kin: Kinematics,
    /// Whether the turn rates above come from a difference (not the first sight).
    has_rates: bool,
    seen_at: u64,
}

/// Remembers the previous state of every vehicle so that derivatives can be
/// taken; vehicles that left the scene are forgotten.
#[derive(Debug, Clone)]
pub struct MotionTracker {
    dt: f64,
    tracks: HashMap<VehicleKey, Track>,
    generation: u64,
}

impl MotionTracker {
    /// `dt`: time between the scenes given to `update`.
    pub fn new(dt: f64) -> MotionTracker {
        MotionTracker { dt, tracks: HashMap::new(), generation: 0 }
    }

    /// Kinematics of every vehicle of `scene`, in scene order. A vehicle seen
    /// for the first time gets the simulator's acceleration and zero rates.
    pub fn update(&mut self, scene: &Scene) -> Vec<Kinematics> {
        self.generation += 1;
        let dt = self.dt;
        let out: Vec<Kinematics> = scene
            .vehicles()
            .iter()
            .map(|v| {
                let s = &v.state;
                let lane_heading = v.position.map(|p| p.frenet.heading);
                let along_lane = s.speed * lane_heading.map_or(1.0, f64::cos);
                let kin = match self.tracks.get(&s.key) {
                    None => Kinematics { accel: s.accel, frenet_accel: s.accel, ..Kinematics::default() },
                    Some(prev) => {
                        let accel = (s.speed - prev.speed) / dt;
                        let turn_rate = wrap_angle(s.heading - prev.heading) / dt;
                        let frenet_turn_rate = match (lane_heading, prev.lane_heading) {
                            (Some(h), Some(p)) => wrap_angle(h - p) / dt,
                            _ => 0.0,
                        };
                        let (angular_rate, frenet_angular_rate) = if prev.has_rates {
                            ((turn_rate - prev.kin.turn_rate) / dt, (frenet_turn_rate - prev.kin.frenet_turn_rate) / dt)
                        } else {
                            (0.0, 0.0)
                        };
                        let frenet_accel = (along_lane - prev.along_lane) / dt;
                        Kinematics { accel, jerk: (accel - prev.kin.accel) / dt, turn_rate, angular_rate, frenet_turn_rate, frenet_angular_rate, frenet_accel }
                    }
                };
                let has_rates = self.tracks.contains_key(&s.key);
                self.tracks.insert(
                    s.key,
                    Track { speed: s.speed, heading: s.heading, lane_heading, along_lane, kin, has_rates, seen_at: self.generation },
                );
                kin
            })
            .collect();
        let generation = self.generation;
        self.tracks.retain(|_, t| t.seen_at == generation);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::{car, road};
    use approx::assert_abs_diff_eq;

    #[test]
    fn derivatives_by_backward_differences() {
        let road = road();
        let mut tracker = MotionTracker::new(0.1);
        let mut first = car(0, 10.0, 0.0, 0.0, 10.0);
        first.accel = 0.7;
        let k0 = tracker.update(&Scene::new(0.0, vec![first], &road));
        assert_abs_diff_eq!(k0[0].accel, 0.7);
        assert_eq!(k0[0].turn_rate, 0.0);
        let k1 = tracker.update(&Scene::new(0.1, vec![car(0, 11.0, 0.0, 0.01, 10.2)], &road));
        assert_abs_diff_eq!(k1[0].accel, 2.0, epsilon = 1e-9);
        assert_abs_diff_eq!(k1[0].jerk, 13.0, epsilon = 1e-9);
        assert_abs_diff_eq!(k1[0].turn_rate, 0.1, epsilon = 1e-9);
        assert_abs_diff_eq!(k1[0].frenet_turn_rate, 0.1, epsilon = 1e-9);
        assert_eq!(k1[0].angular_rate, 0.0);
        let k2 = tracker.update(&Scene::new(0.2, vec![car(0, 12.0, 0.0, 0.03, 10.3)], &road));
        assert_abs_diff_eq!(k2[0].accel, 1.0, epsilon = 1e-9);
        assert_abs_diff_eq!(k2[0].jerk, -10.0, epsilon = 1e-9);
        assert_abs_diff_eq!(k2[0].turn_rate, 0.2, epsilon = 1e-9);
        assert_abs_diff_eq!(k2[0].angular_rate, 1.0, epsilon = 1e-9);
        // a vehicle that leaves and comes back starts afresh
        tracker.update(&Scene::new(0.3, vec![], &road));
        let k4 = tracker.update(&Scene::new(0.4, vec![car(0, 14.0, 0.0, 0.5, 3.0)], &road));
        assert_eq!(k4[0].turn_rate, 0.0);
    }
}
