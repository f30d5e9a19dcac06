//! Realism beyond the paper: the distributions of what the controlled cars
//! do (speed, acceleration, jerk, turn rate, time headway, inverse TTC,
//! distance to the road edge, and the collision and off-road indicators),
//! each model's against the log's own, measured on fixed shared bins by the
//! Jensen-Shannon divergence and by KL(log || model) (the paper's code used
//! KL), and a composite realism score in the style of the Waymo Open Sim
//! Agents metrics: per quantity, the likelihood of the logged values under
//! the model's histogram relative to their likelihood under the log's own,
//! exp(-KL(log || model)), in (0, 1] and 1 when the distributions match;
//! combined with the weights of `QUANTITIES` (kinematic 0.2, interactive
//! 0.45, map-based 0.35, as Sim Agents weighs its groups, collisions and
//! off-road heaviest).

use serde::Serialize;

use crate::episode::EpisodeError;
use crate::env::Environment;
use crate::episode::{Observer, Step};
use crate::features::{index, FEATURE_COUNT, TIME_CENSOR};
use crate::math;

/// What kind of realism a quantity measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Group {
    Kinematic,
    Interactive,
    Map,
}

/// One measured quantity: its name, group, weight in the composite, bins
/// (`bins` equal bins on [lo, hi]; values beyond go to the end bins) and how
/// it is read from an observation (None: not defined in that state).
pub struct Quantity {
    pub name: &'static str,
    pub group: Group,
    pub weight: f64,
    pub lo: f64,
    pub hi: f64,
    pub bins: usize,
    pub read: fn(&[f64; FEATURE_COUNT]) -> Option<f64>,
}

const JERK: usize = 9;
const TURN_RATE: usize = 10;

/// The quantities, their bins and weights (the weights add up to 1).
pub const QUANTITIES: [Quantity; 9] = [
    Quantity { name: "speed", group: Group::Kinematic, weight: 0.05, lo: 0.0, hi: 40.0, bins: 40, read: |f| Some(f[index::SPEED]) },
    Quantity { name: "acceleration", group: Group::Kinematic, weight: 0.05, lo: -5.0, hi: 5.0, bins: 40, read: |f| Some(f[index::ACCEL]) },
    Quantity { name: "jerk", group: Group::Kinematic, weight: 0.05, lo: -10.0, hi: 10.0, bins: 40, read: |f| Some(f[JERK]) },
    Quantity { name: "turn_rate", group: Group::Kinematic, weight: 0.05, lo: -0.3, hi: 0.3, bins: 40, read: |f| Some(f[TURN_RATE]) },
    Quantity {
        name: "time_headway",
        group: Group::Interactive,
        weight: 0.1,
        lo: 0.0,
        hi: 10.0,
        bins: 40,
        // defined with a leader (the censored value says there is none)
        read: |f| (f[index::TIMEGAP] < TIME_CENSOR).then_some(f[index::TIMEGAP]),
    },
    Quantity {
        name: "inverse_ttc",
        group: Group::Interactive,
        weight: 0.1,
        lo: 0.0,
        hi: 2.0,
        bins: 40,
        // 0 without a closing leader
        read: |f| Some(if f[index::TTC] >= TIME_CENSOR || f[index::TTC] <= 0.0 { 0.0 } else { 1.0 / f[index::TTC] }),
    },
    Quantity { name: "collision", group: Group::Interactive, weight: 0.25, lo: 0.0, hi: 2.0, bins: 2, read: |f| Some(f[index::IS_COLLIDING]) },
    Quantity {
        name: "road_edge_distance",
        group: Group::Map,
        weight: 0.1,
        lo: -2.0,
        hi: 8.0,
        bins: 40,
        read: |f| Some(f[index::ROAD_EDGE_LEFT].min(f[index::ROAD_EDGE_RIGHT])),
    },
    Quantity {
        name: "off_road",
        group: Group::Map,
        weight: 0.25,
        lo: 0.0,
        hi: 2.0,
        bins: 2,
        read: |f| Some((f[index::ROAD_EDGE_LEFT].min(f[index::ROAD_EDGE_RIGHT]) < crate::features::OFF_ROAD_EDGE) as u8 as f64),
    },
];

/// Counts on a quantity's bins.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<f64>,
}

impl Histogram {
    pub fn new(lo: f64, hi: f64, bins: usize) -> Histogram {
        Histogram { lo, hi, counts: vec![0.0; bins.max(1)] }
    }

    pub fn add(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        let n = self.counts.len();
        let k = ((v - self.lo) / (self.hi - self.lo) * n as f64).floor().clamp(0.0, (n - 1) as f64) as usize;
        self.counts[k] += 1.0;
    }

    pub fn total(&self) -> f64 {
        self.counts.iter().sum()
    }

    /// Probabilities with `pseudo` added to every bin (so that no bin is
    /// impossible: a log-likelihood stays finite).
    fn probabilities(&self, pseudo: f64) -> Vec<f64> {
        let total = self.total() + pseudo * self.counts.len() as f64;
        self.counts.iter().map(|c| if total > 0.0 { (c + pseudo) / total } else { 1.0 / self.counts.len() as f64 }).collect()
    }
}

/// Jensen-Shannon divergence of two histograms on the same bins, base 2: 0
/// for equal distributions, 1 for disjoint ones.
pub fn jensen_shannon(p: &Histogram, q: &Histogram) -> f64 {
    let (p, q) = (p.probabilities(0.0), q.probabilities(0.0));
    let kl = |a: &[f64], m: &[f64]| a.iter().zip(m).filter(|(x, _)| **x > 0.0).map(|(x, y)| x * math::log2(x / y)).sum::<f64>();
    let m: Vec<f64> = p.iter().zip(&q).map(|(a, b)| 0.5 * (a + b)).collect();
    (0.5 * kl(&p, &m) + 0.5 * kl(&q, &m)).max(0.0)
}

/// Pseudo-count per bin for the KL and the likelihood (half a sample: the
/// Jeffreys prior), so that a bin the model never visits costs a finite amount.
pub const PSEUDO_COUNT: f64 = 0.5;

/// KL(p || q) in nats, with `PSEUDO_COUNT` in every bin of both.
pub fn kl_divergence(p: &Histogram, q: &Histogram) -> f64 {
    let (p, q) = (p.probabilities(PSEUDO_COUNT), q.probabilities(PSEUDO_COUNT));
    p.iter().zip(&q).map(|(a, b)| a * math::ln(a / b)).sum::<f64>().max(0.0)
}

/// One quantity of one model against the log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuantityScore {
    pub name: &'static str,
    pub group: Group,
    pub weight: f64,
    pub jensen_shannon: f64,
    pub kl_log_model: f64,
    /// exp(-KL(log || model)): the logged values' likelihood under the model relative to under the log.
    pub likelihood: f64,
    pub samples: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Realism {
    pub quantities: Vec<QuantityScore>,
    /// Weighted mean of the groups' likelihoods.
    pub kinematic: f64,
    pub interactive: f64,
    pub map: f64,
    pub composite: f64,
}

/// Scores a model's histograms (`QUANTITIES` order) against the log's.
pub fn score(model: &[Histogram], log: &[Histogram]) -> Realism {
    let quantities: Vec<QuantityScore> = QUANTITIES
        .iter()
        .zip(model.iter().zip(log))
        .map(|(q, (m, l))| {
            let kl = kl_divergence(l, m);
            QuantityScore { name: q.name, group: q.group, weight: q.weight, jensen_shannon: jensen_shannon(l, m), kl_log_model: kl, likelihood: math::exp(-kl), samples: m.total() as usize }
        })
        .collect();
    let group = |g: Option<Group>| {
        let chosen: Vec<&QuantityScore> = quantities.iter().filter(|q| g.map_or(true, |g| q.group == g)).collect();
        let w: f64 = chosen.iter().map(|q| q.weight).sum();
        chosen.iter().map(|q| q.weight * q.likelihood).sum::<f64>() / w.max(1e-12)
    };
    Realism { kinematic: group(Some(Group::Kinematic)), interactive: group(Some(Group::Interactive)), map: group(Some(Group::Map)), composite: group(None), quantities }
}

/// Fills the histograms of every quantity from the controlled cars' observations after each step.
pub struct Samples {
    pub histograms: Vec<Histogram>,
}

impl Default for Samples {
    fn default() -> Self {
        Samples { histograms: QUANTITIES.iter().map(|q| Histogram::new(q.lo, q.hi, q.bins)).collect() }
    }
}

impl Samples {
    pub fn merge(&mut self, other: &Samples) {
        for (a, b) in self.histograms.iter_mut().zip(&other.histograms) {
            for (x, y) in a.counts.iter_mut().zip(&b.counts) {
                *x += y;
            }
        }
    }
}

impl Observer for Samples {
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        for a in step.result.agents.iter().filter(|a| !a.new && !a.events().left_network) {
            for (q, h) in QUANTITIES.iter().zip(self.histograms.iter_mut()) {
                if let Some(v) = (q.read)(&a.observation.features) {
                    h.add(v);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hist(counts: &[f64]) -> Histogram {
        Histogram { lo: 0.0, hi: counts.len() as f64, counts: counts.to_vec() }
    }

    #[test]
    fn divergences_are_zero_for_equal_samples_and_match_hand_cases() {
        let a = hist(&[10.0, 30.0, 60.0]);
        let b = hist(&[1.0, 3.0, 6.0]);
        assert!(jensen_shannon(&a, &b).abs() < 1e-12);
        assert!(kl_divergence(&a, &a).abs() < 1e-12);
        // disjoint: JS is 1 bit
        assert!((jensen_shannon(&hist(&[1.0, 0.0]), &hist(&[0.0, 1.0])) - 1.0).abs() < 1e-12);
        // p = (1/2, 1/2), q = (1/4, 3/4): JS by hand, m = (3/8, 5/8)
        let (p, q) = (hist(&[2.0, 2.0]), hist(&[1.0, 3.0]));
        let kl2 = |x: [f64; 2], y: [f64; 2]| x[0] * math::log2(x[0] / y[0]) + x[1] * math::log2(x[1] / y[1]);
        let expected = 0.5 * kl2([0.5, 0.5], [0.375, 0.625]) + 0.5 * kl2([0.25, 0.75], [0.375, 0.625]);
        assert!((jensen_shannon(&p, &q) - expected).abs() < 1e-12);
        // KL with the pseudo-counts: p = (2.5/5, 2.5/5), q = (1.5/5, 3.5/5)
        let expected_kl = 0.5 * math::ln(0.5f64 / 0.3) + 0.5 * math::ln(0.5f64 / 0.7);
        assert!((kl_divergence(&p, &q) - expected_kl).abs() < 1e-12);
    }

    #[test]
    fn values_beyond_the_bins_go_to_the_end_bins_and_nan_nowhere() {
        let mut h = Histogram::new(0.0, 10.0, 5);
        for v in [-3.0, 0.0, 1.99, 2.0, 9.99, 10.0, 50.0, f64::NAN] {
            h.add(v);
        }
        assert_eq!(h.counts, vec![3.0, 1.0, 0.0, 0.0, 3.0]);
    }

    #[test]
    fn the_composite_is_one_for_the_log_itself_and_lower_for_another() {
        let mut log = Samples::default();
        let mut other = Samples::default();
        for (k, q) in QUANTITIES.iter().enumerate() {
            for i in 0..100 {
                let x = q.lo + (q.hi - q.lo) * (i as f64 / 100.0);
                log.histograms[k].add(x);
                other.histograms[k].add(q.lo + 0.2 * (x - q.lo));
            }
        }
        let same = score(&log.histograms, &log.histograms);
        assert!((same.composite - 1.0).abs() < 1e-12 && same.quantities.iter().all(|q| q.jensen_shannon < 1e-12), "{same:?}");
        let worse = score(&other.histograms, &log.histograms);
        assert!(worse.composite < 0.9 && worse.kinematic < 1.0 && worse.map < 1.0, "{worse:?}");
        assert!((QUANTITIES.iter().map(|q| q.weight).sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
