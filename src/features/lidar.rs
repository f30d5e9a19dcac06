//! The 20-beam lidar of the paper: for each beam, the range to the first
//! oriented bounding box it hits (at most `max_range`) and the range rate,
//! the relative velocity of that vehicle projected on the beam (positive when
//! it moves away).
use std::f64::consts::PI;

use crate::scene::{Scene, VehicleState};

pub const BEAMS: usize = 20;
pub const MAX_RANGE: f64 = 50.0;

/// Ranges and range rates of one ego vehicle's beams. Beam k (k = 1..=20) points
/// 2*pi*k/20 counter-clockwise from the heading, so the last beam looks straight ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarReading {
    pub range: [f64; BEAMS],
    pub range_rate: [f64; BEAMS],
}

/// Angle of beam `b` (0-based: b = k - 1) relative to the heading.
pub fn beam_angle(b: usize) -> f64 {
    2.0 * PI * (b + 1) as f64 / BEAMS as f64
}

/// Distance along the ray (origin, unit direction) to the oriented box of `v`,
/// or None if the ray misses it. A ray starting inside the box hits at 0.
pub fn ray_box_distance(ox: f64, oy: f64, dx: f64, dy: f64, v: &VehicleState) -> Option<f64> {
    let (c, s) = (v.heading.cos(), v.heading.sin());
    // Ray in the box frame (box axis-aligned, centred at the origin).
    let (rx, ry) = (ox - v.x, oy - v.y);
    let (px, py) = (rx * c + ry * s, -rx * s + ry * c);
    let (ux, uy) = (dx * c + dy * s, -dx * s + dy * c);
    let (hl, hw) = (0.5 * v.length, 0.5 * v.width);
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for (p, u, h) in [(px, ux, hl), (py, uy, hw)] {
        if u.abs() < 1e-12 {
            if p.abs() > h {
                return None;
            }
        } else {
            let a = (-h - p) / u;
            let b = (h - p) / u;
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(lo);
            t1 = t1.min(hi);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// Scans around vehicle `ego` of the scene. `scratch` is reused between calls.
pub fn scan(scene: &Scene, ego: usize, scratch: &mut Vec<usize>) -> LidarReading {
    let mut reading = LidarReading { range: [MAX_RANGE; BEAMS], range_rate: [0.0; BEAMS] };
    let e = &scene.vehicles()[ego].state;
    scene.near(e.x, e.y, MAX_RANGE + scene.max_radius(), scratch);
    let (evx, evy) = (e.speed * e.heading.cos(), e.speed * e.heading.sin());
    let step = 2.0 * PI / BEAMS as f64;
    for &i in scratch.iter() {
        if i == ego {
            continue;
        }
        let o = &scene.vehicles()[i].state;
        let (rx, ry) = (o.x - e.x, o.y - e.y);
        let dist = rx.hypot(ry);
        let radius = o.radius();
        if dist - radius > MAX_RANGE {
            continue;
        }
        // Only the beams inside the angular span of the other box's bounding
        // circle can hit it; test those exactly.
        let (first, last) = if dist <= radius {
            (0, BEAMS as i64 - 1)
        } else {
            let centre = crate::angle::wrap_angle(ry.atan2(rx) - e.heading);
            let half = (radius / dist).asin();
            // beam b has angle (b + 1) * step
            (((centre - half) / step).ceil() as i64 - 1, ((centre + half) / step).floor() as i64 - 1)
        };
        let (ovx, ovy) = (o.speed * o.heading.cos(), o.speed * o.heading.sin());
        for b in first..=last {
            let b = b.rem_euclid(BEAMS as i64) as usize;
            let angle = e.heading + beam_angle(b);
            let (dx, dy) = (angle.cos(), angle.sin());
            if let Some(t) = ray_box_distance(e.x, e.y, dx, dy, o) {
                if t < reading.range[b] {
                    reading.range[b] = t;
                    reading.range_rate[b] = (ovx - evx) * dx + (ovy - evy) * dy;
                }
            }
        }
    }
    reading
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::{car, road};
    use approx::assert_abs_diff_eq;

    #[test]
    fn ray_hits_an_axis_aligned_box() {
        let v = car(1, 10.0, 0.0, 0.0, 0.0); // 4 x 2 box centred at (10, 0)
        assert_abs_diff_eq!(ray_box_distance(0.0, 0.0, 1.0, 0.0, &v).unwrap(), 8.0, epsilon = 1e-12);
        assert!(ray_box_distance(0.0, 0.0, -1.0, 0.0, &v).is_none());
        assert!(ray_box_distance(0.0, 2.0, 1.0, 0.0, &v).is_none());
        // starting inside: distance 0
        assert_abs_diff_eq!(ray_box_distance(10.5, 0.2, 0.0, 1.0, &v).unwrap(), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn ray_hits_a_rotated_box() {
        // box rotated 90 degrees: 2 m along x, 4 m along y
        let v = car(1, 10.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert_abs_diff_eq!(ray_box_distance(0.0, 0.0, 1.0, 0.0, &v).unwrap(), 9.0, epsilon = 1e-12);
        assert!(ray_box_distance(0.0, 2.5, 1.0, 0.0, &v).is_none());
        assert_abs_diff_eq!(ray_box_distance(0.0, 1.9, 1.0, 0.0, &v).unwrap(), 9.0, epsilon = 1e-12);
    }

    #[test]
    fn beams_see_hand_placed_vehicles() {
        let road = road();
        // ego at (20, 0) heading +x at 10 m/s; one car 15 m ahead at 6 m/s,
        // one 10 m behind at 12 m/s, one directly to the left (3.5 m) at 10 m/s
        let scene = Scene::new(
            0.0,
            vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 35.0, 0.0, 0.0, 6.0), car(2, 10.0, 0.0, 0.0, 12.0), car(3, 20.0, 3.5, 0.0, 10.0)],
            &road,
        );
        let r = scan(&scene, 0, &mut Vec::new());
        // beam 20 (index 19) straight ahead: 15 m minus the leader's half length
        assert_abs_diff_eq!(r.range[19], 13.0, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range_rate[19], -4.0, epsilon = 1e-9);
        // beam 10 (index 9) straight behind: 10 m minus half a length; closing at 2 m/s
        assert_abs_diff_eq!(r.range[9], 8.0, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range_rate[9], -2.0, epsilon = 1e-9);
        // beam 5 (index 4) straight left: 3.5 m minus half a width; same speed
        assert_abs_diff_eq!(r.range[4], 2.5, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range_rate[4], 0.0, epsilon = 1e-9);
        // beam 15 (index 14) to the right sees nothing
        assert_abs_diff_eq!(r.range[14], MAX_RANGE, epsilon = 1e-12);
        assert_abs_diff_eq!(r.range_rate[14], 0.0, epsilon = 1e-12);
        // beam 4 (index 3, 72 degrees left): meets the left car's right side (y = 2.5)
        // at x = 20 + 2.5 / tan(72 deg) = 20.8, within its length: range 2.5 / sin(72 deg)
        assert_abs_diff_eq!(r.range[3], 2.5 / 72f64.to_radians().sin(), epsilon = 1e-9);
        // beam 1 (index 0, 18 degrees left) passes beside the leader and above the left car
        assert_abs_diff_eq!(r.range[0], MAX_RANGE, epsilon = 1e-12);
    }

    #[test]
    fn lidar_matches_a_brute_force_scan_of_every_vehicle() {
        let road = road();
        let mut states = vec![car(0, 50.0, 1.0, 0.1, 10.0)];
        for i in 1..40 {
            let x = 5.0 * i as f64;
            let y = if i % 3 == 0 { 3.5 } else { -0.3 * (i % 2) as f64 };
            states.push(car(i, x + 0.7, y, 0.05 * (i % 5) as f64 - 0.1, 8.0 + (i % 4) as f64));
        }
        states.retain(|s| s.key.0 == 0 || (s.x - 50.0).hypot(s.y - 1.0) > 3.0);
        let scene = Scene::new(0.0, states.clone(), &road);
        let r = scan(&scene, 0, &mut Vec::new());
        let e = states[0];
        for b in 0..BEAMS {
            let a = e.heading + beam_angle(b);
            let best = states[1..]
                .iter()
                .filter_map(|o| ray_box_distance(e.x, e.y, a.cos(), a.sin(), o))
                .fold(MAX_RANGE, f64::min);
            assert_abs_diff_eq!(r.range[b], best, epsilon = 1e-9);
        }
    }
}
