//! InfoGAIL's posterior Q(z | trajectory): which of `codes` latent codes a
//! trajectory of (observation, action) steps was driven with. An MLP (ReLU)
//! scores each step; a trajectory's log-probabilities are the mean of its
//! steps' log-softmax, so one network serves trajectories of any length and
//! the mutual-information term of a step is its own log Q(z | s, a). Trained
//! by cross-entropy (Adam) on rollouts whose code is known (InfoGAIL samples
//! z, then asks Q to recover it).
use std::path::{Path, PathBuf};

use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::dynamics::Action;
use crate::features::FEATURE_COUNT;
use crate::policy::styles_net::PosteriorNet;
use crate::policy::GaussianPolicy;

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

    /// Writes the weights (whole, or not at all); `load` reads the layer
    /// widths back from their shapes.
    pub fn save(&self, path: &Path) -> Result<(), tch::TchError> {
        crate::output::write_with(path, |temp| self.vs.save(temp))
    }

    /// A posterior `save` wrote, its optimiser fresh at `learning_rate`.
    pub fn load(path: &Path, learning_rate: f64) -> Result<Posterior, tch::TchError> {
        let named: std::collections::HashMap<String, Tensor> = Tensor::load_multi(path)?.into_iter().collect();
        let shape = |name: &str| named.get(name).map(Tensor::size).ok_or_else(|| tch::TchError::FileFormat(format!("{}: no tensor '{name}' (not a posterior file?)", path.display())));
        let first = shape("layer0.weight").or_else(|_| shape("logits.weight"))?;
        let hidden: Vec<i64> = (0..).map_while(|i| named.get(&format!("layer{i}.weight")).map(|t| t.size()[0])).collect();
        let codes = shape("logits.weight")?[0];
        let q = Posterior::new(first[1], codes, &hidden, learning_rate, 0)?;
        for (name, mut t) in q.vs.variables() {
            let stored = named.get(&name).ok_or_else(|| tch::TchError::FileFormat(format!("{}: no tensor '{name}'", path.display())))?;
            if stored.size() != t.size() {
                return Err(tch::TchError::FileFormat(format!("{}: '{name}' is {:?}, expected {:?}", path.display(), stored.size(), t.size())));
            }
            tch::no_grad(|| t.copy_(stored));
        }
        Ok(q)
    }

    /// log Q(z | burn-in) of one burn-in demonstration (observations and the
    /// expert's actions), its steps read as `policy` reads observations and
    /// units actions.
    pub fn burn_in_log_probs(&self, policy: &GaussianPolicy, burn_in: &[([f32; FEATURE_COUNT], Action)]) -> Vec<f64> {
        // in plain Rust (`PosteriorNet`): a code drawn at a takeover replays on every machine
        let n = &policy.meta().normalization;
        let steps: Vec<Vec<f32>> = burn_in.iter().map(|(obs, action)| PosteriorNet::step_input(obs, policy.to_unit(action), &n.mean, &n.std)).collect();
        PosteriorNet::new(&crate::policy::net::weights_of(&self.vs)).expect("a posterior's own weights").log_probs(&steps)
    }

    /// One step's input: its normalised observation and its action in the
    /// policy's unit box, side by side ([N, 66 + 2]).
    pub fn step_input(normed_obs: &Tensor, units: &Tensor) -> Tensor {
        Tensor::cat(&[normed_obs, units], -1)
    }
}

/// A code drawn from log-probabilities over the codes.
pub fn draw_code(log_probs: &[f64], rng: &mut impl rand::Rng) -> i64 {
    let mut u: f64 = rng.gen::<f64>();
    for (z, lp) in log_probs.iter().enumerate() {
        u -= lp.exp();
        if u < 0.0 {
            return z as i64;
        }
    }
    log_probs.len() as i64 - 1
}

/// The posterior's file beside a policy file: `policy.pt` has
/// `posterior.pt`, `policy-00050.pt` `posterior-00050.pt`.
pub fn file_beside(policy: &Path) -> PathBuf {
    let stem = policy.file_stem().and_then(|s| s.to_str()).unwrap_or("policy");
    let rest = stem.strip_prefix("policy").unwrap_or(stem);
    policy.with_file_name(format!("posterior{rest}.pt"))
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
        // saved and loaded, it answers the same
        let path = std::env::temp_dir().join(format!("sg-posterior-{}.pt", std::process::id()));
        q.save(&path).unwrap();
        let back = Posterior::load(&path, 1e-3).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!((back.codes, back.input), (4, 6));
        assert!((back.log_probs(&test_x) - q.log_probs(&test_x)).abs().max().double_value(&[]) < 1e-6);
        // its plain-Rust forward pass (what reads a takeover's burn-in) gives libtorch's log-probabilities
        let mut net = PosteriorNet::new(&crate::policy::net::weights_of(q.var_store())).unwrap();
        let theirs = q.log_probs(&test_x);
        for i in 0..8 {
            let steps: Vec<Vec<f32>> = (0..20).map(|t| Vec::<f32>::from(&test_x.get(i).get(t))).collect();
            for (a, b) in net.log_probs(&steps).iter().zip(Vec::<f64>::from(&theirs.get(i).to_kind(Kind::Double))) {
                assert!((a - b).abs() < 1e-5, "trajectory {i}: plain Rust {a}, libtorch {b}");
            }
        }
        assert_eq!(file_beside(Path::new("out/policy-00050.pt")), Path::new("out/posterior-00050.pt"));
    }
}
