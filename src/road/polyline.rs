//! A lane centre line as a polyline, and the Frenet projection onto it.

use nalgebra::Vector2;

use super::{wrap_angle, RoadError};

use crate::math;

/// Where a pose lies relative to a lane centre line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrenetPose {
    /// Distance along the centre line from its start (may be < 0 or > length
    /// for a pose before the start or past the end).
    pub s: f64,
    /// Signed lateral offset, positive to the left of the driving direction.
    pub offset: f64,
    /// Pose heading minus lane heading, in (-pi, pi].
    pub heading: f64,
    /// Lane curvature at s, 1/m, positive for a left-hand bend.
    pub curvature: f64,
    /// Lane heading at s (radians CCW from +x).
    pub lane_heading: f64,
}

/// A lane centre line with the per-segment data the projection needs.
///
/// The lane heading turns at each interior vertex over a blend zone of
/// half-width `min(MAX_BLEND, half of each adjacent segment)`, linearly, and
/// the turn is spread uniformly over that zone. A densely sampled arc therefore
/// reads a continuous heading, while a sparse corner (SUMO's straight lanes
/// meeting at a kink) stays a corner instead of smearing its turn over tens of
/// metres. The curvature is the mean over a window of +-`CURVATURE_WINDOW`: SUMO
/// rounds shape coordinates to 0.01 m, which on 5 m segments makes the turn at
/// single vertices noisy by +-50 %; over the window the errors cancel.
#[derive(Debug, Clone)]
pub struct Polyline {
    points: Vec<Vector2<f64>>,
    /// Arc length at each point.
    cumulative: Vec<f64>,
    /// Unit direction, length and heading of each segment.
    directions: Vec<Vector2<f64>>,
    lengths: Vec<f64>,
    headings: Vec<f64>,
    /// Turn at each point (0 at the ends) and the half-width of its blend zone.
    turns: Vec<f64>,
    blends: Vec<f64>,
}

/// Widest half-zone over which a vertex's turn is spread, metres.
const MAX_BLEND: f64 = 5.0;
/// Half-width of the window the curvature is averaged over, metres.
const CURVATURE_WINDOW: f64 = 10.0;

impl Polyline {
    /// Builds a centre line; consecutive duplicate points are dropped. Needs two distinct points.
    pub fn new(points: &[[f64; 2]]) -> Result<Polyline, RoadError> {
        let mut pts: Vec<Vector2<f64>> = Vec::with_capacity(points.len());
        for p in points {
            let v = Vector2::new(p[0], p[1]);
            if !v.x.is_finite() || !v.y.is_finite() {
                return Err(RoadError::BadShape("a shape point is not finite".into()));
            }
            if pts.last().map_or(true, |q: &Vector2<f64>| (v - q).norm() > 1e-9) {
                pts.push(v);
            }
        }
        if pts.len() < 2 {
            return Err(RoadError::BadShape("a lane shape needs two distinct points".into()));
        }
        let n = pts.len();
        let mut directions = Vec::with_capacity(n - 1);
        let mut lengths = Vec::with_capacity(n - 1);
        let mut cumulative = vec![0.0; n];
        for i in 0..n - 1 {
            let d = pts[i + 1] - pts[i];
            let l = d.norm();
            directions.push(d / l);
            lengths.push(l);
            cumulative[i + 1] = cumulative[i] + l;
        }
        let headings: Vec<f64> = directions.iter().map(|d| math::atan2(d.y, d.x)).collect();
        let mut turns = vec![0.0; n];
        let mut blends = vec![0.0; n];
        for i in 1..n - 1 {
            turns[i] = wrap_angle(headings[i] - headings[i - 1]);
            blends[i] = MAX_BLEND.min(0.5 * lengths[i - 1]).min(0.5 * lengths[i]);
        }
        Ok(Polyline { points: pts, cumulative, directions, lengths, headings, turns, blends })
    }

    /// Lane heading at distance t along segment i.
    fn heading_at(&self, i: usize, t: f64) -> f64 {
        let from_end = self.lengths[i] - t;
        let mut heading = self.headings[i];
        // The zone of the vertex at the start of the segment, then the one at its end.
        for (turn, blend, distance, sign) in [(self.turns[i], self.blends[i], t, -1.0), (self.turns[i + 1], self.blends[i + 1], from_end, 1.0)] {
            if blend > 0.0 && distance < blend {
                heading += sign * turn * (blend - distance) / (2.0 * blend);
            }
        }
        wrap_angle(heading)
    }

    /// Mean curvature over [s - W, s + W] (clipped to the line): the turn of
    /// every vertex zone inside the window over the window's length.
    pub fn curvature_at(&self, s: f64) -> f64 {
        let (lo, hi) = ((s - CURVATURE_WINDOW).max(0.0), (s + CURVATURE_WINDOW).min(self.length()));
        if hi - lo < 1e-9 {
            return 0.0;
        }
        let first = self.cumulative.partition_point(|&c| c < lo - MAX_BLEND);
        let mut turn = 0.0;
        for k in first..self.points.len() {
            let c = self.cumulative[k];
            if c > hi + MAX_BLEND {
                break;
            }
            let b = self.blends[k];
            if b <= 0.0 {
                continue;
            }
            let overlap = (hi.min(c + b) - lo.max(c - b)).max(0.0);
            turn += self.turns[k] * overlap / (2.0 * b);
        }
        turn / (hi - lo)
    }

    pub fn length(&self) -> f64 {
        *self.cumulative.last().expect("a polyline has points")
    }

    pub fn points(&self) -> &[Vector2<f64>] {
        &self.points
    }

    pub fn segment_count(&self) -> usize {
        self.lengths.len()
    }

    /// Segment `i` as (start, end).
    pub fn segment(&self, i: usize) -> (Vector2<f64>, Vector2<f64>) {
        (self.points[i], self.points[i + 1])
    }

    /// Projects a pose (x, y, heading) onto the centre line. Poses before the
    /// start or past the end project onto the extension of the end segments.
    pub fn project(&self, x: f64, y: f64, heading: f64) -> FrenetPose {
        let mut pose = self.project_flat(x, y, heading);
        pose.curvature = self.curvature_at(pose.s);
        pose
    }

    /// `project` without the curvature (0): for ranking candidate lanes, where
    /// the curvature of each costs as much as the rest of its projection.
    pub fn project_flat(&self, x: f64, y: f64, heading: f64) -> FrenetPose {
        let q = Vector2::new(x, y);
        let last = self.lengths.len() - 1;
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for (i, (d, &l)) in self.directions.iter().zip(&self.lengths).enumerate() {
            let rel = q - self.points[i];
            let mut t = rel.dot(d);
            if i > 0 {
                t = t.max(0.0);
            }
            if i < last {
                t = t.min(l);
            }
            let dist2 = (rel - d * t).norm_squared();
            if dist2 < best.0 {
                best = (dist2, i, t);
            }
        }
        let (_, i, t) = best;
        let d = self.directions[i];
        let rel = q - self.points[i];
        let offset = d.x * rel.y - d.y * rel.x;
        let lane_heading = self.heading_at(i, t.clamp(0.0, self.lengths[i]));
        FrenetPose { s: self.cumulative[i] + t, offset, heading: wrap_angle(heading - lane_heading), curvature: 0.0, lane_heading }
    }

    /// The part of the line between arc lengths s0 < s1 (clamped to the line):
    /// the points at both ends and every vertex in between.
    pub fn slice(&self, s0: f64, s1: f64) -> Vec<[f64; 2]> {
        let (s0, s1) = (s0.clamp(0.0, self.length()), s1.clamp(0.0, self.length()));
        let (a, _) = self.point_at(s0);
        let (b, _) = self.point_at(s1);
        let mut out = vec![[a.x, a.y]];
        for (p, &c) in self.points.iter().zip(&self.cumulative) {
            if c > s0 + 1e-6 && c < s1 - 1e-6 {
                out.push([p.x, p.y]);
            }
        }
        out.push([b.x, b.y]);
        out
    }

    /// The point and lane heading at arc length s (clamped to the line).
    pub fn point_at(&self, s: f64) -> (Vector2<f64>, f64) {
        let s = s.clamp(0.0, self.length());
        let i = match self.cumulative.binary_search_by(|c| c.partial_cmp(&s).expect("finite")) {
            Ok(i) => i.min(self.lengths.len() - 1),
            Err(i) => (i - 1).min(self.lengths.len() - 1),
        };
        let t = s - self.cumulative[i];
        (self.points[i] + self.directions[i] * t, self.heading_at(i, t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use std::f64::consts::PI;

    #[test]
    fn straight_lane_projection_is_exact() {
        let line = Polyline::new(&[[0.0, 0.0], [100.0, 0.0]]).unwrap();
        let p = line.project(30.0, 1.5, 0.1);
        assert_abs_diff_eq!(p.s, 30.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.offset, 1.5, epsilon = 1e-12);
        assert_abs_diff_eq!(p.heading, 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(p.curvature, 0.0, epsilon = 1e-12);
        // right of the line is negative; before the start extends the first segment
        let p = line.project(-5.0, -2.0, 0.0);
        assert_abs_diff_eq!(p.s, -5.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.offset, -2.0, epsilon = 1e-12);
        let p = line.project(120.0, 0.0, PI);
        assert_abs_diff_eq!(p.s, 120.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.heading.abs(), PI, epsilon = 1e-12);
    }

    #[test]
    fn diagonal_lane_heading_and_offset() {
        let line = Polyline::new(&[[0.0, 0.0], [10.0, 10.0]]).unwrap();
        // a point 1 m to the left of the 45-degree line, halfway along
        let h = PI / 4.0;
        let (x, y) = (5.0 - math::sin(h), 5.0 + math::cos(h));
        let p = line.project(x, y, h);
        assert_abs_diff_eq!(p.s, 50f64.sqrt(), epsilon = 1e-9);
        assert_abs_diff_eq!(p.offset, 1.0, epsilon = 1e-9);
        assert_abs_diff_eq!(p.heading, 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(p.lane_heading, h, epsilon = 1e-9);
    }

    /// An arc of radius 200 m turning left, sampled every degree.
    fn arc(radius: f64) -> Polyline {
        let pts: Vec<[f64; 2]> = (0..=90)
            .map(|k| {
                let a = (k as f64).to_radians();
                [radius * math::sin(a), radius * (1.0 - math::cos(a))]
            })
            .collect();
        Polyline::new(&pts).unwrap()
    }

    #[test]
    fn curved_lane_matches_the_circle() {
        let r = 200.0;
        let line = arc(r);
        // centre of the circle is (0, r). A point at angle 30.5 deg, 2 m outside the arc (to the right).
        let a = 30.5f64.to_radians();
        let rr = r + 2.0;
        let (x, y) = (rr * math::sin(a), r - rr * math::cos(a));
        let tangent = a; // heading of the lane at that angle
        let p = line.project(x, y, tangent + 0.05);
        // chord effects: a 1-degree chord at 200 m deviates by r*(1-cos(0.5 deg)) = 7.6 mm
        assert_abs_diff_eq!(p.offset, -2.0, epsilon = 0.01);
        // arc length of the polyline is slightly shorter than r*a; compare with the chord sum
        let chord_len = 2.0 * r * math::sin(0.5f64.to_radians());
        assert_abs_diff_eq!(p.s, 30.5 * chord_len, epsilon = 0.05);
        assert_abs_diff_eq!(p.heading, 0.05, epsilon = 1e-3);
        assert_abs_diff_eq!(p.curvature, 1.0 / r, epsilon = 1e-5);
        assert_abs_diff_eq!(p.lane_heading, tangent, epsilon = 1e-3);
        // a point inside the bend is to the left
        let rr = r - 1.0;
        let p = line.project(rr * math::sin(a), r - rr * math::cos(a), tangent);
        assert_abs_diff_eq!(p.offset, 1.0, epsilon = 0.01);
    }

    #[test]
    fn right_hand_bend_has_negative_curvature() {
        let pts: Vec<[f64; 2]> = (0..=45)
            .map(|k| {
                let a = (k as f64).to_radians();
                [100.0 * math::sin(a), -100.0 * (1.0 - math::cos(a))]
            })
            .collect();
        let line = Polyline::new(&pts).unwrap();
        let p = line.project(40.0, -8.0, 0.0);
        assert_abs_diff_eq!(p.curvature, -0.01, epsilon = 1e-5);
    }

    #[test]
    fn point_at_walks_the_line() {
        let line = Polyline::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]).unwrap();
        let (p, h) = line.point_at(15.0);
        assert_abs_diff_eq!(p.x, 10.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.y, 5.0, epsilon = 1e-12);
        assert_abs_diff_eq!(h, PI / 2.0, epsilon = 1e-12);
        // the corner's turn is spread over 5 m either side of it
        let (_, h) = line.point_at(9.0);
        assert_abs_diff_eq!(h, PI / 2.0 * 0.4, epsilon = 1e-12);
        // curvature: the turn inside the +-10 m window (clipped to the line) over the window
        let p = line.project(10.5, 1.0, PI / 2.0);
        assert_abs_diff_eq!(p.curvature, (PI / 2.0) / 19.0, epsilon = 1e-12);
        let p = line.project(10.5, 7.0, PI / 2.0);
        assert_abs_diff_eq!(p.curvature, (PI / 2.0) * 0.8 / 13.0, epsilon = 1e-12);
        assert_abs_diff_eq!(line.length(), 20.0, epsilon = 1e-12);
    }

    #[test]
    fn slice_keeps_the_inner_vertices() {
        let line = Polyline::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]]).unwrap();
        assert_eq!(line.slice(5.0, 15.0), vec![[5.0, 0.0], [10.0, 0.0], [10.0, 5.0]]);
        assert_eq!(line.slice(-3.0, 2.0), vec![[0.0, 0.0], [2.0, 0.0]]);
    }

    #[test]
    fn degenerate_shapes_are_refused() {
        assert!(Polyline::new(&[[1.0, 1.0]]).is_err());
        assert!(Polyline::new(&[[1.0, 1.0], [1.0, 1.0]]).is_err());
        assert!(Polyline::new(&[[0.0, 0.0], [f64::NAN, 1.0]]).is_err());
    }
}
