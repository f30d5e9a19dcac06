//! From noisy front-centre positions to a smooth vehicle state.
//!
//! Two smoothers. The default, [`Smoother::Rts`], estimates position,
//! heading, speed, acceleration and turn rate jointly with a car's motion
//! model, forward and backward over the whole track (see `rts.rs`). The
//! other, [`Smoother::Sema`], is the symmetric exponential moving average of
//! Thiemann, Treiber and Kesting (2008), window 0.5 s, the method published
//! pipelines use on NGSIM, with speed and heading from central differences
//! of the smoothed path; it is kept for comparison (its headings, and so its
//! turn rates, are mostly noise at low speed).
//!
//! Either way the centre is half a length behind the front along the
//! heading, and the actions (acceleration, turn rate) are forward
//! differences of speed and heading, so that applying the action at step t
//! to the state at t gives the state at t + 1 under the project's dynamics.

use super::rts::{self, RtsParams};
use crate::angle::wrap_angle;
use crate::math;

/// How a track's positions are smoothed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Smoother {
    /// The model-based Rauch-Tung-Striebel smoother.
    Rts(RtsParams),
    /// The symmetric exponential moving average (for comparison).
    Sema,
}

impl Default for Smoother {
    fn default() -> Self {
        Smoother::Rts(RtsParams::default())
    }
}

/// Smoothing window of the sEMA, seconds.
pub const SMOOTHING_WINDOW: f64 = 0.5;
/// Below this displacement per step a vehicle is stopped: its heading is held.
const STOPPED_STEP: f64 = 0.02;

/// Symmetric exponential moving average with kernel width `delta` samples:
/// x~_i = sum_k x_k e^(-|i-k|/delta) / sum_k e^(-|i-k|/delta), over
/// |i - k| <= min(3 delta, i, n - 1 - i) (the window shrinks at the ends, so
/// the first and last samples stay as measured).
pub fn symmetric_ema(values: &[f64], delta: f64) -> Vec<f64> {
    let n = values.len();
    let reach = (3.0 * delta).round() as usize;
    (0..n)
        .map(|i| {
            let d = reach.min(i).min(n - 1 - i);
            let (mut num, mut den) = (0.0, 0.0);
            for k in i - d..=i + d {
                let w = math::exp(-((k as f64 - i as f64).abs()) / delta);
                num += w * values[k];
                den += w;
            }
            num / den
        })
        .collect()
}

/// A vehicle's smoothed state at one sample, in network metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothState {
    /// Centre of the vehicle.
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    /// Forward-difference actions: what takes this state to the next one.
    pub accel: f64,
    pub turn_rate: f64,
}

/// Smoothed states from front positions sampled every `dt` seconds;
/// `measured[i]` false marks a position filled over a hole (the RTS smoother
/// bridges it with the model instead of believing it). Also returns how many
/// measurements the smoother rejected as outliers.
pub fn smooth_track(front_x: &[f64], front_y: &[f64], measured: &[bool], length: f64, dt: f64, smoother: &Smoother) -> (Vec<SmoothState>, usize) {
    match smoother {
        Smoother::Sema => (smooth_trajectory(front_x, front_y, length, dt), 0),
        Smoother::Rts(params) => {
            let points: Vec<Option<(f64, f64)>> = (0..front_x.len()).map(|i| measured.get(i).copied().unwrap_or(true).then_some((front_x[i], front_y[i]))).collect();
            let out = rts::smooth(&points, dt, 0.5 * length, params);
            let states = out.states;
            let n = states.len();
            let track = (0..n)
                .map(|i| {
                    let s = states[i];
                    let (accel, turn_rate) = match states.get(i + 1) {
                        Some(next) => ((next.speed - s.speed) / dt, wrap_angle(next.heading - s.heading) / dt),
                        None => (s.accel, s.turn_rate),
                    };
                    SmoothState { accel, turn_rate, ..s }
                })
                .collect();
            (track, out.outliers)
        }
    }
}

/// Smoothed states from front positions sampled every `dt` seconds, by the sEMA.
pub fn smooth_trajectory(front_x: &[f64], front_y: &[f64], length: f64, dt: f64) -> Vec<SmoothState> {
    let n = front_x.len();
    let delta = SMOOTHING_WINDOW / dt;
    let xs = symmetric_ema(front_x, delta);
    let ys = symmetric_ema(front_y, delta);
    if n == 0 {
        return Vec::new();
    }
    let (mut speeds, mut headings) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let (dx, dy) = (xs[b] - xs[a], ys[b] - ys[a]);
        let span = (b - a) as f64 * dt;
        let dist = math::hypot(dx, dy);
        speeds[i] = if span > 0.0 { dist / span } else { 0.0 };
        headings[i] = if dist > STOPPED_STEP * (b - a) as f64 { math::atan2(dy, dx) } else { f64::NAN };
    }
    // Hold the heading through stops (and fill leading stops from the first move).
    let first = headings.iter().copied().find(|h| h.is_finite()).unwrap_or(0.0);
    let mut last = first;
    for h in &mut headings {
        if h.is_finite() {
            last = *h;
        } else {
            *h = last;
        }
    }
    (0..n)
        .map(|i| {
            let next = (i + 1).min(n - 1);
            let (accel, turn_rate) =
                if next > i { ((speeds[next] - speeds[i]) / dt, wrap_angle(headings[next] - headings[i]) / dt) } else { (0.0, 0.0) };
            let h = headings[i];
            SmoothState {
                x: xs[i] - 0.5 * length * math::cos(h),
                y: ys[i] - 0.5 * length * math::sin(h),
                heading: h,
                speed: speeds[i],
                accel,
                turn_rate,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn sema_keeps_a_line_and_the_ends() {
        let line: Vec<f64> = (0..50).map(|i| 2.0 * i as f64 + 1.0).collect();
        let s = symmetric_ema(&line, 5.0);
        for (a, b) in line.iter().zip(&s) {
            assert_abs_diff_eq!(a, b, epsilon = 1e-9);
        }
    }

    #[test]
    fn sema_reduces_white_noise() {
        // a deterministic pseudo-random +-1 sequence
        let mut state = 12345u64;
        let noise: Vec<f64> = (0..2000)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                if state >> 63 == 0 { 1.0 } else { -1.0 }
            })
            .collect();
        let s = symmetric_ema(&noise, 5.0);
        let rms = (s[20..1980].iter().map(|v| v * v).sum::<f64>() / 1960.0).sqrt();
        assert!(rms < 0.4, "{rms}");
    }

    #[test]
    fn straight_drive_gives_speed_heading_centre_and_actions() {
        // front bumper moving along 45 degrees, accelerating at 1 m/s^2 from 10 m/s
        let dt = 0.1;
        let h = std::f64::consts::FRAC_PI_4;
        let dist: Vec<f64> = (0..100).map(|i| { let t = i as f64 * dt; 10.0 * t + 0.5 * t * t }).collect();
        let fx: Vec<f64> = dist.iter().map(|d| d * math::cos(h)).collect();
        let fy: Vec<f64> = dist.iter().map(|d| d * math::sin(h)).collect();
        let states = smooth_trajectory(&fx, &fy, 4.0, dt);
        let s = states[50];
        assert_abs_diff_eq!(s.heading, h, epsilon = 1e-9);
        assert_abs_diff_eq!(s.speed, 15.0, epsilon = 0.01);
        assert_abs_diff_eq!(s.accel, 1.0, epsilon = 0.01);
        assert_abs_diff_eq!(s.turn_rate, 0.0, epsilon = 1e-9);
        // the centre is 2 m behind the smoothed front (the sEMA of an accelerating
        // vehicle lags its true front by about 0.16 m per m/s^2)
        let (sx, sy) = (symmetric_ema(&fx, 5.0)[50], symmetric_ema(&fy, 5.0)[50]);
        assert_abs_diff_eq!(math::hypot(sx - s.x, sy - s.y), 2.0, epsilon = 1e-9);
        assert!(math::hypot(fx[50] - sx, fy[50] - sy) < 0.2);
    }

    #[test]
    fn heading_is_held_while_stopped() {
        let fx = [0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0];
        let fy = [0.0; 10];
        let states = smooth_trajectory(&fx, &fy, 4.0, 0.1);
        assert!(states.iter().all(|s| s.heading.abs() < 1e-9));
    }
}
