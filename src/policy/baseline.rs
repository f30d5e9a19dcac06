//! The fitted baselines that are not networks: the static Gaussian (one
//! Gaussian over the expert actions, whatever the car sees) and Gaussian
//! mixture regression (`mixture`), fitted by `sumo-gail train` (methods
//! "static-gaussian", "mixture-regression") and saved as small JSON files
//! that `--policy` loads.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::math;
use crate::policy::mixture::Mixture;

/// A baseline file's contents.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum BaselineFile {
    StaticGaussian(StaticGaussian),
    MixtureRegression(MixtureRegression),
}

impl BaselineFile {
    /// Written whole (temporary file + rename), as pretty JSON.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)? + "\n";
        crate::output::write(path, text.as_bytes())
    }
}

/// Gaussian mixture regression: a mixture over (the chosen features, in
/// order, then acceleration and turn rate).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureRegression {
    /// Indices into the 66 features.
    pub features: Vec<usize>,
    pub mixture: Mixture,
    /// Actions it was fitted on.
    pub samples: usize,
}

impl MixtureRegression {
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        BaselineFile::MixtureRegression(self.clone()).save(path)
    }

    fn check(&self) -> Result<(), String> {
        let d = self.features.len() + 2;
        let m = &self.mixture;
        if self.features.iter().any(|&i| i >= crate::features::FEATURE_COUNT) {
            return Err("a feature index is not one of the 66".into());
        }
        let shapes = !m.weights.is_empty() && m.means.len() == m.weights.len() && m.covariances.len() == m.weights.len() && m.means.iter().all(|v| v.len() == d) && m.covariances.iter().all(|c| c.len() == d * d);
        let finite = m.weights.iter().chain(m.means.iter().flatten()).chain(m.covariances.iter().flatten()).all(|v| v.is_finite());
        if !(shapes && finite) {
            return Err(format!("the mixture must have finite weights, means of {d} and covariances of {d} x {d} values, one per component"));
        }
        let given = vec![0.0; self.features.len()];
        m.conditional(&given, 2).map(|_| ()).ok_or_else(|| "a component's covariance is not positive definite".into())
    }
}

/// The mixture regression as a controller: the conditional mean of the
/// action given the car's chosen features, or (stochastic) a sample.
pub struct MixtureController {
    model: MixtureRegression,
    stochastic: bool,
    rng: ChaCha8Rng,
    name: String,
}

impl MixtureController {
    pub fn new(model: MixtureRegression, stochastic: bool, name: String) -> MixtureController {
        MixtureController { model, stochastic, rng: ChaCha8Rng::seed_from_u64(0), name }
    }
}

impl Controller for MixtureController {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        agents
            .iter()
            .map(|a| {
                let given: Vec<f64> = self.model.features.iter().map(|&i| a.observation.features[i]).collect();
                let m = &self.model.mixture;
                let action = if self.stochastic { m.sample(&given, 2, &mut self.rng) } else { m.predict(&given, 2) };
                let action = action.ok_or_else(|| ControlError::Failed(format!("{}: the mixture's conditional is not defined for vehicle '{}'", self.name, a.id)))?;
                Ok(Action { accel: action[0], turn_rate: action[1] })
            })
            .collect()
    }
}

/// A Gaussian over (acceleration, turn rate).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticGaussian {
    pub mean: [f64; 2],
    pub covariance: [[f64; 2]; 2],
    /// Actions it was fitted on.
    pub samples: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    #[error("baseline file '{file}': {message}")]
    File { file: std::path::PathBuf, message: String },
    #[error("the static Gaussian needs at least 3 actions, got {0}")]
    TooFew(usize),
    #[error("the actions' covariance is not positive definite ({0:?}): they do not vary")]
    Degenerate([[f64; 2]; 2]),
}

impl StaticGaussian {
    /// The maximum-likelihood mean and covariance of `actions`.
    pub fn fit(actions: &[[f64; 2]]) -> Result<StaticGaussian, BaselineError> {
        let n = actions.len();
        if n < 3 {
            return Err(BaselineError::TooFew(n));
        }
        let mean = [0, 1].map(|k| actions.iter().map(|a| a[k]).sum::<f64>() / n as f64);
        let c = |i: usize, j: usize| actions.iter().map(|a| (a[i] - mean[i]) * (a[j] - mean[j])).sum::<f64>() / n as f64;
        let covariance = [[c(0, 0), c(0, 1)], [c(1, 0), c(1, 1)]];
        let g = StaticGaussian { mean, covariance, samples: n };
        g.cholesky()?;
        Ok(g)
    }

    /// The lower Cholesky factor of the covariance.
    fn cholesky(&self) -> Result<[[f64; 2]; 2], BaselineError> {
        let [[a, b], [_, d]] = self.covariance;
        let l00 = a.sqrt();
        let l10 = b / l00;
        let l11 = (d - l10 * l10).sqrt();
        if !(a > 0.0 && l11 > 0.0 && l10.is_finite()) {
            return Err(BaselineError::Degenerate(self.covariance));
        }
        Ok([[l00, 0.0], [l10, l11]])
    }

    /// Negative log-likelihood of an action, nats.
    pub fn nll(&self, action: [f64; 2]) -> f64 {
        let [[a, b], [_, d]] = self.covariance;
        let det = a * d - b * b;
        let (x, y) = (action[0] - self.mean[0], action[1] - self.mean[1]);
        let quad = (d * x * x - 2.0 * b * x * y + a * y * y) / det;
        0.5 * quad + 0.5 * math::ln(det) + math::ln(2.0 * std::f64::consts::PI)
    }

    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        BaselineFile::StaticGaussian(*self).save(path)
    }
}

/// Loads a baseline file; every value is checked.
pub fn load(path: &Path) -> Result<BaselineFile, BaselineError> {
    let bad = |message: String| BaselineError::File { file: path.to_path_buf(), message };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let file: BaselineFile = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    match &file {
        BaselineFile::StaticGaussian(g) => {
            if !g.mean.iter().chain(g.covariance.iter().flatten()).all(|v| v.is_finite()) || g.covariance[0][1] != g.covariance[1][0] {
                return Err(bad("the mean and covariance must be finite, the covariance symmetric".into()));
            }
            g.cholesky().map_err(|e| bad(e.to_string()))?;
        }
        BaselineFile::MixtureRegression(m) => m.check().map_err(bad)?,
    }
    Ok(file)
}

/// The static Gaussian as a controller: its mean, or (stochastic) a sample
/// per car and step, seeded by the episode.
pub struct StaticGaussianController {
    gaussian: StaticGaussian,
    factor: [[f64; 2]; 2],
    stochastic: bool,
    rng: ChaCha8Rng,
    name: String,
}

impl StaticGaussianController {
    pub fn new(gaussian: StaticGaussian, stochastic: bool, name: String) -> Result<StaticGaussianController, BaselineError> {
        Ok(StaticGaussianController { factor: gaussian.cholesky()?, gaussian, stochastic, rng: ChaCha8Rng::seed_from_u64(0), name })
    }
}

impl Controller for StaticGaussianController {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        let [m0, m1] = self.gaussian.mean;
        Ok((0..agents.len())
            .map(|_| {
                if !self.stochastic {
                    return Action { accel: m0, turn_rate: m1 };
                }
                let (z0, z1): (f64, f64) = (StandardNormal.sample(&mut self.rng), StandardNormal.sample(&mut self.rng));
                let l = self.factor;
                Action { accel: m0 + l[0][0] * z0, turn_rate: m1 + l[1][0] * z0 + l[1][1] * z1 }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_known_mean_and_covariance_and_sampling_reproduces_it() {
        // samples of a known Gaussian: mean (0.5, -0.02), covariance [[0.64, 0.012], [0.012, 0.0009]]
        let truth = StaticGaussian { mean: [0.5, -0.02], covariance: [[0.64, 0.012], [0.012, 0.0009]], samples: 0 };
        let mut controller = StaticGaussianController::new(truth, true, "g".into()).unwrap();
        controller.reset(7);
        let n = 200_000;
        let observation = crate::features::Observation { features: [0.0; crate::features::FEATURE_COUNT], events: Default::default(), leader: None, lane_speed_limit: None };
        let agent = AgentStep { key: crate::scene::VehicleKey(0), id: "a".into(), observation, done: false, new: false, end_reason: None, non_finite_action: None, context: None, off_route: false };
        let actions: Vec<[f64; 2]> = (0..n).map(|_| controller.act(&[&agent]).unwrap()[0]).map(|a| [a.accel, a.turn_rate]).collect();
        let fit = StaticGaussian::fit(&actions).unwrap();
        assert_eq!(fit.samples, n);
        for k in 0..2 {
            assert!((fit.mean[k] - truth.mean[k]).abs() < 4.0 * (truth.covariance[k][k] / n as f64).sqrt(), "{fit:?}");
            for j in 0..2 {
                assert!((fit.covariance[k][j] - truth.covariance[k][j]).abs() < 0.02 * truth.covariance[k][k].max(truth.covariance[j][j]), "{fit:?}");
            }
        }
        // the NLL at the mean, by hand: 0.5 ln det + ln 2 pi
        let det = 0.64 * 0.0009 - 0.012f64 * 0.012;
        assert!((truth.nll(truth.mean) - (0.5 * math::ln(det) + math::ln(2.0 * std::f64::consts::PI))).abs() < 1e-12);
        // same seed, same samples; the mean without sampling
        controller.reset(7);
        assert_eq!(controller.act(&[&agent]).unwrap()[0].accel, actions[0][0]);
        let mut mean = StaticGaussianController::new(truth, false, "g".into()).unwrap();
        assert_eq!(mean.act(&[&agent]).unwrap()[0].accel, 0.5);
    }

    #[test]
    fn degenerate_and_damaged_inputs_are_refused() {
        assert!(matches!(StaticGaussian::fit(&[[1.0, 0.0]; 10]), Err(BaselineError::Degenerate(_))));
        assert!(matches!(StaticGaussian::fit(&[[1.0, 0.0]; 2]), Err(BaselineError::TooFew(2))));
        let dir = std::env::temp_dir().join(format!("sumo-gail-baseline-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("g.json");
        std::fs::write(&file, r#"{"model": "static_gaussian", "mean": [0, 0], "covariance": [[1, 0.5], [0.4, 1]], "samples": 3}"#).unwrap();
        assert!(load(&file).unwrap_err().to_string().contains("symmetric"));
        std::fs::write(&file, r#"{"model": "mixture", "mean": [0, 0]}"#).unwrap();
        assert!(load(&file).unwrap_err().to_string().contains("g.json"));
        let good = StaticGaussian { mean: [0.1, 0.0], covariance: [[1.0, 0.0], [0.0, 0.01]], samples: 9 };
        good.save(&file).unwrap();
        assert_eq!(load(&file).unwrap(), BaselineFile::StaticGaussian(good));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
