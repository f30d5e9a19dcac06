//! A model-based smoother for one vehicle track: an extended Kalman filter
//! run forward over the measured front-bumper positions, then a
//! Rauch-Tung-Striebel pass backward, so that every estimate uses the whole
//! track (no lag, and no edge spikes at the track's ends).
//!
//! The motion model is the project's unicycle: the centre moves along its
//! heading, x' = v cos(th), y' = v sin(th); the heading turns with the path's
//! curvature, th' = v k; the speed with the acceleration, v' = a; and the
//! acceleration and the curvature drift as random walks (white jerk, white
//! change of curvature). Turning through the curvature rather than a free
//! turn rate is what keeps a stopped car's heading still: at v = 0 nothing
//! turns it. Cars do not reverse (see `keep_forward`).
//!
//! The measurement model: what is measured is the front bumper, `front` m
//! ahead of the centre along the heading (NGSIM's positions are front
//! centres), plus independent Gaussian noise of `position_sigma` per axis,
//! plus (when `sideways_sigma` is above 0) a sideways error of the tracker
//! that wanders with correlation time `sideways_seconds`, a state of its own.
//! Modelling the offset matters in a turn: the front swings out, so its path
//! leads the centre's by front x turn rate / speed, 0.045 rad in a lane
//! change at 5 m/s. A position that the jump repair filled in (a hole) is no
//! measurement at all, and one whose innovation is beyond `gate` standard
//! deviations is rejected (counted): a spike the repair missed cannot bend
//! the track.
//!
//! Two passes: a lane change is sharper than straight driving, so where the
//! first pass leaves the positions on one side of the track for a second (a
//! bias noise does not make), the second pass lets the path bend faster
//! there (`manoeuvres`).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

use super::smoothing::SmoothState;
use crate::angle::wrap_angle;
use crate::math;

/// The smoother's noise model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtsParams {
    /// Standard deviation of a measured position, per axis, m.
    pub position_sigma: f64,
    /// Spectral density of the jerk, m^2/s^5: how fast the acceleration may change.
    pub jerk_density: f64,
    /// Spectral density of the change of the turn rate, rad^2/s^3: how fast a
    /// turn may start or end. The model's curvature drifts with this divided by
    /// the squared speed (floored at `SLOW`), so that a lane change at 5 m/s
    /// turns as fast as one at 30 m/s.
    pub turn_density: f64,
    /// Innovations beyond this many standard deviations are outliers, not measurements.
    pub gate: f64,
    /// Standard deviation of the tracker's slowly wandering sideways error, m
    /// (0: the errors are white). Video tracking places a car's box a little
    /// to one side for a while; modelled as a state of its own, that error is
    /// not read as the car turning.
    pub sideways_sigma: f64,
    /// Correlation time of that error, s (a first-order Gauss-Markov process).
    pub sideways_seconds: f64,
}

impl Default for RtsParams {
    /// Tuned on generated data (seed 3) and validated on another seed (see the README).
    fn default() -> Self {
        RtsParams { position_sigma: 0.25, jerk_density: 0.3, turn_density: 0.00025, gate: 5.0, sideways_sigma: 0.0, sideways_seconds: 1.0 }
    }
}

impl RtsParams {
    /// Every number finite and in its range; the error names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            ("position sigma", self.position_sigma, "m"),
            ("jerk density", self.jerk_density, "m^2/s^5"),
            ("turn density", self.turn_density, "rad^2/s^3"),
            ("gate", self.gate, "standard deviations"),
            ("sideways error's correlation time", self.sideways_seconds, "s"),
        ];
        for (name, v, unit) in checks {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("the smoother's {name} is {v} {unit}: it must be a finite number above 0"));
            }
        }
        if !(self.sideways_sigma.is_finite() && self.sideways_sigma >= 0.0) {
            return Err(format!("the smoother's sideways error is {} m: it must be a finite number, 0 or more", self.sideways_sigma));
        }
        Ok(())
    }
}

/// Indices into the state vector.
const X: usize = 0;
const Y: usize = 1;
const TH: usize = 2;
const V: usize = 3;
const A: usize = 4;
const K: usize = 5;
/// The measurement's sideways error (to the left of the heading), m.
const B: usize = 6;
/// State size.
const N: usize = 7;
type Vector7 = SVector<f64, N>;
type Matrix7 = SMatrix<f64, N, N>;
type Matrix2x7 = SMatrix<f64, 2, N>;
/// The sideways error's spread when the measurements are taken as white
/// (`sideways_sigma` 0): small enough to change nothing, large enough that
/// the covariances stay invertible.
const WHITE: f64 = 1e-3;
/// Below this speed (m/s) the curvature's drift stops growing: a crawling
/// car's path may bend, but not without bound.
const SLOW: f64 = 2.0;
/// At most this many measurements in a row are rejected (a spike lasts a sample or two).
const MAX_REJECTED_IN_A_ROW: usize = 2;
/// Euler substeps per sample, as the project's own dynamics integrates.
const SUBSTEPS: usize = 4;

/// The smoothed track (the centre's states; `accel` and `turn_rate` the
/// model's own, a and v k) and what the filter made of its measurements.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Smoothed {
    pub states: Vec<SmoothState>,
    /// Measurements rejected by the gate.
    pub outliers: usize,
    /// The tracker's sideways error as estimated at each sample, m (left of the heading).
    pub sideways: Vec<f64>,
}

/// One sample's mean and covariance.
type Gaussian = (Vector7, Matrix7);

/// The motion model over `dt`: the predicted mean, the transition's Jacobian
/// and the process noise accumulated over the substeps.
fn predict(m: &Vector7, dt: f64, p: &RtsParams, turn_scale: f64) -> (Vector7, Matrix7, Matrix7) {
    let h = dt / SUBSTEPS as f64;
    let mut noise_step = Matrix7::zeros();
    noise_step[(A, A)] = p.jerk_density * h;
    // the sideways error decays towards 0 and is renewed, keeping its spread
    let decay = math::exp(-h / p.sideways_seconds);
    // where a manoeuvre moves the car sideways (`turn_scale` above 1), the
    // tracker's error is not renewed: the motion is the car's
    noise_step[(B, B)] = sideways_sigma(p).powi(2) * (1.0 - decay * decay) / turn_scale;
    let (mut s, mut phi, mut q) = (*m, Matrix7::identity(), Matrix7::zeros());
    for _ in 0..SUBSTEPS {
        let (th, v, a, k) = (s[TH], s[V], s[A], s[K]);
        noise_step[(K, K)] = turn_scale * p.turn_density / v.abs().max(SLOW).powi(2) * h;
        let (sin, cos) = math::sin_cos(th);
        let mut f = Matrix7::identity();
        f[(X, TH)] = -v * sin * h;
        f[(X, V)] = cos * h;
        f[(Y, TH)] = v * cos * h;
        f[(Y, V)] = sin * h;
        f[(TH, V)] = k * h;
        f[(TH, K)] = v * h;
        f[(V, A)] = h;
        f[(B, B)] = decay;
        s[B] *= decay;
        s[X] += v * cos * h;
        s[Y] += v * sin * h;
        s[TH] += v * k * h;
        s[V] += a * h;
        phi = f * phi;
        q = f * q * f.transpose() + noise_step;
    }
    (s, phi, q)
}

/// The first state: heading and speed from the first 3 m of movement, no
/// acceleration or curvature, all of it uncertain. It starts from the first
/// measurement that lies on the line of the two after it (within 3 m): a
/// track's very first sample has no earlier neighbour for the jump repair to
/// judge it by, and a spike there would turn the start round.
fn initial(points: &[Option<(f64, f64)>], dt: f64, front: f64, p: &RtsParams) -> Gaussian {
    let measured: Vec<(usize, (f64, f64))> = points.iter().enumerate().filter_map(|(i, q)| q.map(|q| (i, q))).collect();
    let on_line = |k: usize| match (measured.get(k), measured.get(k + 1), measured.get(k + 2)) {
        (Some(&(_, a)), Some(&(_, b)), Some(&(_, c))) => math::hypot(a.0 - (2.0 * b.0 - c.0), a.1 - (2.0 * b.1 - c.1)) <= 3.0,
        _ => true,
    };
    let start = (0..measured.len()).find(|&k| on_line(k)).unwrap_or(0);
    let (i0, (x0, y0)) = measured.get(start).copied().unwrap_or((0, (0.0, 0.0)));
    // 3 m is ten times the noise: a heading good to about 0.1 rad
    let far = measured[start.min(measured.len().saturating_sub(1))..].iter().find(|(_, (x, y))| math::hypot(x - x0, y - y0) > 3.0).or(measured.last()).copied();
    let (heading, speed) = match far {
        Some((i, (x, y))) if i > i0 => (math::atan2(y - y0, x - x0), math::hypot(x - x0, y - y0) / ((i - i0) as f64 * dt)),
        _ => (0.0, 0.0),
    };
    // back from the sample it starts at to the track's first
    let back = i0 as f64 * dt * speed + front;
    let mean = Vector7::from([x0 - back * math::cos(heading), y0 - back * math::sin(heading), heading, speed, 0.0, 0.0, 0.0]);
    let sd = Vector7::from([p.position_sigma.max(0.1) * 4.0, p.position_sigma.max(0.1) * 4.0, 0.3, 3.0, 1.5, 0.01, sideways_sigma(p)]);
    (mean, Matrix7::from_diagonal(&sd.component_mul(&sd)))
}

/// The sideways error's spread as the model uses it (see `WHITE`).
fn sideways_sigma(p: &RtsParams) -> f64 {
    p.sideways_sigma.max(WHITE)
}

/// Where the state puts the measured point: the front, shifted sideways by
/// the tracker's error, and the Jacobian of that.
fn measured_point(m: &Vector7, front: f64) -> (Vector2<f64>, Matrix2x7) {
    let (sin, cos) = math::sin_cos(m[TH]);
    let point = Vector2::new(m[X] + front * cos - m[B] * sin, m[Y] + front * sin + m[B] * cos);
    let mut jacobian = Matrix2x7::zeros();
    jacobian[(0, X)] = 1.0;
    jacobian[(1, Y)] = 1.0;
    jacobian[(0, TH)] = -front * sin - m[B] * cos;
    jacobian[(1, TH)] = front * cos - m[B] * sin;
    jacobian[(0, B)] = -sin;
    jacobian[(1, B)] = cos;
    (point, jacobian)
}

/// Cars on a freeway do not reverse. A clearly negative speed means the
/// filter has the heading turned round (driving backwards along th explains
/// the same positions as driving forwards along th + pi), and the state is
/// turned round: th + pi, -v, -a, -k, which moves the car exactly alike. A
/// speed a little below zero (noise at a stop) is observed to be zero: a
/// measurement of the speed, so that position and acceleration follow
/// through their correlations (setting the mean to zero alone would leave
/// the position where the overshoot put it).
fn keep_forward(m: &mut Vector7, cov: &mut Matrix7) {
    if m[V] >= 0.0 {
        return;
    }
    if m[V] > -TURNED_ROUND {
        let gain = cov.column(V) / (cov[(V, V)] + STOPPED_SIGMA * STOPPED_SIGMA);
        let innovation = -m[V];
        *m += gain * innovation;
        let row = cov.row(V).clone_owned();
        *cov -= gain * row;
        *cov = 0.5 * (*cov + cov.transpose());
        return;
    }
    // turned round, the left is the right: the sideways error changes sign too
    let flip = Matrix7::from_diagonal(&Vector7::from([1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0]));
    *m = flip * *m;
    m[TH] += std::f64::consts::PI;
    *cov = flip * *cov * flip;
}

/// A speed below minus this (m/s) is a heading turned round, not noise.
const TURNED_ROUND: f64 = 1.0;
/// How sure "a car does not reverse" is, as a measurement of its speed, m/s.
const STOPPED_SIGMA: f64 = 0.05;

/// Smooths one track of positions sampled every `dt` seconds; `None` is a
/// sample without a measurement (a repaired hole). Needs at least one
/// measured position to mean anything; an empty track gives no states.
pub fn smooth(points: &[Option<(f64, f64)>], dt: f64, front: f64, p: &RtsParams) -> Smoothed {
    if points.iter().all(Option::is_none) {
        return Smoothed::default();
    }
    let spiky = off_its_neighbours(points, p);
    let first = pass(points, &spiky, dt, front, p, &vec![1.0; points.len()]);
    let boost = manoeuvres(points, &first, front, p);
    if boost.iter().all(|&b| b == 1.0) {
        return first;
    }
    pass(points, &spiky, dt, front, p, &boost)
}

/// Where the first pass did not follow the positions sideways (a lane change
/// sharper than the turn density expects leaves the residuals on one side for
/// a second or more, where noise alternates), the turn density is raised
/// `MANOEUVRE_BOOST` times for the second pass: straight driving keeps its
/// smooth heading, a manoeuvre gets the freedom to turn. (Raising the jerk
/// density alike where residuals lie along the track was tried: more
/// actions outside the box, no better headings.)
fn manoeuvres(points: &[Option<(f64, f64)>], first: &Smoothed, front: f64, p: &RtsParams) -> Vec<f64> {
    let n = points.len();
    // sideways residuals of the front, beyond the tracker's estimated error
    let lateral: Vec<Option<f64>> = points
        .iter()
        .zip(first.states.iter().zip(&first.sideways))
        .map(|(q, (s, error))| {
            let (sin, cos) = math::sin_cos(s.heading);
            q.map(|(x, y)| -(x - s.x - front * cos) * sin + (y - s.y - front * sin) * cos - error)
        })
        .collect();
    let reach = MANOEUVRE_WINDOW;
    let mut boost = vec![1.0; n];
    for i in 0..n {
        let window: Vec<f64> = lateral[i.saturating_sub(reach)..(i + reach + 1).min(n)].iter().flatten().copied().collect();
        if window.len() < reach {
            continue;
        }
        // a bias on one side: the mean residual beyond what noise gives over the window
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        if mean.abs() > MANOEUVRE_BIAS * p.position_sigma / (window.len() as f64).sqrt() {
            for b in &mut boost[i.saturating_sub(reach)..(i + reach + 1).min(n)] {
                *b = MANOEUVRE_BOOST;
            }
        }
    }
    boost
}

/// Half-width of the residual window (samples), the bias (in standard errors
/// of the window's mean) that marks a manoeuvre, and the turn density's boost there.
const MANOEUVRE_WINDOW: usize = 10;
const MANOEUVRE_BIAS: f64 = 2.0;
const MANOEUVRE_BOOST: f64 = 10.0;

/// Whether each measurement lies farther from the midpoint of its measured
/// neighbours than noise puts it (`gate` times the midpoint's spread); an
/// end has one neighbour and is judged against it.
fn off_its_neighbours(points: &[Option<(f64, f64)>], p: &RtsParams) -> Vec<bool> {
    let n = points.len();
    // the distance of a point from the midpoint of two others, in noise: sqrt(1.5) sigma per axis
    let limit = p.gate * p.position_sigma * 1.5f64.sqrt();
    (0..n)
        .map(|i| {
            let Some((x, y)) = points[i] else { return false };
            let before = (0..i).rev().find_map(|k| points[k]);
            let after = (i + 1..n).find_map(|k| points[k]);
            match (before, after) {
                (Some(a), Some(b)) => math::hypot(x - 0.5 * (a.0 + b.0), y - 0.5 * (a.1 + b.1)) > limit,
                (Some(c), None) | (None, Some(c)) => math::hypot(x - c.0, y - c.1) > 2.0 * limit,
                (None, None) => false,
            }
        })
        .collect()
}

/// One forward-backward pass with the turn density scaled per sample.
/// `spiky`: which measurements are off their neighbours (`off_its_neighbours`).
fn pass(points: &[Option<(f64, f64)>], spiky: &[bool], dt: f64, front: f64, p: &RtsParams, turn_scale: &[f64]) -> Smoothed {
    let n = points.len();
    let r = Matrix2::identity() * p.position_sigma * p.position_sigma;
    // forward: filtered states, and each step's prediction and Jacobian
    let mut filtered: Vec<Gaussian> = Vec::with_capacity(n);
    let mut predicted: Vec<Gaussian> = Vec::with_capacity(n);
    let mut jacobians: Vec<Matrix7> = Vec::with_capacity(n);
    let (mut outliers, mut rejected_in_a_row) = (0, 0);
    let (mut m, mut cov) = initial(points, dt, front, p);
    for (i, point) in points.iter().enumerate() {
        if i > 0 {
            let (mp, phi, q) = predict(&m, dt, p, turn_scale[i]);
            cov = phi * cov * phi.transpose() + q;
            m = mp;
            jacobians.push(phi);
        }
        predicted.push((m, cov));
        if let Some((x, y)) = *point {
            let (expected, hm) = measured_point(&m, front);
            let innovation = Vector2::new(x, y) - expected;
            let s = hm * cov * hm.transpose() + r;
            let s_inv = s.try_inverse().unwrap_or_else(Matrix2::zeros);
            // a far measurement is a spike only when it is off its neighbours
            // too: a manoeuvre sharper than the model moves them all, and they
            // must pull the estimate along (and a run of spikes is no spike)
            let far = (innovation.transpose() * s_inv * innovation)[0] > p.gate * p.gate;
            if !(far && spiky[i]) || rejected_in_a_row >= MAX_REJECTED_IN_A_ROW {
                rejected_in_a_row = 0;
                let gain = cov * hm.transpose() * s_inv;
                m += gain * innovation;
                // Joseph form: stays symmetric and positive
                let i_kh = Matrix7::identity() - gain * hm;
                cov = i_kh * cov * i_kh.transpose() + gain * r * gain.transpose();
            } else {
                outliers += 1;
                rejected_in_a_row += 1;
            }
        }
        keep_forward(&mut m, &mut cov);
        filtered.push((m, cov));
    }
    // backward (Rauch-Tung-Striebel)
    let mut smoothed = filtered.clone();
    for i in (0..n - 1).rev() {
        let (mf, pf) = &filtered[i];
        let (mp, pp) = &predicted[i + 1];
        let Some(pp_inv) = pp.try_inverse() else { continue };
        let c = pf * jacobians[i].transpose() * pp_inv;
        let (ms, ps) = smoothed[i + 1];
        smoothed[i] = (mf + c * (ms - mp), pf + c * (ps - pp) * c.transpose());
    }
    let states = smoothed
        .iter()
        .map(|(m, _)| SmoothState { x: m[X], y: m[Y], heading: wrap_angle(m[TH]), speed: m[V].max(0.0), accel: m[A], turn_rate: m[V].max(0.0) * m[K] })
        .collect();
    Smoothed { states, outliers, sideways: smoothed.iter().map(|(m, _)| m[B]).collect() }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A deterministic standard normal sequence (Box-Muller on a LCG).
    pub(super) fn gaussian(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        let mut uniform = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        move || (-2.0 * math::ln(uniform())).sqrt() * math::cos(2.0 * std::f64::consts::PI * uniform())
    }

    #[test]
    fn the_prediction_jacobian_matches_finite_differences() {
        let p = RtsParams::default();
        let p = RtsParams { sideways_sigma: 0.2, ..p };
        let m = Vector7::from([3.0, -2.0, 0.7, 12.0, 0.8, 0.004, 0.1]);
        let (_, phi, _) = predict(&m, 0.1, &p, 1.0);
        for j in 0..N {
            let mut d = Vector7::zeros();
            d[j] = 1e-6;
            let numeric = (predict(&(m + d), 0.1, &p, 1.0).0 - predict(&(m - d), 0.1, &p, 1.0).0) / 2e-6;
            for i in 0..N {
                assert_abs_diff_eq!(phi[(i, j)], numeric[i], epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn the_measurement_jacobian_matches_finite_differences() {
        let m = Vector7::from([3.0, -2.0, 0.7, 12.0, 0.8, 0.004, 0.3]);
        let (_, hm) = measured_point(&m, 2.4);
        for j in 0..N {
            let mut d = Vector7::zeros();
            d[j] = 1e-6;
            let numeric = (measured_point(&(m + d), 2.4).0 - measured_point(&(m - d), 2.4).0) / 2e-6;
            for i in 0..2 {
                assert_abs_diff_eq!(hm[(i, j)], numeric[i], epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn a_noisy_curve_comes_back_with_its_heading_speed_and_turn_rate() {
        // 30 s on a 400 m radius at 15 m/s, accelerating gently: turn rate 0.0375 rad/s
        let (dt, radius, mut noise) = (0.1, 400.0, gaussian(7));
        let truth: Vec<(f64, f64, f64, f64)> = (0..300)
            .map(|i| {
                let t = i as f64 * dt;
                let s = 15.0 * t + 0.05 * t * t;
                let th = s / radius;
                (radius * math::sin(th), radius * (1.0 - math::cos(th)), th, 15.0 + 0.1 * t)
            })
            .collect();
        let points: Vec<_> = truth.iter().map(|&(x, y, _, _)| Some((x + 0.25 * noise(), y + 0.25 * noise()))).collect();
        let out = smooth(&points, dt, 0.0, &RtsParams::default());
        assert_eq!(out.outliers, 0);
        let mut worst_heading: f64 = 0.0;
        for (s, &(_, _, th, v)) in out.states.iter().zip(&truth) {
            worst_heading = worst_heading.max(wrap_angle(s.heading - th).abs());
            assert!((s.speed - v).abs() < 0.4, "{s:?} against {v}");
            assert!((s.turn_rate - v / radius).abs() < 0.02, "{s:?}");
        }
        assert!(worst_heading < 0.02, "{worst_heading}");
    }

    #[test]
    fn a_stopped_car_keeps_its_heading_and_a_spike_is_an_outlier() {
        // drives east at 5 m/s for 2 s, brakes to a stop in 2 s, stands for 8 s,
        // pulls away at 1 m/s^2; noisy front positions 2.4 m ahead of the centre
        let (dt, mut noise) = (0.1, gaussian(3));
        let (mut x, mut v) = (0.0, 5.0);
        let mut points = Vec::new();
        for i in 0..200 {
            points.push(Some((x + 2.4 + 0.25 * noise(), 0.25 * noise())));
            let a = match i {
                20..=39 => -2.5,
                120.. => 1.0,
                _ => 0.0,
            };
            x += v * dt;
            v = (v + a * dt).max(0.0);
        }
        points[80] = Some((x + 2.4, 6.0)); // a 6 m tracking spike while stopped
        let out = smooth(&points, dt, 2.4, &RtsParams::default());
        assert_eq!(out.outliers, 1);
        for s in &out.states {
            assert!(s.heading.abs() < 0.05, "{s:?}");
            // standing, nothing turns it; moving, no more than noise
            assert!(s.turn_rate.abs() < if s.speed < 0.1 { 0.005 } else { 0.03 }, "{s:?}");
        }
        assert!(out.states[80].speed < 0.3, "{:?}", out.states[80]);
        assert!((out.states[80].x - 15.25).abs() < 0.3, "stopped 15.25 m on: {:?}", out.states[80]);
    }

    #[test]
    fn holes_are_bridged_by_the_model() {
        let (dt, mut noise) = (0.1, gaussian(5));
        let mut points: Vec<_> = (0..100).map(|i| Some((10.0 * i as f64 * dt + 0.25 * noise(), 0.25 * noise()))).collect();
        for p in &mut points[40..50] {
            *p = None;
        }
        let out = smooth(&points, dt, 0.0, &RtsParams::default());
        assert_eq!(out.states.len(), 100);
        assert!((out.states[45].x - 45.0 * 10.0 * dt).abs() < 0.3, "{:?}", out.states[45]);
        assert!((out.states[45].speed - 10.0).abs() < 0.3);
    }
}
