//! The driving-styles models' forward passes in plain Rust ([`super::net`]'s
//! layers), as `eval --styles` runs them: the VAE driver's encoder (two LSTM
//! layers over a burn-in, to its code's mean) and decoder (the policy), and
//! InfoGAIL's posterior Q(z | burn-in). The same bits on every x86-64
//! machine; libtorch trains them (`train::vae`, `train::posterior`), whose
//! files these are built from by name.

use super::net::{feed_forward, normalised, Activation, Dense, Lstm, Scratch, Weights};

use crate::math;

fn get<'w>(weights: &'w Weights, name: &str) -> Result<&'w (Vec<f32>, Vec<i64>), String> {
    weights.get(name).ok_or_else(|| format!("no weight '{name}'"))
}

/// `prefix{i}.weight` / `.bias` layers in turn (ReLU), then `last` (none).
fn relu_stack(weights: &Weights, prefix: &str, last: &str) -> Result<Vec<Dense>, String> {
    let mut layers = Vec::new();
    let names = (0..).map(|i| format!("{prefix}{i}")).take_while(|n| weights.contains_key(&format!("{n}.weight")));
    for (name, activation) in names.map(|n| (n, Activation::Relu)).chain([(last.to_string(), Activation::Identity)]) {
        let (w, shape) = get(weights, &format!("{name}.weight"))?;
        let (b, _) = get(weights, &format!("{name}.bias"))?;
        layers.push(Dense::new(w, b, shape[1] as usize, activation));
    }
    Ok(layers)
}

/// The VAE driver.
#[derive(Debug, Clone)]
pub struct VaeNet {
    mean: Vec<f32>,
    std: Vec<f32>,
    encoder: [Lstm; 2],
    stats: Dense,
    decoder: Vec<Dense>,
    log_std: [f32; 2],
    scratch: Scratch,
}

impl VaeNet {
    /// From the VAE's weights (`encoder.*_l0`, `_l1`, `stats`, `decoder{i}`,
    /// `action`, `log_std`) and its observations' z-scoring.
    pub fn new(weights: &Weights, mean: Vec<f32>, std: Vec<f32>) -> Result<VaeNet, String> {
        let lstm = |layer: usize| -> Result<Lstm, String> {
            let w = |kind: &str| get(weights, &format!("encoder.{kind}_l{layer}"));
            let (ih, shape) = w("weight_ih")?;
            Ok(Lstm::new(ih, &w("weight_hh")?.0, &w("bias_ih")?.0, &w("bias_hh")?.0, shape[1] as usize))
        };
        let (stats_w, shape) = get(weights, "stats.weight")?;
        let stats = Dense::new(stats_w, &get(weights, "stats.bias")?.0, shape[1] as usize, Activation::Identity);
        let log_std = &get(weights, "log_std")?.0;
        Ok(VaeNet { mean, std, encoder: [lstm(0)?, lstm(1)?], stats, decoder: relu_stack(weights, "decoder", "action")?, log_std: [log_std[0], log_std[1]], scratch: Scratch::default() })
    }

    pub fn latent(&self) -> usize {
        self.stats.outputs() / 2
    }

    pub fn log_std(&self) -> [f32; 2] {
        self.log_std
    }

    /// The code's mean for one burn-in: its observations and the expert's
    /// actions in the unit box, step by step (the last step's output of the
    /// second layer through `stats`).
    pub fn code(&mut self, steps: &[(Vec<f32>, [f32; 2])]) -> Vec<f32> {
        let units = self.encoder[0].units();
        let (mut h, mut c) = ([vec![0.0; units], vec![0.0; units]], [vec![0.0; units], vec![0.0; units]]);
        for (obs, action) in steps {
            let input: Vec<f32> = normalised(obs, &self.mean, &self.std).chain(action.iter().copied()).collect();
            self.encoder[0].step(&input, input.len(), 1, &mut h[0], &mut c[0], &mut self.scratch);
            let below = h[0].clone();
            self.encoder[1].step(&below, units, 1, &mut h[1], &mut c[1], &mut self.scratch);
        }
        let mut stats = Vec::new();
        self.stats.forward(&h[1], units, 1, &mut stats);
        stats[..self.latent()].to_vec()
    }

    /// The decoder's mean actions (unit box) for observations [rows] under
    /// each row's code.
    pub fn means(&mut self, observations: &[Vec<f32>], codes: &[&[f32]]) -> Vec<[f32; 2]> {
        let input: Vec<f32> = observations.iter().zip(codes).flat_map(|(o, z)| normalised(o, &self.mean, &self.std).chain(z.iter().copied()).collect::<Vec<_>>()).collect();
        let stride = self.decoder[0].inputs();
        let (out, width) = feed_forward(&self.decoder, &input, stride, observations.len(), &mut self.scratch);
        out.chunks_exact(width).map(|row| [row[0], row[1]]).collect()
    }
}

/// InfoGAIL's posterior: an MLP (ReLU) scores each step's (normalised
/// observation, unit action); a burn-in's log-probabilities over the codes
/// are the mean of its steps' log-softmax.
#[derive(Debug, Clone)]
pub struct PosteriorNet {
    layers: Vec<Dense>,
    scratch: Scratch,
}

impl PosteriorNet {
    /// From the posterior's weights (`layer{i}`, `logits`).
    pub fn new(weights: &Weights) -> Result<PosteriorNet, String> {
        Ok(PosteriorNet { layers: relu_stack(weights, "layer", "logits")?, scratch: Scratch::default() })
    }

    /// log Q(z | steps): `steps` are rows of the posterior's input (the
    /// policy's normalised observation, then the unit action).
    pub fn log_probs(&mut self, steps: &[Vec<f32>]) -> Vec<f64> {
        let input: Vec<f32> = steps.iter().flatten().copied().collect();
        let stride = self.layers[0].inputs();
        let codes = self.layers.last().map_or(0, Dense::outputs);
        let (out, width) = feed_forward(&self.layers, &input, stride, steps.len(), &mut self.scratch);
        let mut mean = vec![0.0f32; codes];
        for row in out.chunks_exact(width) {
            let logits = &row[..codes];
            let top = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let log_sum = top + math::ln(logits.iter().map(|l| math::exp(l - top)).sum::<f32>());
            mean.iter_mut().zip(logits).for_each(|(m, l)| *m += l - log_sum);
        }
        mean.iter().map(|m| (*m / steps.len().max(1) as f32) as f64).collect()
    }

    /// A step's input: the observation as `mean` / `std` normalise it, then the unit action.
    pub fn step_input(obs: &[f32], units: [f32; 2], mean: &[f32], std: &[f32]) -> Vec<f32> {
        normalised(obs, mean, std).chain(units).collect()
    }
}

