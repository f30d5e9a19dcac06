//! The WGAN-GP critic of GAIL / PS-GAIL: an MLP (ReLU, dropout) scoring
//! (observation, action) pairs, trained to separate expert from policy samples
//! with a gradient penalty; its score, normalised adaptively, is the reward.
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
// a section given in part takes the rest from the defaults
#[serde(default, deny_unknown_fields)]
pub struct CriticConfig {
    pub hidden: Vec<i64>,
    pub gradient_penalty: f64,
    pub dropout: f64,
    pub learning_rate: f64,
    /// Epochs per iteration; each draws as many samples as the batch has from the
    /// batch and the replayed ones (the reference's replay memory does so).
    pub epochs: usize,
    /// Policy samples per minibatch (with as many expert samples).
    pub batch: usize,
    /// Policy samples of this many past iterations are replayed to the critic.
    pub replay_iterations: usize,
    /// Gradients are rescaled to at most this global norm.
    #[serde(default = "default_clip_norm")]
    pub clip_norm: f64,
}

fn default_clip_norm() -> f64 {
    40.0
}

impl Default for CriticConfig {
    /// The reference scripts' critic: 128-128-64 ReLU, penalty 2, dropout 0.2, RMSProp lr 4e-4,
    /// 40 epochs of minibatches of 1000, memory of 3 iterations, gradients clipped at norm 40.
    fn default() -> Self {
        CriticConfig { hidden: vec![128, 128, 64], gradient_penalty: 2.0, dropout: 0.2, learning_rate: 4e-4, epochs: 40, batch: 1000, replay_iterations: 3, clip_norm: 40.0 }
    }
}

/// RMSProp as TensorFlow 1 defines it (the reference's optimiser: decay 0.9,
/// no momentum, epsilon 1e-10 inside the root), written out so that its state
/// is tensors a checkpoint can hold.
pub struct RmsProp {
    pub learning_rate: f64,
    /// The running mean of squared gradients, per variable.
    pub mean_square: Vec<Tensor>,
}

impl RmsProp {
    const DECAY: f64 = 0.9;
    const EPSILON: f64 = 1e-10;

    pub fn new(variables: &[Tensor], learning_rate: f64) -> RmsProp {
        // TensorFlow starts the mean square at one, so the first steps are not huge
        RmsProp { learning_rate, mean_square: variables.iter().map(|v| v.ones_like()).collect() }
    }

    /// One step on the gradients the variables hold (then zeroed).
    pub fn step(&mut self, variables: &[Tensor]) {
        tch::no_grad(|| {
            for (v, ms) in variables.iter().zip(&mut self.mean_square) {
                let g = v.grad();
                if !g.defined() {
                    continue;
                }
                *ms = &*ms * Self::DECAY + g.square() * (1.0 - Self::DECAY);
                let update = &g * self.learning_rate / (&*ms + Self::EPSILON).sqrt();
                let mut v = v.shallow_clone();
                let _ = v.f_sub_(&update).expect("a variable and its update have one shape");
                let mut g = g;
                let _ = g.zero_();
            }
        });
    }
}

/// Rescales the gradients to at most `max` global norm; returns the norm before.
fn clip_gradients(variables: &[Tensor], max: f64) -> f64 {
    let norm = tch::no_grad(|| variables.iter().map(|v| v.grad()).filter(|g| g.defined()).map(|g| g.square().sum(Kind::Double).double_value(&[])).sum::<f64>().sqrt());
    if norm > max {
        tch::no_grad(|| {
            for v in variables {
                let mut g = v.grad();
                if g.defined() {
                    let _ = g.f_mul_scalar_(max / norm).expect("scaling a gradient");
                }
            }
        });
    }
    norm
}

/// Inverted dropout (zero with probability `p`, scale the rest by 1 / (1 - p)).
/// libtorch's own draws a Bernoulli per element, 1.3 ms for 1000 x 128 on this
/// machine, more than the layer's matrix product; a uniform draw compared with
/// `p` is the same distribution for 0.5 ms, and the critic runs nine a minibatch.
fn dropout(h: &Tensor, p: f64, train: bool) -> Tensor {
    if !train || p <= 0.0 {
        return h.shallow_clone();
    }
    let keep = h.rand_like().ge(p).to_kind(h.kind()) * (1.0 / (1.0 - p));
    h * keep
}

pub struct Critic {
    vs: nn::VarStore,
    layers: Vec<nn::Linear>,
    out: nn::Linear,
    config: CriticConfig,
    opt: RmsProp,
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
        let opt = RmsProp::new(&vs.trainable_variables(), config.learning_rate);
        Ok(Critic { vs, layers, out, config, opt })
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    /// Scores of a batch [N, input] -> [N]; dropout only when training.
    pub fn score(&self, x: &Tensor, train: bool) -> Tensor {
        let mut h = x.shallow_clone();
        for l in &self.layers {
            h = dropout(&l.forward(&h).relu(), self.config.dropout, train);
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

    /// One optimiser step on a batch of each (gradients clipped); returns the loss.
    pub fn train_batch(&mut self, expert: &Tensor, policy: &Tensor) -> f64 {
        let variables = self.vs.trainable_variables();
        for v in &variables {
            let mut g = v.grad();
            if g.defined() {
                let _ = g.zero_();
            }
        }
        let loss = self.loss(expert, policy);
        loss.backward();
        clip_gradients(&variables, self.config.clip_norm);
        self.opt.step(&variables);
        loss.double_value(&[])
    }

    /// `epochs` epochs as the reference's critic dataset runs them: each draws
    /// `draw` rows (this iteration's sample count) uniformly from `pool` (this
    /// batch and the replayed ones) and trains on them in minibatches of
    /// `batch`, each against as many rows `experts(n)` draws. So an epoch costs
    /// one batch's worth of updates however long the memory is. Returns the
    /// last minibatch's loss and the number of updates.
    pub fn train_epochs(&mut self, pool: &Tensor, draw: usize, mut experts: impl FnMut(usize) -> Tensor) -> (f64, usize) {
        let n = pool.size()[0];
        if n == 0 || draw == 0 {
            return (f64::NAN, 0);
        }
        let batch = self.config.batch.max(1).min(draw);
        let per_epoch = draw.div_ceil(batch);
        let (mut loss, mut updates) = (0.0, 0);
        for _ in 0..self.config.epochs {
            for _ in 0..per_epoch {
                // like the reference, a short last minibatch is filled up with random rows
                let rows = Tensor::randint(n, &[batch as i64], (Kind::Int64, Device::Cpu));
                let p = pool.index_select(0, &rows);
                let e = experts(batch);
                loss = self.train_batch(&e, &p);
                updates += 1;
            }
        }
        (loss, updates)
    }

    /// The optimiser's state, for checkpoints.
    pub fn optimizer(&self) -> &RmsProp {
        &self.opt
    }

    pub fn optimizer_mut(&mut self) -> &mut RmsProp {
        &mut self.opt
    }
}

/// The critic's scores as rewards: centred on the batch's mean (a WGAN critic's
/// offset is arbitrary and drifts between iterations, so no offset may reach
/// the policy) and divided by an exponential moving standard deviation
/// (alpha 0.01, as the reference's reward handler), bias-corrected as Adam's
/// moments are: the first batches, scored by a critic that has not learned
/// yet, have tiny variance, and an average seeded with the first one alone
/// would clip most later rewards for a hundred iterations. Then clipped.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardScale {
    /// The moving average of the batch variances, started at 0 ...
    pub moving: f64,
    /// ... and 1 - (1 - alpha)^batches, its weight so far.
    pub weight: f64,
}

impl RewardScale {
    pub const ALPHA: f64 = 0.01;

    /// The bias-corrected moving variance (None before the first batch).
    pub fn variance(&self) -> Option<f64> {
        (self.weight > 0.0).then(|| self.moving / self.weight)
    }

    /// This batch's rewards from its scores; the share at the clip bounds second.
    pub fn rewards(&mut self, scores: &[f64], clip: f64) -> (Vec<f64>, f64) {
        let n = scores.len().max(1) as f64;
        let mean = scores.iter().sum::<f64>() / n;
        let var = scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n;
        self.moving = (1.0 - Self::ALPHA) * self.moving + Self::ALPHA * var;
        self.weight = (1.0 - Self::ALPHA) * self.weight + Self::ALPHA;
        let std = self.variance().unwrap_or(var).sqrt().max(1e-8);
        let rewards: Vec<f64> = scores.iter().map(|s| ((s - mean) / std).clamp(-clip, clip)).collect();
        let clipped = rewards.iter().filter(|r| r.abs() >= clip).count() as f64 / n;
        (rewards, clipped)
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
    fn rewards_are_centred_scaled_by_a_moving_std_and_clipped() {
        let mut scale = RewardScale::default();
        let (r, clipped) = scale.rewards(&[1.0, 2.0, 3.0, 4.0, 5.0], 10.0);
        // mean 3, variance 2
        assert!(r[2].abs() < 1e-12 && (r[4] - 2.0 / 2f64.sqrt()).abs() < 1e-12 && clipped == 0.0, "{r:?}");
        // the next batch's variance (0.16) is averaged in with the weights of a bias-corrected moving average
        let (r, _) = scale.rewards(&[7.0, 7.0, 7.0, 7.0, 8.0], 10.0);
        let v: f64 = (0.99 * 0.01 * 2.0 + 0.01 * 0.16) / (1.0 - 0.99 * 0.99);
        assert!((r[4] - 0.8 / v.sqrt()).abs() < 1e-12, "{r:?}");
        // after many batches the scale is the recent ones' (alpha 0.01: some hundred)
        for _ in 0..2000 {
            scale.rewards(&[0.0, 4.0], 10.0);
        }
        assert!((scale.variance().unwrap() - 4.0).abs() < 1e-6);
        let (r, clipped) = RewardScale::default().rewards(&[0.0, 0.0, 0.0, 1e9], 1.0);
        assert_eq!((r[3], clipped), (1.0, 0.25));
    }

    #[test]
    fn dropout_zeroes_its_share_and_keeps_the_mean() {
        tch::manual_seed(4);
        let h = Tensor::ones(&[1000, 100], (Kind::Float, Device::Cpu));
        let out = Vec::<f32>::from(&dropout(&h, 0.2, true).view([-1]));
        let zeros = out.iter().filter(|&&v| v == 0.0).count() as f64 / out.len() as f64;
        assert!((zeros - 0.2).abs() < 0.005, "{zeros}");
        assert!(out.iter().all(|&v| v == 0.0 || (v - 1.25).abs() < 1e-6));
        let mean = out.iter().map(|&v| v as f64).sum::<f64>() / out.len() as f64;
        assert!((mean - 1.0).abs() < 0.01, "{mean}");
        // not training: the input itself
        assert_eq!(Vec::<f32>::from(&dropout(&h, 0.2, false).view([-1])), vec![1.0; 100_000]);
    }

    #[test]
    fn a_constant_shift_of_the_scores_changes_no_reward() {
        let scores: Vec<f64> = (0..50).map(|i| ((i * 37) % 11) as f64 * 0.3 - 1.0).collect();
        let (mut a, mut b) = (RewardScale::default(), RewardScale::default());
        for shift in [0.0, 5.0, -40.0] {
            let (ra, _) = a.rewards(&scores, 10.0);
            let (rb, _) = b.rewards(&scores.iter().map(|s| s + 1000.0 + shift).collect::<Vec<_>>(), 10.0);
            assert!(ra.iter().zip(&rb).all(|(x, y)| (x - y).abs() < 1e-9), "shift {shift}");
        }
    }

    #[test]
    fn an_epoch_is_one_batch_of_draws_and_gradients_are_clipped() {
        let config = CriticConfig { hidden: vec![8], epochs: 3, batch: 40, ..CriticConfig::default() };
        let mut critic = Critic::new(2, config, 3).unwrap();
        // a memory of three batches of 100: an epoch still trains on 100 draws
        let pool = Tensor::randn(&[300, 2], (Kind::Float, Device::Cpu)) - 2.0;
        let mut sizes = Vec::new();
        let (loss, updates) = critic.train_epochs(&pool, 100, |n| {
            sizes.push(n);
            Tensor::randn(&[n as i64, 2], (Kind::Float, Device::Cpu)) + 2.0
        });
        assert_eq!(updates, 3 * 3, "3 epochs of ceil(100 / 40) minibatches");
        assert!(sizes.iter().all(|&n| n == 40), "every minibatch is full: {sizes:?}");
        assert!(loss.is_finite());
        assert_eq!(critic.train_epochs(&pool, 0, |n| Tensor::zeros(&[n as i64, 2], (Kind::Float, Device::Cpu))).1, 0);
        // a gradient of norm 5 clipped to 1
        let w = Tensor::zeros(&[2], (Kind::Float, Device::Cpu)).set_requires_grad(true);
        (&w * Tensor::of_slice(&[3.0f32, 4.0])).sum(Kind::Float).backward();
        assert!((clip_gradients(&[w.shallow_clone()], 1.0) - 5.0).abs() < 1e-6);
        let g = Vec::<f32>::from(&w.grad());
        assert!((g[0] - 0.6).abs() < 1e-6 && (g[1] - 0.8).abs() < 1e-6, "{g:?}");
    }
}
