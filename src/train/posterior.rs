//! InfoGAIL's posterior Q(z | trajectory): which of `codes` latent codes a
//! trajectory of (observation, action) steps was driven with. An MLP (ReLU)
//! scores each step; a trajectory's log-probabilities are the mean of its
//! steps' log-softmax, so one network serves trajectories of any length and
//! the mutual-information term of a step is its own log Q(z | s, a). Trained
//! by cross-entropy (Adam) on rollouts whose code is known (InfoGAIL samples
//! z, then asks Q to recover it).
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

pub struct Posterior {
    vs: nn::VarStore,
    net: nn::Sequential,
    optimiser: nn::Optimizer,
    pub codes: i64,
    pub input: i64,
}

impl Posterior {
    /// A posterior over `codes` codes for steps of `input` values, hidden
    /// layers `hidden`, Adam at `learning_rate`; the weights drawn by `seed`.
    pub fn new(input: i64, codes: i64, hidden: &[i64], learning_rate: f64, seed: i64) -> Result<Posterior, tch::TchError> {
        tch::manual_seed(seed);
        let vs = nn::VarStore::new(Device::Cpu);
        let mut net = nn::seq();
        let mut width = input;
        for (i, &h) in hidden.iter().enumerate() {
            net = net.add(nn::linear(vs.root() / format!("layer{i}"), width, h, Default::default())).add_fn(|x| x.relu());
            width = h;
        }
        net = net.add(nn::linear(vs.root() / "logits", width, codes, Default::default()));
        let optimiser = nn::Adam::default().build(&vs, learning_rate)?;
        Ok(Posterior { vs, net, optimiser, codes, input })
    }

    /// Per-step log Q(z | s, a): [N, T, codes] from steps [N, T, input].
    pub fn step_log_probs(&self, steps: &Tensor) -> Tensor {
        self.net.forward(steps).log_softmax(-1, Kind::Float)
    }

    /// log Q(z | trajectory) per trajectory: [N, codes], the mean over its steps.
    pub fn log_probs(&self, steps: &Tensor) -> Tensor {
        self.step_log_probs(steps).mean_dim(Some([1i64].as_slice()), false, Kind::Float)
    }

    /// One cross-entropy step on trajectories `steps` [N, T, input] of known
    /// codes `codes` [N] (int64); returns the loss before the step.
    pub fn train_step(&mut self, steps: &Tensor, codes: &Tensor) -> f64 {
        let loss = self.log_probs(steps).nll_loss(codes);
        self.optimiser.backward_step(&loss);
        loss.double_value(&[])
    }

    /// The most likely code of each trajectory: [N] (int64).
    pub fn predict(&self, steps: &Tensor) -> Tensor {
        tch::no_grad(|| self.log_probs(steps).argmax(-1, false))
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Trajectories of 20 steps of 6 values, N(0, 1) but for a shift of 1.2
    /// in the value code z names and of -1.2 in the one after it: four codes
    /// that no single step gives away, a trajectory does.
    fn synthetic(n: i64, seed: i64) -> (Tensor, Tensor) {
        tch::manual_seed(seed);
        let codes = Tensor::randint(4, &[n], (Kind::Int64, Device::Cpu));
        let noise = Tensor::randn(&[n, 20, 6], (Kind::Float, Device::Cpu));
        let up = codes.one_hot(6).to_kind(Kind::Float);
        let down = (&codes + 1).one_hot(6).to_kind(Kind::Float);
        let shift = (up - down) * 1.2;
        (noise + shift.unsqueeze(1), codes)
    }

    fn accuracy(q: &Posterior, x: &Tensor, z: &Tensor) -> f64 {
        q.predict(x).eq_tensor(z).to_kind(Kind::Float).mean(Kind::Float).double_value(&[])
    }

    #[test]
    fn the_posterior_learns_to_recover_known_codes() {
        let (train_x, train_z) = synthetic(512, 1);
        let (test_x, test_z) = synthetic(256, 2);
        let mut q = Posterior::new(6, 4, &[32, 32], 3e-3, 7).unwrap();
        let before = accuracy(&q, &test_x, &test_z);
        let first = q.train_step(&train_x, &train_z);
        let mut last = first;
        for _ in 0..300 {
            last = q.train_step(&train_x, &train_z);
        }
        let after = accuracy(&q, &test_x, &test_z);
        assert!(last < 0.5 * first, "cross-entropy {first} -> {last}");
        assert!(after > 0.9, "held-out accuracy {before} -> {after}");
        assert!(before < 0.5, "an untrained posterior should not know the codes: {before}");
        // a step's log-probabilities are a distribution over the codes
        let p = q.step_log_probs(&test_x).exp().sum_dim_intlist(Some([-1i64].as_slice()), false, Kind::Float);
        assert!((p - 1.0).abs().max().double_value(&[]) < 1e-5);
    }
}
