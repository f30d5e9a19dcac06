//! The 20-beam lidar of the paper: for each beam, the range to the first
//! oriented bounding box it hits (at most `max_range`) and the range rate,
//! the relative velocity of that vehicle projected on the beam (positive when
//! it moves away).

use std::f64::consts::PI;

use super::FeatureLayout;
use crate::math;
use crate::scene::{Footprint, Scene};

pub const BEAMS: usize = 20;
pub const MAX_RANGE: f64 = 50.0;

/// Ranges and range rates of one ego vehicle's beams. Beam k (k = 1..=20)
/// points -pi + 2*pi*k/20 counter-clockwise from the heading (layout 2, the
/// reference's: beam 10 ahead, 20 behind, 5 right, 15 left); in layout 1 it
/// points 2*pi*k/20 (beam 20 ahead, 10 behind, 5 left, 15 right).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarReading {
    pub range: [f64; BEAMS],
    pub range_rate: [f64; BEAMS],
    /// Whether another vehicle's box overlaps the ego's (found on the way:
    /// the scan visits every neighbour anyway).
    pub overlap: bool,
    /// Whether every box that overlaps the ego's has its centre more than a
    /// quarter of the ego's length behind the ego's (the ego was struck from
    /// behind; false without overlap).
    pub struck_from_behind: bool,
}

/// Angle of beam `b` (0-based: b = k - 1) relative to the heading.
pub fn beam_angle(b: usize, layout: FeatureLayout) -> f64 {
    beam_offset(layout) + 2.0 * PI * (b + 1) as f64 / BEAMS as f64
}

/// The layouts' beams differ by a turn of this much.
fn beam_offset(layout: FeatureLayout) -> f64 {
    match layout {
        FeatureLayout::V1 => 0.0,
        FeatureLayout::V2 => -PI,
    }
}

/// Distance along the ray (origin, unit direction) to the box `f`, or None if
/// the ray misses it. A ray starting inside the box: 0 in layout 1, the
/// distance to where it leaves the box in layout 2 (the reference's).
pub fn ray_box_distance_in(ox: f64, oy: f64, dx: f64, dy: f64, f: &Footprint, layout: FeatureLayout) -> Option<f64> {
    let (entry, exit) = ray_box_span(ox, oy, dx, dy, f)?;
    Some(match layout {
        FeatureLayout::V2 if entry <= 0.0 => exit,
        _ => entry,
    })
}

/// `ray_box_distance_in` layout 1: a ray starting inside hits at 0.
pub fn ray_box_distance(ox: f64, oy: f64, dx: f64, dy: f64, f: &Footprint) -> Option<f64> {
    ray_box_distance_in(ox, oy, dx, dy, f, FeatureLayout::V1)
}

/// Where the ray enters and leaves the box (distances along it, the entry
/// clamped at 0), or None if it misses.
fn ray_box_span(ox: f64, oy: f64, dx: f64, dy: f64, f: &Footprint) -> Option<(f64, f64)> {
    // Ray in the box frame (box axis-aligned, centred at the origin).
    let (rx, ry) = (ox - f.x, oy - f.y);
    let (px, py) = (rx * f.cos + ry * f.sin, -rx * f.sin + ry * f.cos);
    let (ux, uy) = (dx * f.cos + dy * f.sin, -dx * f.sin + dy * f.cos);
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for (p, u, h) in [(px, ux, f.half_length), (py, uy, f.half_width)] {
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
    Some((t0, t1))
}

/// Scans around vehicle `ego` of the scene. `scratch` is reused between calls.
pub fn scan(scene: &Scene, ego: usize, scratch: &mut Vec<usize>, layout: FeatureLayout) -> LidarReading {
    let mut reading = LidarReading { range: [MAX_RANGE; BEAMS], range_rate: [0.0; BEAMS], overlap: false, struck_from_behind: false };
    let mut hit_ahead_or_beside = false;
    let footprints = scene.footprints();
    let e = &footprints[ego];
    scene.near(e.x, e.y, MAX_RANGE + scene.max_radius(), scratch);
    let step = 2.0 * PI / BEAMS as f64;
    // Beam directions in the world frame, by rotating the fixed beam angles.
    let beams: [(f64, f64); BEAMS] = std::array::from_fn(|b| {
        let (s, c) = math::sin_cos(beam_angle(b, layout));
        (e.cos * c - e.sin * s, e.sin * c + e.cos * s)
    });
    for &i in scratch.iter() {
        if i == ego {
            continue;
        }
        let o = &footprints[i];
        if !e.on_one_level(o) {
            continue;
        }
        let (rx, ry) = (o.x - e.x, o.y - e.y);
        let dist = (rx * rx + ry * ry).sqrt();
        if dist - o.radius > MAX_RANGE {
            continue;
        }
        if dist <= e.radius + o.radius && boxes_overlap(e, o) {
            reading.overlap = true;
            // along the ego's heading, more than a quarter of its length behind its centre
            hit_ahead_or_beside |= rx * e.cos + ry * e.sin >= -0.5 * e.half_length;
        }
        // Only the beams inside the angular span of the other box's bounding
        // circle can hit it; test those exactly. The span is over-estimated
        // (asin(x) <= x * pi / 2, plus the error of the fast atan2).
        let (first, last) = if dist <= o.radius {
            (0, BEAMS as i64 - 1)
        } else {
            let (lx, ly) = (rx * e.cos + ry * e.sin, -rx * e.sin + ry * e.cos);
            // beam b has angle offset + (b + 1) * step
            let centre = fast_atan2(ly, lx) - beam_offset(layout);
            let half = (o.radius / dist) * (0.5 * PI) + 0.01;
            (((centre - half) / step).ceil() as i64 - 1, ((centre + half) / step).floor() as i64 - 1)
        };
        // no part of the box is nearer than its bounding circle: where every
        // beam of the span already hit something that near, it can change none
        let nearest = dist - o.radius;
        if (first..=last).all(|b| reading.range[b.rem_euclid(BEAMS as i64) as usize] <= nearest) {
            continue;
        }
        for b in first..=last {
            let b = b.rem_euclid(BEAMS as i64) as usize;
            let (dx, dy) = beams[b];
            if let Some(t) = ray_box_distance_in(e.x, e.y, dx, dy, o, layout) {
                if t < reading.range[b] {
                    reading.range[b] = t;
                    reading.range_rate[b] = (o.vx - e.vx) * dx + (o.vy - e.vy) * dy;
                }
            }
        }
    }
    reading.struck_from_behind = reading.overlap && !hit_ahead_or_beside;
    reading
}

/// atan2 within 0.005 rad, several times cheaper than the libm one; the lidar
/// only needs it to pick candidate beams.
fn fast_atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let (z, swapped) = if ay > ax { (ax / ay, true) } else { (ay / ax, false) };
    let mut a = z * (0.25 * PI + 0.273 * (1.0 - z));
    if swapped {
        a = 0.5 * PI - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 {
        -a
    } else {
        a
    }
}

/// Whether two oriented boxes overlap (separating-axis test).
pub fn boxes_overlap(a: &Footprint, b: &Footprint) -> bool {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    if dx * dx + dy * dy > (a.radius + b.radius).powi(2) {
        return false;
    }
    let axes = |f: &Footprint| [(f.cos, f.sin, f.half_length), (-f.sin, f.cos, f.half_width)];
    let (aa, ba) = (axes(a), axes(b));
    let extent = |axes: &[(f64, f64, f64); 2], ux: f64, uy: f64| axes.iter().map(|&(ax, ay, h)| h * (ax * ux + ay * uy).abs()).sum::<f64>();
    aa.iter().chain(ba.iter()).all(|&(ux, uy, _)| (dx * ux + dy * uy).abs() <= extent(&aa, ux, uy) + extent(&ba, ux, uy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::{car, road};
    use approx::assert_abs_diff_eq;

    #[test]
    fn fast_atan2_is_close_everywhere() {
        for k in 0..3600 {
            let a = (k as f64 / 10.0 - 180.0).to_radians();
            let (y, x) = (3.0 * math::sin(a), 3.0 * math::cos(a));
            assert!((fast_atan2(y, x) - math::atan2(y, x)).abs() < 0.005, "{a}");
        }
    }

    #[test]
    fn box_overlap_cases() {
        let f = |x, y, h| Footprint::of(&car(1, x, y, h, 0.0));
        let a = f(0.0, 0.0, 0.0);
        assert!(boxes_overlap(&a, &f(3.9, 0.0, 0.0)));
        assert!(!boxes_overlap(&a, &f(4.1, 0.0, 0.0)));
        assert!(!boxes_overlap(&a, &f(0.0, 2.1, 0.0)));
        // rotated 45 degrees: its corner reaches 2.12 m along x from its centre
        assert!(boxes_overlap(&a, &f(4.0, 0.0, std::f64::consts::FRAC_PI_4)));
        assert!(!boxes_overlap(&a, &f(4.2 + 2.0f64.sqrt() * 1.5, 0.0, std::f64::consts::FRAC_PI_4)));
    }

    #[test]
    fn ray_hits_an_axis_aligned_box() {
        let v = Footprint::of(&car(1, 10.0, 0.0, 0.0, 0.0)); // 4 x 2 box centred at (10, 0)
        assert_abs_diff_eq!(ray_box_distance(0.0, 0.0, 1.0, 0.0, &v).unwrap(), 8.0, epsilon = 1e-12);
        assert!(ray_box_distance(0.0, 0.0, -1.0, 0.0, &v).is_none());
        assert!(ray_box_distance(0.0, 2.0, 1.0, 0.0, &v).is_none());
        // starting inside: distance 0
        assert_abs_diff_eq!(ray_box_distance(10.5, 0.2, 0.0, 1.0, &v).unwrap(), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn ray_hits_a_rotated_box() {
        // box rotated 90 degrees: 2 m along x, 4 m along y
        let v = Footprint::of(&car(1, 10.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0));
        assert_abs_diff_eq!(ray_box_distance(0.0, 0.0, 1.0, 0.0, &v).unwrap(), 9.0, epsilon = 1e-12);
        assert!(ray_box_distance(0.0, 2.5, 1.0, 0.0, &v).is_none());
        assert_abs_diff_eq!(ray_box_distance(0.0, 1.9, 1.0, 0.0, &v).unwrap(), 9.0, epsilon = 1e-12);
    }

    /// The ego at (20, 0) heading +x at 10 m/s; one car 15 m ahead at 6 m/s,
    /// one 10 m behind at 12 m/s, one directly to the left (3.5 m) at 10 m/s.
    fn ego_with_three_around() -> Scene {
        let cars = vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 35.0, 0.0, 0.0, 6.0), car(2, 10.0, 0.0, 0.0, 12.0), car(3, 20.0, 3.5, 0.0, 10.0)];
        Scene::new(0.0, cars, &road())
    }

    #[test]
    fn beams_see_hand_placed_vehicles() {
        let scene = ego_with_three_around();
        let r = scan(&scene, 0, &mut Vec::new(), FeatureLayout::V1);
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
        assert_abs_diff_eq!(r.range[3], 2.5 / math::sin(72f64.to_radians()), epsilon = 1e-9);
        // beam 1 (index 0, 18 degrees left) passes beside the leader and above the left car
        assert_abs_diff_eq!(r.range[0], MAX_RANGE, epsilon = 1e-12);
    }

    /// In both layouts, with and without a car overlapping the ego (a ray from inside).
    #[test]
    fn lidar_matches_a_brute_force_scan_of_every_vehicle() {
        let road = road();
        let mut states = vec![car(0, 50.0, 1.0, 0.1, 10.0)];
        for i in 1..40 {
            let x = 5.0 * i as f64;
            let y = if i % 3 == 0 { 3.5 } else { -0.3 * (i % 2) as f64 };
            states.push(car(i, x + 0.7, y, 0.05 * (i % 5) as f64 - 0.1, 8.0 + (i % 4) as f64));
        }
        let apart: Vec<_> = states.iter().copied().filter(|s| s.key.0 == 0 || math::hypot(s.x - 50.0, s.y - 1.0) > 3.0).collect();
        for (states, layout) in [(apart, FeatureLayout::V1), (states.clone(), FeatureLayout::V1), (states, FeatureLayout::V2)] {
            let scene = Scene::new(0.0, states.clone(), &road);
            let r = scan(&scene, 0, &mut Vec::new(), layout);
            let e = states[0];
            for b in 0..BEAMS {
                let a = e.heading + beam_angle(b, layout);
                let best = states[1..]
                    .iter()
                    .filter_map(|o| ray_box_distance_in(e.x, e.y, math::cos(a), math::sin(a), &Footprint::of(o), layout))
                    .fold(MAX_RANGE, f64::min);
                assert_abs_diff_eq!(r.range[b], best, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn layout_2_beams_are_the_references() {
        let scene = ego_with_three_around();
        let r = scan(&scene, 0, &mut Vec::new(), FeatureLayout::V2);
        // beam 10 (index 9) straight ahead, beam 20 (index 19) straight behind
        assert_abs_diff_eq!(r.range[9], 13.0, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range_rate[9], -4.0, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range[19], 8.0, epsilon = 1e-9);
        // beam 15 (index 14) to the left, beam 5 (index 4) to the right (nothing there)
        assert_abs_diff_eq!(r.range[14], 2.5, epsilon = 1e-9);
        assert_abs_diff_eq!(r.range[4], MAX_RANGE, epsilon = 1e-12);
        assert_abs_diff_eq!(r.range_rate[4], 0.0, epsilon = 1e-12);
        // the layouts differ by half a turn: beam b of one is beam b + 10 of the other
        let v1 = scan(&scene, 0, &mut Vec::new(), FeatureLayout::V1);
        for b in 0..BEAMS {
            assert_abs_diff_eq!(r.range[b], v1.range[(b + 10) % BEAMS], epsilon = 1e-9);
        }
    }

    #[test]
    fn layout_2_a_ray_from_inside_a_box_measures_to_where_it_leaves() {
        let v = Footprint::of(&car(1, 10.0, 0.0, 0.0, 0.0)); // 4 x 2 box centred at (10, 0)
        // from (10.5, 0.2) upwards: leaves the box at y = 1
        assert_abs_diff_eq!(ray_box_distance_in(10.5, 0.2, 0.0, 1.0, &v, FeatureLayout::V2).unwrap(), 0.8, epsilon = 1e-12);
        assert_abs_diff_eq!(ray_box_distance_in(10.5, 0.2, 0.0, 1.0, &v, FeatureLayout::V1).unwrap(), 0.0, epsilon = 1e-12);
        // from outside both layouts agree
        assert_abs_diff_eq!(ray_box_distance_in(0.0, 0.0, 1.0, 0.0, &v, FeatureLayout::V2).unwrap(), 8.0, epsilon = 1e-12);
        // in a scene: two overlapping cars read each other's far side
        let road = road();
        let scene = Scene::new(0.0, vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 22.0, 0.0, 0.0, 10.0)], &road);
        let r = scan(&scene, 0, &mut Vec::new(), FeatureLayout::V2);
        assert!(r.overlap);
        // ahead (beam 10): the other's rear is at 20 m, inside the ego's box: it leaves at 24
        assert_abs_diff_eq!(r.range[9], 4.0, epsilon = 1e-9);
    }

    #[test]
    fn a_car_is_struck_from_behind_only_when_every_box_it_overlaps_is_behind_it() {
        let road = road();
        let struck = |others: &[(f64, f64)]| {
            let mut cars = vec![car(0, 20.0, 0.0, 0.0, 10.0)];
            cars.extend(others.iter().enumerate().map(|(k, &(x, y))| car(k as i32 + 1, x, y, 0.0, 10.0)));
            let scene = Scene::new(0.0, cars, &road);
            let r = scan(&scene, 0, &mut Vec::new(), FeatureLayout::V1);
            let other = scan(&scene, 1, &mut Vec::new(), FeatureLayout::V1);
            (r.overlap, r.struck_from_behind, other.struck_from_behind)
        };
        // 4 m cars: one 3 m behind overlaps the ego's rear (it hit a car ahead)
        assert_eq!(struck(&[(17.0, 0.0)]), (true, true, false));
        // the ego's front in another's rear (that one is struck), a car beside it, no overlap at all
        assert_eq!(struck(&[(23.0, 0.0)]), (true, false, true));
        assert_eq!(struck(&[(20.5, 1.5)]), (true, false, false));
        assert_eq!(struck(&[(12.0, 0.0)]), (false, false, false));
        // struck from behind and touching a car beside: not struck alone
        assert_eq!(struck(&[(17.0, 0.0), (20.5, 1.5)]).1, false);
    }

}
