//! The WGAN-GP critic of GAIL / PS-GAIL: an MLP (ReLU, dropout) scoring
//! (observation, action) pairs, trained to separate expert from policy samples
//! with a gradient penalty; its score, normalised adaptively, is the reward.
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticConfig {
    pub hidden: Vec<i64>,
    pub gradient_penalty: f64,
    pub dropout: f64,
    pub learning_rate: f64,
    pub epochs: usize,
    pub batch: usize,
    /// Policy samples of this many past iterations are replayed to the critic.
    pub replay_iterations: usize,
}

impl Default for CriticConfig {
    /// The reference scripts' critic: 128-128-64 ReLU, penalty 2, dropout 0.2, lr 4e-4, 40 epochs, memory of 3 iterations.
    fn default() -> Self {
        CriticConfig { hidden: vec![128, 128, 64], gradient_penalty: 2.0, dropout: 0.2, learning_rate: 4e-4, epochs: 40, batch: 1000, replay_iterations: 3 }
    }
}

pub struct Critic {
    vs: nn::VarStore,
    layers: Vec<nn::Linear>,
    out: nn::Linear,
    config: CriticConfig,
    opt: nn::Optimizer,
}

impl Critic {
    pub fn new(input: i64, config: CriticConfig, seed: u64) -> Result<Critic, tch::TchError> {
        tch::manual_seed(seed as i64);
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let mut layers = Vec::new();
        let mut width = input;
        for (i, &h) in config.hidden.iter().enumerate() {
            layers.push(nn::linear(&root / format!("fc{i}"), width, h, Default::default()));
            width = h;
        }
        let out = nn::linear(&root / "score", width, 1, Default::default());
        let opt = nn::Adam::default().build(&vs, config.learning_rate)?;
        Ok(Critic { vs, layers, out, config, opt })
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    /// Scores of a batch [N, input] -> [N]; dropout only when training.
    pub fn score(&self, x: &Tensor, train: bool) -> Tensor {
        let mut h = x.shallow_clone();
        for l in &self.layers {
            h = l.forward(&h).relu().dropout(self.config.dropout, train);
        }
        self.out.forward(&h).squeeze_dim(-1)
    }

    /// Gradient penalty at points between expert and policy samples (mixing
    /// weights `eps`, [N, 1]): the mean of (|grad_x D(x)| - 1)^2.
    pub fn gradient_penalty(&self, expert: &Tensor, policy: &Tensor, eps: &Tensor, train: bool) -> Tensor {
        let mixed: Tensor = expert * eps + policy * (eps.ones_like() - eps);
        let mixed = mixed.detach().set_requires_grad(true);
        let scores = self.score(&mixed, train).sum(Kind::Float);
        let grad = Tensor::run_backward(&[&scores], &[&mixed], true, true).remove(0);
        let norm = (grad.square().sum_dim_intlist(Some(&[-1i64][..]), false, Kind::Float) + 1e-12).sqrt();
        (norm - 1.0).square().mean(Kind::Float)
    }

    /// The WGAN-GP critic loss (to minimise): expert scores high, policy scores low, smooth in between.
    pub fn loss(&self, expert: &Tensor, policy: &Tensor) -> Tensor {
        let eps = Tensor::rand(&[expert.size()[0], 1], (Kind::Float, Device::Cpu));
        self.score(policy, true).mean(Kind::Float) - self.score(expert, true).mean(Kind::Float)
            + self.config.gradient_penalty * self.gradient_penalty(expert, policy, &eps, true)
    }

    /// One optimiser step on a batch of each; returns the loss.
    pub fn train_batch(&mut self, expert: &Tensor, policy: &Tensor) -> f64 {
        let loss = self.loss(expert, policy);
        self.opt.backward_step(&loss);
        loss.double_value(&[])
    }
}

/// Adaptive normalisation of rewards: running mean and variance (Welford), clipped.
#[derive(Debug, Clone, Default)]
pub struct RewardNormalizer {
    count: f64,
    mean: f64,
    m2: f64,
}

impl RewardNormalizer {
    pub fn update(&mut self, rewards: &[f64]) {
        for &r in rewards {
            self.count += 1.0;
            let d = r - self.mean;
            self.mean += d / self.count;
            self.m2 += d * (r - self.mean);
        }
    }

    pub fn normalize(&self, r: f64, clip: f64) -> f64 {
        let std = if self.count > 1.0 { (self.m2 / (self.count - 1.0)).sqrt().max(1e-8) } else { 1.0 };
        ((r - self.mean) / std).clamp(-clip, clip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_penalty_of_a_linear_critic_is_hand_computable() {
        // D(x) = w . x + b with w = (3, 4): the gradient is w everywhere, |w| = 5, penalty (5 - 1)^2 = 16
        let critic = Critic::new(2, CriticConfig { hidden: Vec::new(), dropout: 0.0, ..CriticConfig::default() }, 1).unwrap();
        tch::no_grad(|| {
            for (name, mut t) in critic.var_store().variables() {
                if name.ends_with("weight") {
                    t.copy_(&Tensor::of_slice(&[3.0f32, 4.0]).view([1, 2]));
                } else {
                    t.copy_(&Tensor::of_slice(&[0.5f32]));
                }
            }
        });
        let expert = Tensor::of_slice(&[1.0f32, 2.0, -1.0, 0.0]).view([2, 2]);
        let policy = Tensor::of_slice(&[0.0f32, 0.0, 3.0, 1.0]).view([2, 2]);
        let eps = Tensor::of_slice(&[0.3f32, 0.9]).view([2, 1]);
        let gp = critic.gradient_penalty(&expert, &policy, &eps, false).double_value(&[]);
        assert!((gp - 16.0).abs() < 1e-4, "{gp}");
        // and the scores are w . x + b
        let s = Vec::<f32>::from(&critic.score(&expert, false));
        assert!((s[0] - 11.5).abs() < 1e-5 && (s[1] + 2.5).abs() < 1e-5, "{s:?}");
    }

    #[test]
    fn the_critic_learns_to_score_experts_higher() {
        let mut critic = Critic::new(2, CriticConfig { hidden: vec![16], ..CriticConfig::default() }, 2).unwrap();
        let expert = Tensor::randn(&[256, 2], (Kind::Float, Device::Cpu)) + 2.0;
        let policy = Tensor::randn(&[256, 2], (Kind::Float, Device::Cpu)) - 2.0;
        for _ in 0..200 {
            critic.train_batch(&expert, &policy);
        }
        let gap = tch::no_grad(|| (critic.score(&expert, false).mean(Kind::Float) - critic.score(&policy, false).mean(Kind::Float)).double_value(&[]));
        assert!(gap > 1.0, "{gap}");
    }

    #[test]
    fn rewards_are_normalised_and_clipped() {
        let mut n = RewardNormalizer::default();
        n.update(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert!(n.normalize(3.0, 10.0).abs() < 1e-12);
        assert!((n.normalize(3.0 + 2.5f64.sqrt(), 10.0) - 1.0).abs() < 1e-9);
        assert_eq!(n.normalize(1e9, 10.0), 10.0);
    }
}
