//! Gaussian mixture regression, the paper's strongest non-neural baseline: a
//! Gaussian mixture over (selected features, action) fitted by EM, the
//! features chosen greedily by BIC, and the action drawn from the mixture's
//! conditional given the features (its mean, or a sample).

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::math;

/// A Gaussian mixture in `dim` dimensions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mixture {
    pub weights: Vec<f64>,
    pub means: Vec<Vec<f64>>,
    /// Row-major dim x dim.
    pub covariances: Vec<Vec<f64>>,
}

/// Added to every covariance's diagonal: keeps components invertible.
const RIDGE: f64 = 1e-6;

fn gaussian_log_density(x: &DVector<f64>, mean: &DVector<f64>, chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>) -> f64 {
    let d = x - mean;
    let solved = chol.l().solve_lower_triangular(&d).unwrap_or_else(|| DVector::zeros(d.len()));
    let log_det: f64 = chol.l().diagonal().iter().map(|v| 2.0 * math::ln(*v)).sum();
    -0.5 * (solved.norm_squared() + log_det + d.len() as f64 * math::ln(2.0 * std::f64::consts::PI))
}

fn log_sum_exp(values: &[f64]) -> f64 {
    let m = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + math::ln(values.iter().map(|v| math::exp(v - m)).sum::<f64>())
}

impl Mixture {
    pub fn dim(&self) -> usize {
        self.means.first().map_or(0, Vec::len)
    }

    fn mean(&self, k: usize) -> DVector<f64> {
        DVector::from_vec(self.means[k].clone())
    }

    fn covariance(&self, k: usize) -> DMatrix<f64> {
        let d = self.dim();
        DMatrix::from_row_slice(d, d, &self.covariances[k])
    }

    /// Fits `components` Gaussians to `data` (rows) by EM from a seeded
    /// start (means at distinct random rows, covariances the data's).
    pub fn fit(data: &[DVector<f64>], components: usize, iterations: usize, seed: u64) -> Option<Mixture> {
        let (n, d) = (data.len(), data.first()?.len());
        if n < components * (d + 1) || components == 0 {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let overall_mean = data.iter().fold(DVector::zeros(d), |a, x| a + x) / n as f64;
        let overall = data.iter().fold(DMatrix::zeros(d, d), |a, x| a + (x - &overall_mean) * (x - &overall_mean).transpose()) / n as f64 + DMatrix::identity(d, d) * RIDGE;
        let mut mix = Mixture {
            weights: vec![1.0 / components as f64; components],
            means: (0..components).map(|_| data[rng.gen_range(0..n)].as_slice().to_vec()).collect(),
            covariances: vec![overall.transpose().as_slice().to_vec(); components],
        };
        for _ in 0..iterations {
            let resp = mix.responsibilities(data)?;
            for k in 0..components {
                let total: f64 = resp.iter().map(|r| r[k]).sum::<f64>().max(1e-12);
                let mean = data.iter().zip(&resp).fold(DVector::zeros(d), |a, (x, r)| a + x * r[k]) / total;
                let cov = data.iter().zip(&resp).fold(DMatrix::zeros(d, d), |a, (x, r)| a + (x - &mean) * (x - &mean).transpose() * r[k]) / total + DMatrix::identity(d, d) * RIDGE;
                mix.weights[k] = total / n as f64;
                mix.means[k] = mean.as_slice().to_vec();
                mix.covariances[k] = cov.transpose().as_slice().to_vec();
            }
        }
        Some(mix)
    }

    /// Each row's posterior over the components.
    fn responsibilities(&self, data: &[DVector<f64>]) -> Option<Vec<Vec<f64>>> {
        let parts = self.parts()?;
        Some(
            data.iter()
                .map(|x| {
                    let logs: Vec<f64> = parts.iter().enumerate().map(|(k, (m, c))| math::ln(self.weights[k].max(1e-300)) + gaussian_log_density(x, m, c)).collect();
                    let total = log_sum_exp(&logs);
                    logs.iter().map(|l| math::exp(l - total)).collect()
                })
                .collect(),
        )
    }

    fn parts(&self) -> Option<Vec<(DVector<f64>, nalgebra::Cholesky<f64, nalgebra::Dyn>)>> {
        (0..self.weights.len()).map(|k| Some((self.mean(k), self.covariance(k).cholesky()?))).collect()
    }

    /// Total log-likelihood of `data`.
    pub fn log_likelihood(&self, data: &[DVector<f64>]) -> f64 {
        let Some(parts) = self.parts() else { return f64::NEG_INFINITY };
        data.iter()
            .map(|x| log_sum_exp(&parts.iter().enumerate().map(|(k, (m, c))| math::ln(self.weights[k].max(1e-300)) + gaussian_log_density(x, m, c)).collect::<Vec<_>>()))
            .sum()
    }

    /// The Bayesian information criterion of the fit on `n` rows (lower is better).
    pub fn bic(&self, data: &[DVector<f64>]) -> f64 {
        -2.0 * self.log_likelihood(data) + self.parameters() * math::ln(data.len() as f64)
    }

    fn parameters(&self) -> f64 {
        let (k, d) = (self.weights.len() as f64, self.dim() as f64);
        (k - 1.0) + k * d + k * d * (d + 1.0) / 2.0
    }

    /// The log-likelihood of the last `out` dimensions given the others,
    /// sum over rows of log p(x) - log p(given part): what a regression is
    /// judged by (the joint's own density of the features is no merit).
    pub fn conditional_log_likelihood(&self, data: &[DVector<f64>], out: usize) -> f64 {
        let g = self.dim().saturating_sub(out);
        let marginal = Mixture {
            weights: self.weights.clone(),
            means: self.means.iter().map(|m| m[..g].to_vec()).collect(),
            covariances: (0..self.weights.len()).map(|k| self.covariance(k).view((0, 0), (g, g)).transpose().as_slice().to_vec()).collect(),
        };
        let given: Vec<DVector<f64>> = data.iter().map(|x| x.rows(0, g).into_owned()).collect();
        let joint = self.log_likelihood(data);
        if g == 0 {
            joint
        } else {
            joint - marginal.log_likelihood(&given)
        }
    }

    /// BIC of the regression: -2 conditional log-likelihood plus the penalty.
    pub fn conditional_bic(&self, data: &[DVector<f64>], out: usize) -> f64 {
        -2.0 * self.conditional_log_likelihood(data, out) + self.parameters() * math::ln(data.len() as f64)
    }

    /// The conditional of the last `out` dimensions given the first ones:
    /// per component its weight and the Gaussian's mean and covariance.
    pub fn conditional(&self, given: &[f64], out: usize) -> Option<Vec<(f64, DVector<f64>, DMatrix<f64>)>> {
        let d = self.dim();
        let g = d.checked_sub(out)?;
        if given.len() != g {
            return None;
        }
        let x = DVector::from_column_slice(given);
        let mut parts = Vec::with_capacity(self.weights.len());
        for k in 0..self.weights.len() {
            let (m, c) = (self.mean(k), self.covariance(k));
            let (mg, ma) = (m.rows(0, g).into_owned(), m.rows(g, out).into_owned());
            let (cgg, cag, caa) = (c.view((0, 0), (g, g)).into_owned(), c.view((g, 0), (out, g)).into_owned(), c.view((g, g), (out, out)).into_owned());
            let chol = cgg.clone().cholesky()?;
            let gain = &cag * chol.inverse();
            let mean = &ma + &gain * (&x - &mg);
            let cov = &caa - &gain * cag.transpose();
            let log_w = math::ln(self.weights[k].max(1e-300)) + if g > 0 { gaussian_log_density(&x, &mg, &chol) } else { 0.0 };
            parts.push((log_w, mean, cov));
        }
        let total = log_sum_exp(&parts.iter().map(|p| p.0).collect::<Vec<_>>());
        Some(parts.into_iter().map(|(l, m, c)| (math::exp(l - total), m, c)).collect())
    }

    /// The conditional mean of the last `out` dimensions.
    pub fn predict(&self, given: &[f64], out: usize) -> Option<DVector<f64>> {
        let parts = self.conditional(given, out)?;
        Some(parts.iter().fold(DVector::zeros(out), |a, (w, m, _)| a + m * *w))
    }

    /// A sample of the last `out` dimensions from the conditional.
    pub fn sample(&self, given: &[f64], out: usize, rng: &mut impl Rng) -> Option<DVector<f64>> {
        let parts = self.conditional(given, out)?;
        let u: f64 = rng.gen();
        let mut acc = 0.0;
        let (_, m, c) = parts.iter().find(|(w, _, _)| {
            acc += w;
            acc >= u
        })?;
        let l = (c + DMatrix::identity(out, out) * RIDGE).cholesky()?.l();
        let z = DVector::from_iterator(out, (0..out).map(|_| StandardNormal.sample(rng)));
        Some(m + l * z)
    }
}

/// Greedy forward selection: from no feature, add the candidate (a column of
/// `features`) whose mixture over (chosen, candidate, actions) has the lowest
/// BIC of the actions given the features, while that lowers it, up to `max_features`.
pub fn select_features(features: &[Vec<f64>], actions: &[[f64; 2]], candidates: &[usize], components: usize, max_features: usize, iterations: usize, seed: u64) -> (Vec<usize>, Mixture) {
    let rows = |chosen: &[usize]| -> Vec<DVector<f64>> {
        features.iter().zip(actions).map(|(f, a)| DVector::from_iterator(chosen.len() + 2, chosen.iter().map(|&i| f[i]).chain(a.iter().copied()))).collect()
    };
    let mut chosen: Vec<usize> = Vec::new();
    let data = rows(&chosen);
    let mut best = Mixture::fit(&data, components, iterations, seed).expect("enough actions for the mixture");
    let mut best_bic = best.conditional_bic(&data, 2);
    while chosen.len() < max_features {
        let mut round: Option<(f64, usize, Mixture)> = None;
        for &c in candidates.iter().filter(|c| !chosen.contains(c)) {
            let mut trial = chosen.clone();
            trial.push(c);
            let data = rows(&trial);
            let Some(mix) = Mixture::fit(&data, components, iterations, seed) else { continue };
            let bic = mix.conditional_bic(&data, 2);
            if bic.is_finite() && round.as_ref().map_or(true, |r| bic < r.0) {
                round = Some((bic, c, mix));
            }
        }
        match round {
            Some((bic, c, mix)) if bic < best_bic => {
                chosen.push(c);
                (best_bic, best) = (bic, mix);
            }
            _ => break,
        }
    }
    (chosen, best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normal(rng: &mut ChaCha8Rng) -> f64 {
        StandardNormal.sample(rng)
    }

    #[test]
    fn em_recovers_a_known_two_component_mixture() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // 30 % around (-2, 1), 70 % around (3, -1)
        let data: Vec<DVector<f64>> = (0..4000)
            .map(|_| {
                let (cx, cy, s) = if rng.gen_bool(0.3) { (-2.0, 1.0, 0.5) } else { (3.0, -1.0, 0.8) };
                DVector::from_vec(vec![cx + s * normal(&mut rng), cy + s * normal(&mut rng)])
            })
            .collect();
        let mix = Mixture::fit(&data, 2, 60, 1).unwrap();
        let mut found: Vec<(f64, Vec<f64>, f64)> = (0..2).map(|k| (mix.weights[k], mix.means[k].clone(), mix.covariances[k][0])).collect();
        found.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]));
        assert!((found[0].0 - 0.3).abs() < 0.03 && (found[1].0 - 0.7).abs() < 0.03, "{found:?}");
        assert!((found[0].1[0] + 2.0).abs() < 0.1 && (found[0].1[1] - 1.0).abs() < 0.1, "{found:?}");
        assert!((found[1].1[0] - 3.0).abs() < 0.1 && (found[1].1[1] + 1.0).abs() < 0.1, "{found:?}");
        assert!((found[0].2 - 0.25).abs() < 0.05 && (found[1].2 - 0.64).abs() < 0.08, "variances {found:?}");
        // two components explain it better than one
        assert!(mix.bic(&data) < Mixture::fit(&data, 1, 5, 1).unwrap().bic(&data));
    }

    #[test]
    fn one_component_regresses_linearly_and_selection_finds_the_informative_feature() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // the action depends on feature 1 only: a = 0.5 f1 + noise; feature 0 is noise
        let features: Vec<Vec<f64>> = (0..3000).map(|_| vec![normal(&mut rng), 2.0 * normal(&mut rng)]).collect();
        let actions: Vec<[f64; 2]> = features.iter().map(|f| [0.5 * f[1] + 0.1 * normal(&mut rng), -0.01 * f[1] + 0.001 * normal(&mut rng)]).collect();
        let (chosen, mix) = select_features(&features, &actions, &[0, 1], 1, 2, 10, 2);
        assert_eq!(chosen, vec![1], "feature 1 lowers the BIC, feature 0 then does not");
        let predicted = mix.predict(&[2.0], 2).unwrap();
        assert!((predicted[0] - 1.0).abs() < 0.02 && (predicted[1] + 0.02).abs() < 0.002, "{predicted}");
        // sampling spreads around the conditional mean with the noise's spread
        let draws: Vec<f64> = (0..4000).map(|_| mix.sample(&[2.0], 2, &mut rng).unwrap()[0]).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let sd = (draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64).sqrt();
        assert!((mean - 1.0).abs() < 0.02 && (sd - 0.1).abs() < 0.02, "{mean} {sd}");
    }
}
