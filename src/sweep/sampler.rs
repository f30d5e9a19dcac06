//! The cells of a plan: which model, scenario, parameters and seed each runs.
//! Every sampler draws parameter points in the unit cube (one coordinate per
//! varied parameter) and maps them through the parameters' distributions;
//! a cell's draw depends on the plan and its index alone (for the
//! cross-entropy search: and on the severities of the generations before,
//! which the results file holds), so any cell can be rerun exactly.
//!
//! Cell order: the non-adaptive samplers number cells point-major (every
//! model and scenario on the same point and seed, so that models are
//! compared on the same draws); the cross-entropy search numbers them by
//! generation, then stream (a scenario and model pair, searched on its own),
//! then draw.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::plan::{Parameter, Plan, Sampler, Value};
use crate::math;
use crate::seed::derive;

/// One cell to run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedCell {
    pub index: usize,
    /// The parameter point (with its replicate: every point has `seeds` of them).
    pub point: usize,
    /// The cross-entropy generation (0 for the other samplers).
    pub generation: usize,
    pub model: usize,
    pub scenario: usize,
    pub seed: u64,
    /// The draw in the unit cube, one coordinate per varied parameter.
    pub unit: Vec<f64>,
    pub parameters: Vec<(Parameter, Value)>,
    /// The likelihood ratio of the plan's distribution to the proposal the
    /// point was drawn from (1 but for the cross-entropy search).
    pub weight: f64,
}

/// Streams of the seeds: a point's seed and its draws come from different ones.
const SEED_STREAM: u64 = 0x5eed;
const DRAW_STREAM: u64 = 0xd4a3;

/// Every cell of a grid, random or Halton plan.
pub fn fixed_cells(plan: &Plan) -> Vec<PlannedCell> {
    let points = plan.points().expect("a non-adaptive sampler");
    let grids: Vec<Vec<Value>> = plan.parameters.iter().map(|(_, d)| d.grid().unwrap_or_default()).collect();
    let mut cells = Vec::new();
    for point in 0..points * plan.seeds {
        let geometric = point / plan.seeds;
        let (unit, parameters): (Vec<f64>, Vec<(Parameter, Value)>) = match plan.sampler {
            Sampler::Grid => grid_point(&grids, geometric).into_iter().zip(&plan.parameters).map(|((u, v), (p, _))| (u, (*p, v))).unzip(),
            Sampler::Random { .. } => {
                let mut rng = ChaCha8Rng::seed_from_u64(derive(derive(plan.seed, DRAW_STREAM), geometric as u64));
                let unit: Vec<f64> = plan.parameters.iter().map(|_| rng.gen::<f64>()).collect();
                let params = map(plan, &unit);
                (unit, params)
            }
            Sampler::Halton { .. } => {
                let unit: Vec<f64> = (0..plan.parameters.len()).map(|j| radical_inverse(PRIMES[j], geometric as u64 + 1)).collect();
                let params = map(plan, &unit);
                (unit, params)
            }
            Sampler::CrossEntropy { .. } => unreachable!("adaptive"),
        };
        let seed = derive(derive(plan.seed, SEED_STREAM), point as u64);
        for scenario in 0..plan.scenarios.len() {
            for model in 0..plan.models.len() {
                let index = (point * plan.scenarios.len() + scenario) * plan.models.len() + model;
                cells.push(PlannedCell { index, point, generation: 0, model, scenario, seed, unit: unit.clone(), parameters: parameters.clone(), weight: 1.0 });
            }
        }
    }
    cells
}

fn map(plan: &Plan, unit: &[f64]) -> Vec<(Parameter, Value)> {
    plan.parameters.iter().zip(unit).map(|((p, d), &u)| (*p, d.at(u))).collect()
}

/// The `k`-th combination of the grids (the last parameter varying fastest),
/// with each value's unit coordinate (the middle of its cell).
fn grid_point(grids: &[Vec<Value>], mut k: usize) -> Vec<(f64, Value)> {
    let mut out = vec![(0.0, Value::Bool(false)); grids.len()];
    for (j, g) in grids.iter().enumerate().rev() {
        let i = k % g.len();
        k /= g.len();
        out[j] = ((i as f64 + 0.5) / g.len() as f64, g[i].clone());
    }
    out
}

/// Enough bases for every parameter.
const PRIMES: [u64; 7] = [2, 3, 5, 7, 11, 13, 17];

/// The van der Corput radical inverse of `n` in `base`.
pub fn radical_inverse(base: u64, mut n: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while n > 0 {
        inv += (n % base) as f64 * f;
        n /= base;
        f /= base as f64;
    }
    inv
}

/// The cross-entropy search's proposal for one coordinate: uniform (the
/// plan's own distribution) or a normal truncated to [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Proposal {
    Uniform,
    Normal { mean: f64, sd: f64 },
}

/// The smallest spread a proposal keeps (a collapsed proposal stops searching).
const MIN_SD: f64 = 0.02;

impl Proposal {
    /// The coordinate at uniform `v` and its density under the proposal.
    fn draw(self, v: f64) -> (f64, f64) {
        match self {
            Proposal::Uniform => (v, 1.0),
            Proposal::Normal { mean, sd } => {
                let (a, b) = (normal_cdf(-mean / sd), normal_cdf((1.0 - mean) / sd));
                let z = normal_quantile((a + v * (b - a)).clamp(1e-15, 1.0 - 1e-15));
                let x = (mean + sd * z).clamp(0.0, 1.0);
                (x, self.density(x))
            }
        }
    }

    fn density(self, x: f64) -> f64 {
        match self {
            Proposal::Uniform => 1.0,
            Proposal::Normal { mean, sd } => {
                let z = (x - mean) / sd;
                let mass = normal_cdf((1.0 - mean) / sd) - normal_cdf(-mean / sd);
                math::exp(-0.5 * z * z) / (sd * (2.0 * std::f64::consts::PI).sqrt() * mass.max(1e-300))
            }
        }
    }
}

/// A drawn cross-entropy point: its unit coordinates and likelihood ratio.
fn ce_draw(proposal: &[Proposal], rng: &mut ChaCha8Rng) -> (Vec<f64>, f64) {
    let mut ratio = 1.0;
    let unit = proposal
        .iter()
        .map(|q| {
            let (x, density) = q.draw(rng.gen::<f64>());
            ratio /= density;
            x
        })
        .collect();
    (unit, ratio)
}

/// The next proposal: the elite (the `elite` share of the most severe, at
/// least every failure) of a generation's draws fitted by weighted mean and
/// spread, smoothed with the old one. `draws`: (unit, weight, severity);
/// a severity of 1 or more is a failure.
pub fn ce_update(old: &[Proposal], draws: &[(Vec<f64>, f64, f64)], elite: f64, smoothing: f64) -> Vec<Proposal> {
    if draws.is_empty() {
        return old.to_vec();
    }
    let mut severities: Vec<f64> = draws.iter().map(|d| d.2).collect();
    severities.sort_by(|a, b| b.total_cmp(a));
    let keep = ((elite * draws.len() as f64).ceil() as usize).clamp(1, draws.len());
    let level = severities[keep - 1].min(1.0);
    let elites: Vec<&(Vec<f64>, f64, f64)> = draws.iter().filter(|d| d.2 >= level).collect();
    let total: f64 = elites.iter().map(|d| d.1).sum();
    old.iter()
        .enumerate()
        .map(|(j, q)| {
            let mean = elites.iter().map(|d| d.1 * d.0[j]).sum::<f64>() / total;
            let var = elites.iter().map(|d| d.1 * (d.0[j] - mean).powi(2)).sum::<f64>() / total;
            let (old_mean, old_sd) = match *q {
                // the uniform's own mean and spread
                Proposal::Uniform => (0.5, (1.0f64 / 12.0).sqrt()),
                Proposal::Normal { mean, sd } => (mean, sd),
            };
            Proposal::Normal { mean: smoothing * mean + (1.0 - smoothing) * old_mean, sd: (smoothing * var.sqrt() + (1.0 - smoothing) * old_sd).max(MIN_SD) }
        })
        .collect()
}

/// The cells of cross-entropy generation `generation` of the streams
/// `wanted` keeps (a shard's). `severity` gives a finished cell's severity
/// (Some(None): it failed to run, and is left out of the fit); every cell of
/// those streams' generations before must be finished, else Err names one
/// that is not.
pub fn ce_cells(plan: &Plan, generation: usize, wanted: &dyn Fn(usize) -> bool, severity: &dyn Fn(usize) -> Option<Option<f64>>) -> Result<Vec<PlannedCell>, usize> {
    let Sampler::CrossEntropy { per_generation, elite, smoothing, .. } = plan.sampler else { panic!("not a cross-entropy plan") };
    let streams = plan.scenarios.len() * plan.models.len();
    let mut proposals = vec![vec![Proposal::Uniform; plan.parameters.len()]; streams];
    let mut out = Vec::new();
    for g in 0..=generation {
        let mut draws_by_stream = vec![Vec::new(); streams];
        for (stream, proposal) in proposals.iter().enumerate().filter(|(s, _)| wanted(*s)) {
            for k in 0..per_generation {
                let index = (g * streams + stream) * per_generation + k;
                let mut rng = ChaCha8Rng::seed_from_u64(derive(derive(plan.seed, DRAW_STREAM), index as u64));
                let (unit, weight) = ce_draw(proposal, &mut rng);
                if g == generation {
                    let (scenario, model) = (stream / plan.models.len(), stream % plan.models.len());
                    let seed = derive(derive(plan.seed, SEED_STREAM), index as u64);
                    out.push(PlannedCell { index, point: index, generation: g, model, scenario, seed, parameters: map(plan, &unit), unit, weight });
                } else {
                    match severity(index) {
                        None => return Err(index),
                        Some(Some(s)) => draws_by_stream[stream].push((unit, weight, s)),
                        Some(None) => {}
                    }
                }
            }
        }
        if g < generation {
            proposals = proposals.iter().zip(&draws_by_stream).map(|(q, d)| ce_update(q, d, elite, smoothing)).collect();
        }
    }
    Ok(out)
}

/// The standard normal CDF (Abramowitz and Stegun 7.1.26 on erf, |error| < 1.5e-7).
pub fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.3275911 * x);
    let poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let erf = 1.0 - poly * math::exp(-x * x);
    if z >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The standard normal quantile (Acklam's rational approximation, relative
/// error < 1.2e-9) for p in (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.383577518672690e2, -3.066479806614716e1, 2.506628277459239];
    const B: [f64; 5] = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let tail = |q: f64| (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0);
    if p < 0.02425 {
        tail((-2.0 * math::ln(p)).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * math::ln(1.0 - p)).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn plan(sampler: &str, parameters: &str, models: usize) -> Plan {
        let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/sumo_nets/highway_cases/merge_end.sumocfg");
        let models: String = (0..models).map(|m| format!("[[models]]\nname = \"m{m}\"\ndriver = \"idm-mobil\"\n")).collect();
        let text = format!("name = \"t\"\nseed = 9\n{models}[[scenarios]]\nname = \"s\"\nsumocfg = \"{cfg}\"\nsteps = 10\n[sampler]\n{sampler}\n{parameters}");
        Plan::parse(&text, Path::new("plan.toml")).unwrap()
    }

    #[test]
    fn the_normal_quantile_inverts_the_cdf() {
        for p in [1e-6, 0.01, 0.2, 0.5, 0.77, 0.999] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 2e-7, "{p}");
        }
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-5);
    }

    #[test]
    fn cells_depend_on_the_plan_and_index_alone_and_pair_the_models() {
        let p = plan("kind = \"random\"\npoints = 5", "[parameters.tau]\nrange = [0.5, 1.5]\n[parameters.stochastic]\nvalues = [false, true]", 2);
        let cells = fixed_cells(&p);
        assert_eq!(cells.len(), 10);
        assert_eq!(cells, fixed_cells(&p));
        assert!(cells.iter().enumerate().all(|(i, c)| c.index == i));
        // both models on the same point and seed
        assert_eq!((cells[4].unit.clone(), cells[4].seed), (cells[5].unit.clone(), cells[5].seed));
        assert_ne!(cells[4].seed, cells[6].seed);
        assert!(cells.iter().all(|c| matches!(c.parameters[1], (Parameter::Tau, Value::Number(x)) if (0.5..=1.5).contains(&x))));
    }

    #[test]
    fn a_grid_covers_every_combination_and_halton_fills_the_square() {
        let p = plan("kind = \"grid\"", "[parameters.tau]\nvalues = [1.0, 2.0]\n[parameters.sigma]\nrange = [0.0, 1.0]\nsteps = 3", 1);
        let combos: Vec<String> = fixed_cells(&p).iter().map(|c| c.parameters.iter().map(|(_, v)| v.to_string()).collect::<Vec<_>>().join(" ")).collect();
        assert_eq!(combos, ["1 0", "1 0.5", "1 1", "2 0", "2 0.5", "2 1"], "tau before sigma (`Parameter` order), sigma fastest");
        let h = plan("kind = \"halton\"\npoints = 64", "[parameters.tau]\nrange = [0.5, 1.5]\n[parameters.sigma]\nrange = [0.0, 1.0]", 1);
        // every quarter of the unit square gets 16 +- 2 of 64 points
        let cells = fixed_cells(&h);
        for (qx, qy) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let n = cells.iter().filter(|c| ((c.unit[0] >= 0.5) as i32, (c.unit[1] >= 0.5) as i32) == (qx, qy)).count();
            assert!((14..=18).contains(&n), "{n}");
        }
    }

    /// A toy scenario: failure where both coordinates exceed 0.9 (1 % of the
    /// square); the severity grows toward that corner.
    fn toy(u: &[f64]) -> f64 {
        if u[0] > 0.9 && u[1] > 0.9 {
            1.5
        } else {
            0.9 * (u[0] * u[1]).min(0.81) / 0.81
        }
    }

    #[test]
    fn the_cross_entropy_search_finds_a_planted_failure_region_faster_than_random() {
        let budget = 8 * 50;
        let p = plan("kind = \"cross-entropy\"\ngenerations = 8\nper_generation = 50", "[parameters.tau]\nrange = [0.5, 1.5]\n[parameters.sigma]\nrange = [0.0, 1.0]", 1);
        let mut severity: std::collections::HashMap<usize, f64> = Default::default();
        let mut all = Vec::new();
        for g in 0..8 {
            let cells = ce_cells(&p, g, &|_| true, &|i| severity.get(&i).map(|s| Some(*s))).unwrap();
            for c in cells {
                severity.insert(c.index, toy(&c.unit));
                all.push(c);
            }
        }
        assert_eq!(all.len(), budget);
        let found = all.iter().filter(|c| toy(&c.unit) >= 1.0).count();
        let r = plan(&format!("kind = \"random\"\npoints = {budget}"), "[parameters.tau]\nrange = [0.5, 1.5]\n[parameters.sigma]\nrange = [0.0, 1.0]", 1);
        let random = fixed_cells(&r).iter().filter(|c| toy(&c.unit) >= 1.0).count();
        eprintln!("cross-entropy: {found} failures in {budget} cells; random: {random}");
        assert!(found > 5 * random.max(1), "cross-entropy found {found} failures in {budget} cells, random {random}");
        // the importance-weighted estimate is near the true 1 %
        let estimate = all.iter().map(|c| if toy(&c.unit) >= 1.0 { c.weight } else { 0.0 }).sum::<f64>() / budget as f64;
        eprintln!("importance-weighted estimate {estimate} (true 0.01)");
        assert!((0.004..0.025).contains(&estimate), "{estimate}");
        // a generation needs the ones before it
        assert_eq!(ce_cells(&p, 1, &|_| true, &|_| None), Err(0));
    }
}
