//! The value baseline of the adversarial trainer: an MLP on normalised
//! observations whose output is de-normalised by the returns' mean and
//! standard deviation. Each iteration it is refitted to that batch's returns:
//! the output normalisation is reset to the batch's (with the output layer
//! rescaled so that no prediction changes, as PopArt does), then minibatch
//! Adam runs for the configured passes. The explained variance before and
//! after the fit is the trainer's measure of how well it fits.
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use super::ValueConfig;

pub struct ValueFunction {
    vs: nn::VarStore,
    layers: Vec<nn::Linear>,
    /// Predictions are `mean + std * network(x)`.
    pub target_mean: f64,
    pub target_std: f64,
    config: ValueConfig,
}

/// How one refit went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueFit {
    /// Of the predictions the advantages were computed with, and after the fit.
    pub explained_variance_before: f64,
    pub explained_variance_after: f64,
    pub updates: usize,
}

/// 1 - Var(target - prediction) / Var(target): 1 is a perfect fit, 0 no better
/// than the mean, below 0 worse. NaN when the targets do not vary.
pub fn explained_variance(prediction: &[f64], target: &[f64]) -> f64 {
    let var = |v: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = v.collect();
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64
    };
    let total = var(&mut target.iter().copied());
    if total <= 0.0 {
        return f64::NAN;
    }
    1.0 - var(&mut target.iter().zip(prediction).map(|(t, p)| t - p)) / total
}

impl ValueFunction {
    pub fn new(input: i64, config: &ValueConfig, seed: u64) -> ValueFunction {
        tch::manual_seed(seed as i64);
        let vs = nn::VarStore::new(Device::Cpu);
        let mut layers = Vec::new();
        let mut w = input;
        for (i, &h) in config.hidden.iter().chain(std::iter::once(&1)).enumerate() {
            layers.push(nn::linear(&vs.root() / format!("v{i}"), w, h, Default::default()));
            w = h;
        }
        ValueFunction { vs, layers, target_mean: 0.0, target_std: 1.0, config: config.clone() }
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    pub fn var_store_mut(&mut self) -> &mut nn::VarStore {
        &mut self.vs
    }

    /// The network's normalised output [N].
    fn network(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h);
            if i + 1 < self.layers.len() {
                h = h.tanh();
            }
        }
        h.squeeze_dim(-1)
    }

    /// Values of normalised observations [N, input], in return units.
    pub fn predict(&self, x: &Tensor) -> Vec<f64> {
        let out = tch::no_grad(|| self.network(x) * self.target_std + self.target_mean);
        Vec::<f64>::from(&out.to_kind(Kind::Double))
    }

    /// Sets the output normalisation and rescales the output layer so that
    /// every prediction stays what it was.
    pub fn renormalise(&mut self, mean: f64, std: f64) {
        let std = std.max(1e-6);
        let last = self.layers.last_mut().expect("an output layer");
        let (old_mean, old_std) = (self.target_mean, self.target_std);
        tch::no_grad(|| {
            let _ = last.ws.f_mul_scalar_(old_std / std).expect("scaling the output weights");
            if let Some(b) = last.bs.as_mut() {
                let shifted = (&*b * old_std + (old_mean - mean)) / std;
                b.copy_(&shifted);
            }
        });
        self.target_mean = mean;
        self.target_std = std;
    }

    /// Refits to `returns` of the normalised observations `x`; minibatches in
    /// orders drawn from `rng`.
    pub fn fit(&mut self, x: &Tensor, returns: &[f64], rng: &mut impl rand::Rng) -> ValueFit {
        let before = explained_variance(&self.predict(x), returns);
        let n = returns.len().max(1) as f64;
        let mean = returns.iter().sum::<f64>() / n;
        let std = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
        self.renormalise(mean, std);
        let targets = Tensor::of_slice(&returns.iter().map(|r| ((r - mean) / self.target_std) as f32).collect::<Vec<_>>());
        let mut opt = nn::Adam::default().build(&self.vs, self.config.learning_rate).expect("Adam on a CPU var store");
        let rows = x.size()[0];
        let batch = (self.config.batch.max(1) as i64).min(rows.max(1));
        let mut updates = 0;
        for _ in 0..self.config.epochs {
            let order = super::permutation(rows, rng);
            for start in (0..rows).step_by(batch as usize) {
                let idx = order.narrow(0, start, batch.min(rows - start));
                let loss = (self.network(&x.index_select(0, &idx)) - targets.index_select(0, &idx)).square().mean(Kind::Float);
                opt.backward_step(&loss);
                updates += 1;
            }
        }
        ValueFit { explained_variance_before: before, explained_variance_after: explained_variance(&self.predict(x), returns), updates }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ValueConfig {
        ValueConfig { hidden: vec![32, 32], learning_rate: 3e-3, epochs: 20, batch: 128 }
    }

    #[test]
    fn explained_variance_by_hand() {
        let t = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(explained_variance(&t, &t), 1.0);
        assert!(explained_variance(&[2.5; 4], &t).abs() < 1e-12, "the mean explains nothing");
        // residuals (1, -1, 1, -1): variance 1 of 1.25
        assert!((explained_variance(&[0.0, 3.0, 2.0, 5.0], &t) - (1.0 - 1.0 / 1.25)).abs() < 1e-12);
        assert!(explained_variance(&[0.0; 3], &[2.0; 3]).is_nan());
    }

    #[test]
    fn renormalising_changes_no_prediction() {
        let mut v = ValueFunction::new(3, &config(), 1);
        let x = Tensor::randn(&[20, 3], (Kind::Float, Device::Cpu));
        let before = v.predict(&x);
        v.renormalise(-1600.0, 250.0);
        let after = v.predict(&x);
        assert!(before.iter().zip(&after).all(|(a, b)| (a - b).abs() < 1e-3), "{before:?} {after:?}");
    }

    /// Returns on the scale the trainer sees (about -1,600 with a spread of
    /// hundreds): one fit explains most of their variance.
    #[test]
    fn one_fit_reaches_returns_of_any_scale() {
        let mut v = ValueFunction::new(3, &config(), 2);
        let x = Tensor::randn(&[2000, 3], (Kind::Float, Device::Cpu));
        let xs = Vec::<f32>::from(&x.view([-1]));
        let returns: Vec<f64> = xs.chunks(3).map(|r| -1600.0 + 300.0 * r[0] as f64 - 150.0 * (r[1] as f64).tanh() + 50.0 * r[2] as f64 * r[0] as f64).collect();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
        let fit = v.fit(&x, &returns, &mut rng);
        assert!(fit.explained_variance_before < 0.1, "{fit:?}");
        assert!(fit.explained_variance_after > 0.9, "{fit:?}");
        assert_eq!(fit.updates, 20 * 16, "20 passes of ceil(2000 / 128) minibatches");
        let again = v.fit(&x, &returns, &mut rng);
        assert!(again.explained_variance_before > 0.9, "the fit is kept: {again:?}");
    }
}
