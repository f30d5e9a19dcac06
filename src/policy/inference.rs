//! A Gaussian policy's forward pass in plain Rust ([`super::net`]'s layers):
//! what drives cars in `run`, `eval`, `sweep` and the training rollouts, the
//! same bits on every x86-64 machine. Built from the libtorch policy's
//! weights; libtorch keeps the training (gradients, log-densities).
use rand_distr::{Distribution, StandardNormal};

use super::net::{self, Activation, Dense, Gru, Scratch};
use super::{Architecture, GaussianPolicy};
use crate::features::FEATURE_COUNT;

/// The network of a [`GaussianPolicy`], copied out of libtorch.
#[derive(Debug, Clone)]
pub struct PolicyNet {
    mean: Vec<f32>,
    std: Vec<f32>,
    /// One-hot latent codes read beside the observation (0: none).
    codes: usize,
    trunk: Vec<Dense>,
    gru: Option<Gru>,
    head: Dense,
    log_std: [f32; 2],
    /// The normalised inputs of the last call, [rows][input width].
    input: Vec<f32>,
    scratch: Scratch,
    gru_scratch: Scratch,
}

impl PolicyNet {
    pub fn of(policy: &GaussianPolicy) -> PolicyNet {
        let weights = net::weights_of(policy.var_store());
        let values = |name: &str| -> &[f32] { &weights[name].0 };
        let meta = policy.meta();
        let codes = meta.latent_codes as usize;
        let hidden = match &meta.architecture {
            Architecture::Mlp { hidden } | Architecture::Gru { hidden, .. } => hidden,
        };
        let mut width = FEATURE_COUNT + codes;
        let mut trunk = Vec::new();
        for i in 0..hidden.len() {
            let layer = Dense::new(values(&format!("fc{i}.weight")), values(&format!("fc{i}.bias")), width, Activation::Elu);
            width = layer.outputs();
            trunk.push(layer);
        }
        let gru = policy.is_recurrent().then(|| {
            let g = Gru::new(values("gru.weight_ih_l0"), values("gru.weight_hh_l0"), values("gru.bias_ih_l0"), values("gru.bias_hh_l0"), width);
            width = g.units();
            g
        });
        let head = Dense::new(values("mean.weight"), values("mean.bias"), width, Activation::Identity);
        let log_std = values("log_std");
        PolicyNet {
            mean: meta.normalization.mean.clone(),
            std: meta.normalization.std.clone(),
            codes,
            trunk,
            gru,
            head,
            log_std: [log_std[0], log_std[1]],
            input: Vec::new(),
            scratch: Scratch::default(),
            gru_scratch: Scratch::default(),
        }
    }

    /// Learned log standard deviation of the actions (in [-1, 1] units).
    pub fn log_std(&self) -> [f32; 2] {
        self.log_std
    }

    /// Units of the recurrent state (0: feed-forward).
    pub fn state_units(&self) -> usize {
        self.gru.as_ref().map_or(0, Gru::units)
    }

    pub fn latent_codes(&self) -> usize {
        self.codes
    }

    /// The mean actions (unit box) of `observations` [rows][66]: with each
    /// row's latent code `codes` when the policy reads one, and advancing
    /// the recurrent `states` [rows][state_units()] in place when it has them.
    pub fn means(&mut self, observations: &[[f32; FEATURE_COUNT]], codes: &[usize], states: &mut [f32]) -> Vec<[f32; 2]> {
        let rows = observations.len();
        assert!(codes.len() == if self.codes > 0 { rows } else { 0 } && states.len() == rows * self.state_units(), "codes and states for {rows} rows");
        let stride = FEATURE_COUNT + self.codes;
        self.input.clear();
        for (r, obs) in observations.iter().enumerate() {
            self.input.extend(net::normalised(obs, &self.mean, &self.std));
            if self.codes > 0 {
                self.input.extend((0..self.codes).map(|k| if k == codes[r] { 1.0 } else { 0.0 }));
            }
        }
        let (x, width) = net::feed_forward(&self.trunk, &self.input, stride, rows, &mut self.scratch);
        let mut out = Vec::new();
        match &self.gru {
            None => self.head.forward(x, width, rows, &mut out),
            Some(g) => {
                g.step(x, width, rows, states, &mut self.gru_scratch);
                self.head.forward(states, g.units(), rows, &mut out);
            }
        }
        out.chunks_exact(self.head.width()).map(|row| [row[0], row[1]]).collect()
    }
}

/// Actions in the unit box from their means: sampled with standard
/// deviation exp(`log_std`) from `rng` (two draws a row, in row order), or
/// the means themselves.
pub fn sample_units(means: &[[f32; 2]], log_std: [f32; 2], rng: Option<&mut rand_chacha::ChaCha8Rng>) -> Vec<[f32; 2]> {
    let Some(rng) = rng else { return means.to_vec() };
    let std = log_std.map(crate::math::exp);
    means.iter().map(|m| [0, 1].map(|k| {
        let z: f64 = StandardNormal.sample(rng);
        m[k] + std[k] * z as f32
    })).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::ActionBox;
    use crate::math;
    use crate::policy::Normalization;
    use tch::Tensor;

    fn observations(n: usize) -> Vec<[f32; FEATURE_COUNT]> {
        (0..n).map(|r| std::array::from_fn(|k| ((r * 31 + k * 7) % 23) as f32 * 0.37 - 4.0)).collect()
    }

    fn close(ours: &[[f32; 2]], torch: &Tensor) {
        let theirs = Vec::<f32>::from(&torch.flatten(0, -1));
        for (a, b) in ours.iter().flatten().zip(&theirs) {
            assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "plain Rust {a}, libtorch {b}");
        }
        assert_eq!(ours.len() * 2, theirs.len());
    }

    fn normalization() -> Normalization {
        Normalization { mean: (0..FEATURE_COUNT).map(|k| k as f32 * 0.1).collect(), std: (0..FEATURE_COUNT).map(|k| 0.5 + k as f32 * 0.05).collect() }
    }

    #[test]
    fn the_mlp_gives_libtorchs_means() {
        let mut policy = GaussianPolicy::new(Architecture::paper_mlp(), normalization(), ActionBox::default(), 3);
        // the fresh head is nearly zero: give it weights that show every layer
        tch::no_grad(|| policy.var_store().variables().get_mut("mean.weight").unwrap().copy_(&(Tensor::randn(&[2, 32], tch::kind::FLOAT_CPU) * 0.3)));
        policy.set_training_info(Default::default());
        let mut net = PolicyNet::of(&policy);
        for n in [1, 5, 100] {
            let obs = observations(n);
            let flat: Vec<f32> = obs.iter().flatten().copied().collect();
            close(&net.means(&obs, &[], &mut []), &tch::no_grad(|| policy.mean(&Tensor::of_slice(&flat).view([n as i64, FEATURE_COUNT as i64]))));
        }
    }

    #[test]
    fn the_gru_steps_as_libtorchs_and_the_coded_mlp_reads_its_code() {
        let policy = GaussianPolicy::new(Architecture::Gru { hidden: vec![32], units: 16 }, normalization(), ActionBox::default(), 4);
        let mut net = PolicyNet::of(&policy);
        let (n, obs) = (3, observations(3));
        let tensor = Tensor::of_slice(&obs.iter().flatten().copied().collect::<Vec<f32>>()).view([n, FEATURE_COUNT as i64]);
        let mut states = vec![0.0; n as usize * 16];
        let (mut torch_state, mut torch_mean) = (None, None);
        for _ in 0..3 {
            let ours = net.means(&obs, &[], &mut states);
            let (mean, next) = tch::no_grad(|| policy.step(&tensor, torch_state.as_ref()));
            close(&ours, &mean);
            torch_state = next;
            torch_mean = Some(mean);
        }
        assert!(torch_mean.is_some());
        let coded = GaussianPolicy::with_latent_codes(Architecture::Mlp { hidden: vec![16] }, normalization(), ActionBox::default(), 4, 5).unwrap();
        let mut net = PolicyNet::of(&coded);
        let codes = [0usize, 3, 1];
        let torch = tch::no_grad(|| coded.mean_with_codes(&tensor, &Tensor::of_slice(&codes.map(|c| c as i64))));
        close(&net.means(&obs, &codes, &mut []), &torch);
    }

    #[test]
    fn sampling_replays_from_its_seed_and_spreads_by_the_learned_std() {
        use rand::SeedableRng;
        let means = vec![[0.1f32, -0.2]; 20_000];
        let draw = || sample_units(&means, [-0.5, -1.0], Some(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9)));
        let (a, b) = (draw(), draw());
        assert_eq!(a, b);
        for (k, log_std) in [(0, -0.5f32), (1, -1.0)] {
            let sd = (a.iter().map(|u| (u[k] - means[0][k]).powi(2)).sum::<f32>() / a.len() as f32).sqrt();
            assert!((sd - math::exp(log_std)).abs() < 0.02 * math::exp(log_std), "{sd}");
        }
        assert_eq!(sample_units(&means[..2], [0.0; 2], None), means[..2].to_vec());
    }
}
