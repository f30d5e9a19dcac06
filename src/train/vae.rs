//! The VAE driver policy (Morton et al. 2017; the driving-styles
//! experiment's first baseline): an encoder of two LSTM layers reads a
//! demonstration's (observation, action) steps and gives the mean and log
//! variance of a `latent`-dimensional Gaussian code; the decoder, the
//! policy, is an MLP (ReLU) from the observation and the code to the mean of
//! a Gaussian over the two actions (in [-1, 1] units of the action box) with
//! a learned log standard deviation. Trained on whole demonstrations to
//! maximise the evidence lower bound: the actions' log-likelihood under a
//! code sampled from the encoder, less `kl_weight` times the code's KL
//! divergence from N(0, I). At test time the encoder reads a burn-in
//! demonstration and its mean is the code.
use tch::nn::{self, Module, OptimizerConfig, RNN};
use tch::{Device, Kind, Tensor};

use std::collections::HashMap;
use std::path::Path;

use crate::control::{ControlError, Controller};
use crate::demonstrations::DemoError;
use crate::env::AgentStep;
use crate::dynamics::{Action, ActionBox};
use crate::features::FEATURE_COUNT;
use crate::policy::styles_net::VaeNet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A dataset of equal-length demonstrations (`style_demos`') as tensors:
/// observations [D, T, 66], actions [D, T, 2] in the action box's [-1, 1]
/// units, and each demonstration's id, in the file's order.
pub fn demonstration_sequences(path: &std::path::Path) -> Result<(Tensor, Tensor, Vec<String>), DemoError> {
    let demos = crate::style_demos::read_demos(path)?;
    let steps = demos.first().map_or(0, |d| d.steps.len());
    if let Some(d) = demos.iter().find(|d| d.steps.len() != steps) {
        return Err(DemoError::Io { file: path.to_path_buf(), message: format!("demonstration '{}' has {} steps, the first {steps}: not one length", d.id, d.steps.len()) });
    }
    let sequences: Vec<&[crate::style_demos::DemoStep]> = demos.iter().map(|d| d.steps.as_slice()).collect();
    let (obs, actions) = crate::policy::step_tensors(&sequences, &ActionBox::default());
    Ok((obs, actions, demos.into_iter().map(|d| d.id).collect()))
}

#[derive(Debug, Clone, PartialEq)]
pub struct VaeConfig {
    /// Units of each of the encoder's two LSTM layers.
    pub encoder_units: i64,
    pub latent: i64,
    pub decoder_hidden: Vec<i64>,
    pub learning_rate: f64,
    pub kl_weight: f64,
}

impl Default for VaeConfig {
    /// The paper's: a 2-D code, a 128-128 decoder; 64 LSTM units, Adam 1e-3, KL weight 1.
    fn default() -> Self {
        VaeConfig { encoder_units: 64, latent: 2, decoder_hidden: vec![128, 128], learning_rate: 1e-3, kl_weight: 1.0 }
    }
}

pub struct DriverVae {
    vs: nn::VarStore,
    encoder: nn::LSTM,
    stats: nn::Linear,
    decoder: nn::Sequential,
    log_std: Tensor,
    optimiser: nn::Optimizer,
    config: VaeConfig,
    /// The observations' z-scoring (from the training demonstrations).
    mean: Tensor,
    std: Tensor,
    observation: i64,
}

/// One evaluation of the bound on a batch, per demonstration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The actions' negative log-likelihood per step (nats).
    pub nll: f64,
    /// The code's KL divergence per step.
    pub kl: f64,
}

impl DriverVae {
    /// A VAE for observations of `observation` values (66 for the
    /// environment's features) z-scored by `mean` / `std`.
    pub fn new(config: VaeConfig, observation: i64, mean: &[f32], std: &[f32], seed: i64) -> Result<DriverVae, tch::TchError> {
        tch::manual_seed(seed);
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let rnn = nn::RNNConfig { num_layers: 2, batch_first: true, ..Default::default() };
        let encoder = nn::lstm(&root / "encoder", observation + 2, config.encoder_units, rnn);
        let stats = nn::linear(&root / "stats", config.encoder_units, 2 * config.latent, Default::default());
        let mut decoder = nn::seq();
        let mut width = observation + config.latent;
        for (i, &h) in config.decoder_hidden.iter().enumerate() {
            decoder = decoder.add(nn::linear(&root / format!("decoder{i}"), width, h, Default::default())).add_fn(|x| x.relu());
            width = h;
        }
        decoder = decoder.add(nn::linear(&root / "action", width, 2, Default::default()));
        let log_std = root.var("log_std", &[2], nn::Init::Const(-0.5));
        let optimiser = nn::Adam::default().build(&vs, config.learning_rate)?;
        Ok(DriverVae { vs, encoder, stats, decoder, log_std, optimiser, config, mean: Tensor::of_slice(mean), std: Tensor::of_slice(std), observation })
    }

    /// A VAE for the environment's 66 features, z-scored from demonstrations `obs` [D, T, 66].
    pub fn for_features(config: VaeConfig, obs: &Tensor, seed: i64) -> Result<DriverVae, tch::TchError> {
        let flat = obs.reshape(&[-1, FEATURE_COUNT as i64]);
        let mean = Vec::<f32>::from(&flat.mean_dim(Some([0i64].as_slice()), false, Kind::Float));
        let std = Vec::<f32>::from(&flat.std_dim(Some([0i64].as_slice()), false, false).clamp_min(1e-3));
        DriverVae::new(config, FEATURE_COUNT as i64, &mean, &std, seed)
    }

    fn normalise(&self, obs: &Tensor) -> Tensor {
        ((obs - &self.mean) / &self.std).clamp(-10.0, 10.0)
    }

    /// The code's mean and log variance for demonstrations: observations
    /// [N, T, obs] and actions [N, T, 2] (box units).
    pub fn encode(&self, obs: &Tensor, actions: &Tensor) -> (Tensor, Tensor) {
        let input = Tensor::cat(&[self.normalise(obs), actions.shallow_clone()], -1);
        let (out, _) = self.encoder.seq(&input);
        let last = out.select(1, -1);
        let s = self.stats.forward(&last);
        let l = self.config.latent;
        (s.narrow(-1, 0, l), s.narrow(-1, l, l))
    }

    /// The policy's mean actions for observations [N, T, obs] under codes [N, latent].
    pub fn decode(&self, obs: &Tensor, code: &Tensor) -> Tensor {
        let t = obs.size()[1];
        let codes = code.unsqueeze(1).expand(&[-1, t, -1], false);
        self.decoder.forward(&Tensor::cat(&[self.normalise(obs), codes], -1))
    }

    /// The bound's two terms on demonstrations, with a code sampled from the encoder.
    fn terms(&self, obs: &Tensor, actions: &Tensor) -> (Tensor, Tensor) {
        let (mu, logvar) = self.encode(obs, actions);
        let code = &mu + (&logvar * 0.5).exp() * mu.randn_like();
        let z = (actions - self.decode(obs, &code)) / self.log_std.exp();
        let per_dim: Tensor = 0.5 * z.square() + &self.log_std + 0.5 * (2.0 * std::f64::consts::PI).ln();
        let nll = per_dim.sum_dim_intlist(Some([-1i64].as_slice()), false, Kind::Float).mean(Kind::Float);
        // per demonstration, spread over its steps as the likelihood is
        let kl_dims: Tensor = 0.5 * (mu.square() + logvar.exp() - &logvar - 1.0);
        let kl = kl_dims.sum_dim_intlist(Some([-1i64].as_slice()), false, Kind::Float).mean(Kind::Float) / obs.size()[1] as f64;
        (nll, kl)
    }

    /// One Adam step on a batch of demonstrations; the bound before it.
    pub fn train_step(&mut self, obs: &Tensor, actions: &Tensor) -> Bound {
        let (nll, kl) = self.terms(obs, actions);
        let loss = &nll + &kl * self.config.kl_weight;
        self.optimiser.backward_step(&loss);
        Bound { nll: nll.double_value(&[]), kl: kl.double_value(&[]) }
    }

    /// The bound on demonstrations, without training.
    pub fn bound(&self, obs: &Tensor, actions: &Tensor) -> Bound {
        tch::no_grad(|| {
            let (nll, kl) = self.terms(obs, actions);
            Bound { nll: nll.double_value(&[]), kl: kl.double_value(&[]) }
        })
    }

    /// The code a burn-in demonstration gives: the encoder's mean, [N, latent].
    pub fn code(&self, obs: &Tensor, actions: &Tensor) -> Tensor {
        tch::no_grad(|| self.encode(obs, actions).0)
    }

    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    pub fn observation(&self) -> i64 {
        self.observation
    }

    /// Writes the weights and the observations' z-scoring (whole, or not at
    /// all); `load` reads the widths back from their shapes.
    pub fn save(&self, path: &Path) -> Result<(), tch::TchError> {
        let mut named: Vec<(String, Tensor)> = self.vs.variables().into_iter().collect();
        named.push(("obs_mean".into(), self.mean.shallow_clone()));
        named.push(("obs_std".into(), self.std.shallow_clone()));
        let refs: Vec<(&str, &Tensor)> = named.iter().map(|(n, t)| (n.as_str(), t)).collect();
        crate::output::write_with(path, |temp| Tensor::save_multi(&refs, temp))
    }

    /// A VAE `save` wrote (its optimiser fresh at the default learning rate).
    pub fn load(path: &Path) -> Result<DriverVae, tch::TchError> {
        let named: std::collections::HashMap<String, Tensor> = Tensor::load_multi(path)?.into_iter().collect();
        let get = |name: &str| named.get(name).ok_or_else(|| tch::TchError::FileFormat(format!("{}: no tensor '{name}' (not a VAE driver file?)", path.display())));
        let stats = get("stats.weight")?.size();
        let decoder_hidden: Vec<i64> = (0..).map_while(|i| named.get(&format!("decoder{i}.weight")).map(|t| t.size()[0])).collect();
        let (mean, std) = (Vec::<f32>::from(get("obs_mean")?), Vec::<f32>::from(get("obs_std")?));
        let config = VaeConfig { encoder_units: stats[1], latent: stats[0] / 2, decoder_hidden, ..VaeConfig::default() };
        let vae = DriverVae::new(config, mean.len() as i64, &mean, &std, 0)?;
        for (name, mut t) in vae.vs.variables() {
            let stored = get(&name)?;
            if stored.size() != t.size() {
                return Err(tch::TchError::FileFormat(format!("{}: '{name}' is {:?}, expected {:?}", path.display(), stored.size(), t.size())));
            }
            tch::no_grad(|| t.copy_(stored));
        }
        Ok(vae)
    }

    pub fn latent(&self) -> i64 {
        self.config.latent
    }

    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// Its forward pass in plain Rust: what drives and reads burn-ins in
    /// `eval --styles`, the same bits on every machine.
    pub fn net(&self) -> VaeNet {
        let weights = crate::policy::net::weights_of(&self.vs);
        VaeNet::new(&weights, Vec::<f32>::from(&self.mean), Vec::<f32>::from(&self.std)).expect("a VAE's own weights")
    }
}

/// The VAE's decoder as a driver: each car drives with the code its
/// burn-in gave (`set_code`), sampling from the decoder's Gaussian or taking
/// its mean.
pub struct VaeDriver {
    net: VaeNet,
    /// Sample (a generator seeded by the episode) or take the mean (None).
    rng: Option<ChaCha8Rng>,
    codes: HashMap<String, Vec<f32>>,
    units: Vec<[f32; 2]>,
    action_box: ActionBox,
}

impl VaeDriver {
    pub fn new(vae: &DriverVae, stochastic: bool) -> VaeDriver {
        VaeDriver { net: vae.net(), rng: stochastic.then(|| ChaCha8Rng::seed_from_u64(0)), codes: HashMap::new(), units: Vec::new(), action_box: ActionBox::default() }
    }

    pub fn set_code(&mut self, id: &str, code: Vec<f32>) {
        self.codes.insert(id.to_string(), code);
    }
}

impl Controller for VaeDriver {
    fn name(&self) -> &str {
        "vae"
    }
    fn reset(&mut self, seed: u64) {
        self.codes.clear();
        if let Some(rng) = &mut self.rng {
            *rng = crate::policy::action_noise(seed);
        }
    }
    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        self.units.clear();
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let codes: Vec<&[f32]> = agents.iter().map(|a| self.codes.get(&a.id).map(Vec::as_slice).ok_or_else(|| ControlError::Failed(format!("vehicle '{}' has no VAE code to drive with", a.id)))).collect::<Result<_, _>>()?;
        let observations: Vec<Vec<f32>> = agents.iter().map(|a| a.observation.features.iter().map(|f| *f as f32).collect()).collect();
        let means = self.net.means(&observations, &codes);
        self.units = crate::policy::sample_units(&means, self.net.log_std(), self.rng.as_mut());
        Ok(self.units.iter().map(|u| self.action_box.from_unit([u[0] as f64, u[1] as f64])).collect())
    }
    fn raw_actions(&self) -> Option<&[[f32; 2]]> {
        Some(&self.units)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Demonstrations of 20 steps of 4 observation values: the action is a
    /// style's linear response to the observation (style 0: +0.6 x0, style 1:
    /// -0.6 x0), plus noise; the style is in no single observation.
    fn synthetic(n: i64, seed: i64) -> (Tensor, Tensor, Vec<i64>) {
        tch::manual_seed(seed);
        let styles = Tensor::randint(2, &[n], (Kind::Int64, Device::Cpu));
        let obs = Tensor::randn(&[n, 20, 4], (Kind::Float, Device::Cpu));
        let sign = (styles.to_kind(Kind::Float) * -2.0 + 1.0).view([n, 1]);
        let a0 = obs.select(2, 0) * &sign * 0.6;
        let actions = Tensor::stack(&[a0, Tensor::zeros(&[n, 20], (Kind::Float, Device::Cpu))], -1) + Tensor::randn(&[n, 20, 2], (Kind::Float, Device::Cpu)) * 0.1;
        (obs, actions, Vec::<i64>::from(&styles))
    }

    #[test]
    fn the_vae_learns_the_actions_and_its_code_tells_the_styles_apart() {
        let (obs, actions, _) = synthetic(128, 1);
        let (test_obs, test_actions, test_styles) = synthetic(128, 2);
        let config = VaeConfig { encoder_units: 32, decoder_hidden: vec![32, 32], learning_rate: 3e-3, ..VaeConfig::default() };
        let mut vae = DriverVae::new(config, 4, &[0.0; 4], &[1.0; 4], 3).unwrap();
        let before = vae.bound(&test_obs, &test_actions);
        for _ in 0..250 {
            vae.train_step(&obs, &actions);
        }
        let after = vae.bound(&test_obs, &test_actions);
        assert!(after.nll < before.nll - 0.5, "held-out NLL per step {} -> {}", before.nll, after.nll);
        // the codes of the two styles sit apart: a midpoint split on the
        // direction between their means classifies the held-out ones
        let code = vae.code(&test_obs, &test_actions);
        let codes: Vec<Vec<f32>> = (0..128).map(|i| Vec::<f32>::from(&code.get(i))).collect();
        let centre = |s: i64| -> Vec<f64> {
            let of: Vec<&Vec<f32>> = codes.iter().zip(&test_styles).filter(|(_, t)| **t == s).map(|(c, _)| c).collect();
            (0..2).map(|k| of.iter().map(|c| c[k] as f64).sum::<f64>() / of.len() as f64).collect()
        };
        let (c0, c1) = (centre(0), centre(1));
        let correct = codes.iter().zip(&test_styles).filter(|(c, s)| {
            let d = |m: &[f64]| (c[0] as f64 - m[0]).powi(2) + (c[1] as f64 - m[1]).powi(2);
            (d(&c1) < d(&c0)) == (**s == 1)
        });
        let accuracy = correct.count() as f64 / 128.0;
        eprintln!("held-out NLL per step {} -> {}, KL {}, style accuracy {accuracy}", before.nll, after.nll, after.kl);
        assert!(accuracy > 0.9, "the code's style accuracy {accuracy}");
        // saved and loaded, it encodes and decodes the same
        let path = std::env::temp_dir().join(format!("sg-vae-{}.pt", std::process::id()));
        vae.save(&path).unwrap();
        let back = DriverVae::load(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!((back.latent(), back.observation()), (vae.latent(), vae.observation()));
        assert!((back.code(&test_obs, &test_actions) - &code).abs().max().double_value(&[]) < 1e-6);
        let decoded = |v: &DriverVae| v.decode(&test_obs, &code);
        assert!((decoded(&back) - decoded(&vae)).abs().max().double_value(&[]) < 1e-6);
        assert!(DriverVae::load(Path::new("/nonexistent/vae.pt")).is_err());
        // its plain-Rust forward pass (what eval --styles runs) gives libtorch's code and actions
        let mut net = vae.net();
        let decoded = decoded(&vae);
        for i in 0..8 {
            let steps: Vec<(Vec<f32>, [f32; 2])> = (0..20).map(|t| (Vec::<f32>::from(&test_obs.get(i).get(t)), <[f32; 2]>::try_from(Vec::<f32>::from(&test_actions.get(i).get(t))).unwrap())).collect();
            let ours = net.code(&steps);
            for (a, b) in ours.iter().zip(&codes[i as usize]) {
                assert!((a - b).abs() < 1e-5, "code {i}: plain Rust {a}, libtorch {b}");
            }
            let theirs = Vec::<f32>::from(&decoded.get(i).get(3));
            let mean = net.means(&[steps[3].0.clone()], &[&codes[i as usize]])[0];
            assert!((mean[0] - theirs[0]).abs() < 1e-5 && (mean[1] - theirs[1]).abs() < 1e-5, "{mean:?} {theirs:?}");
        }
    }
}
