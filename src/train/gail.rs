//! GAIL and PS-GAIL: every controlled vehicle of a scene acts from one shared
//! policy and its experience is pooled; a WGAN-GP critic scores (observation,
//! action) pairs against the experts' and its normalised score is the reward
//! (plus the RAIL penalties when enabled); a value baseline and generalised
//! advantage estimation feed a TRPO step. The agent curriculum adds agents
//! every few iterations. Recurrent policies are trained over each car's
//! whole sequence (from a zero state at its takeover). Rollouts: `rollout.rs`.
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use super::critic::{Critic, RewardNormalizer};
use super::rollout::{Job, Rollouts, Trajectory, Transition};
use super::trpo;
use super::{initial_policy, RailConfig, TrainConfig, TrainError, ValueConfig};
use crate::demonstrations::{self, DemoRecord};
use crate::dynamics::Action;
use crate::features::{Events, FEATURE_COUNT, HARD_BRAKE, OFF_ROAD_EDGE};
use crate::policy::{GaussianPolicy, Normalization, TrainingInfo};

impl RailConfig {
    /// The paper's penalty for the state a transition ends in: the maximum of
    /// the active ones. `accel` and `road_edge` (the nearer road-edge distance)
    /// feed the smooth ramps.
    pub fn penalty(&self, events: &Events, accel: f64, road_edge: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let r = self.penalty;
        let (brake, off_road) = if self.smooth {
            let brake = ((-2.0 - accel) / (-2.0 - HARD_BRAKE)).clamp(0.0, 1.0) * 0.5 * r;
            let off = ((0.5 - road_edge) / (0.5 - OFF_ROAD_EDGE)).clamp(0.0, 1.0) * r;
            (brake, off)
        } else {
            ((events.hard_brake as u8 as f64) * 0.5 * r, (events.off_road as u8 as f64) * r)
        };
        let collision = if events.collision { r } else { 0.0 };
        collision.max(off_road).max(brake)
    }
}

/// One line of the training log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IterationLog {
    pub iteration: usize,
    pub samples: usize,
    pub agents: usize,
    pub rollout_seconds: f64,
    pub critic_seconds: f64,
    pub policy_seconds: f64,
    pub critic_loss: f64,
    pub kl: f64,
    pub mean_reward: f64,
    pub collision_rate: f64,
    pub off_road_rate: f64,
    pub hard_brake_rate: f64,
    /// Mean distance to the log on NGSIM scenes (NaN on SUMO scenes).
    pub position_error: f64,
}

/// A small value network on normalised observations.
struct ValueNet {
    /// Owns the variables the layers and the optimiser use.
    _vs: nn::VarStore,
    layers: Vec<nn::Linear>,
    opt: nn::Optimizer,
}

impl ValueNet {
    fn new(config: &ValueConfig) -> Result<ValueNet, TrainError> {
        let vs = nn::VarStore::new(Device::Cpu);
        let mut layers = Vec::new();
        let mut w = FEATURE_COUNT as i64;
        for (i, &h) in config.hidden.iter().chain(std::iter::once(&1)).enumerate() {
            layers.push(nn::linear(&vs.root() / format!("v{i}"), w, h, Default::default()));
            w = h;
        }
        let opt = nn::Adam::default().build(&vs, config.learning_rate)?;
        Ok(ValueNet { _vs: vs, layers, opt })
    }

    fn forward(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h);
            if i + 1 < self.layers.len() {
                h = h.tanh();
            }
        }
        h.squeeze_dim(-1)
    }
}

/// Trains a policy with GAIL / PS-GAIL (and RAIL when enabled).
/// `resume`: continue from a policy file (its weights, normalisation and
/// iteration count; the critic and the value baseline start afresh).
/// `stop` is asked after every iteration (a signal, a wall-time limit): when
/// it says so, training ends with the policy of the last finished iteration.
pub fn train(
    config: &TrainConfig,
    out: &std::path::Path,
    resume: Option<&std::path::Path>,
    workers: usize,
    stop: impl Fn() -> bool,
    mut on_iteration: impl FnMut(&IterationLog),
) -> Result<(GaussianPolicy, Vec<IterationLog>), TrainError> {
    let g = config.gail.as_ref().ok_or_else(|| TrainError::Config { file: config.source.clone().unwrap_or_default(), message: "the [gail] section is missing".into() })?;
    let bad = |m: String| TrainError::Config { file: "[gail.scenes]".into(), message: m };
    let (_, records) = demonstrations::open(&config.data.demonstrations)?;
    let experts: Vec<DemoRecord> = records.collect::<Result<_, _>>()?;
    if experts.is_empty() {
        return Err(TrainError::Io { file: config.data.demonstrations.clone(), message: "the demonstration dataset is empty".into() });
    }
    let (mut policy, done) = initial_policy(config, resume, || Normalization::fit(experts.iter().map(|r| &r.features)))?;
    let first_iteration = done + 1;
    let normalization = policy.meta().normalization.clone();
    let mut critic = Critic::new(FEATURE_COUNT as i64 + 2, g.critic.clone(), crate::seed::derive(config.seed, 1))?;
    let mut value = ValueNet::new(&g.value)?;
    let mut rewards_norm = RewardNormalizer::default();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);

    let mut rollouts = Rollouts::open(config, workers, out)?;
    let mut memory: Vec<Tensor> = Vec::new();
    let mut logs = Vec::new();
    // episodes are numbered from the first iteration of this run on; each
    // one's seed is derived from (config seed, episode number)
    let mut episode = (first_iteration as u64).wrapping_mul(1 << 32);
    for iteration in first_iteration..first_iteration + g.iterations {
        let agents = (g.agents + g.curriculum_step * ((iteration - first_iteration) / g.curriculum_every.max(1))).min(g.max_agents.max(g.agents));
        // 1. rollouts
        let t0 = Instant::now();
        let mut trajectories: Vec<Trajectory> = Vec::new();
        let (mut samples, mut errors, mut error_n) = (0usize, 0.0, 0usize);
        let policy_file = rollouts.publish(&policy)?;
        while samples < g.batch {
            // one episode per worker and round; seeds fixed by the episode count,
            // so a run is reproducible for a given worker count
            let jobs: Vec<Job> = (0..rollouts.parallelism()).map(|k| Job { seed: crate::seed::derive(config.seed, episode + k as u64), agents }).collect();
            episode += jobs.len() as u64;
            let episodes = rollouts.collect(&policy, &policy_file, &jobs, g.horizon)?;
            let before = samples;
            for e in episodes {
                samples += e.trajectories.iter().map(|t| t.steps.len()).sum::<usize>();
                errors += e.error_sum;
                error_n += e.error_count;
                trajectories.extend(e.trajectories);
            }
            if samples == before {
                break;
            }
        }
        // the round that crossed the batch overshoots it by up to a round: cut back
        cut_to_batch(&mut trajectories, g.batch);
        let rollout_seconds = t0.elapsed().as_secs_f64();
        let steps: Vec<&Transition> = trajectories.iter().flat_map(|t| &t.steps).collect();
        let n = steps.len();
        if n == 0 {
            return Err(bad("the scenes gave no controlled vehicle to train on".into()));
        }
        let obs = Tensor::of_slice(&steps.iter().flat_map(|s| s.obs.iter().copied()).collect::<Vec<f32>>()).view([n as i64, FEATURE_COUNT as i64]);
        let units = Tensor::of_slice(&steps.iter().flat_map(|s| s.unit).collect::<Vec<f32>>()).view([n as i64, 2]);
        let normed = normalize(&obs, &normalization);

        // 2. critic: policy samples of the last iterations against as many expert samples
        let t1 = Instant::now();
        memory.push(Tensor::cat(&[&normed, &units], 1));
        if memory.len() > g.critic.replay_iterations.max(1) {
            drop(memory.remove(0));
        }
        let pool = Tensor::cat(&memory, 0);
        let mut critic_loss = 0.0;
        let batch = g.critic.batch.max(1) as i64;
        for _ in 0..g.critic.epochs {
            let p = pool.index_select(0, &Tensor::randint(pool.size()[0], &[batch], (Kind::Int64, Device::Cpu)));
            let e = expert_batch(&experts, &policy, &normalization, batch as usize, &mut rng);
            critic_loss = critic.train_batch(&e, &p);
        }
        let critic_seconds = t1.elapsed().as_secs_f64();

        // 3. rewards, values, advantages
        let t2 = Instant::now();
        let scores: Vec<f32> = Vec::<f32>::from(&tch::no_grad(|| critic.score(&Tensor::cat(&[&normed, &units], 1), false)));
        rewards_norm.update(&scores.iter().map(|&s| s as f64).collect::<Vec<_>>());
        let rewards: Vec<f64> = steps.iter().zip(&scores).map(|(s, &c)| rewards_norm.normalize(c as f64, g.reward_clip) - g.rail.penalty(&s.events, s.accel, s.road_edge)).collect();
        let mean_reward = rewards.iter().sum::<f64>() / n as f64;
        let values: Vec<f32> = Vec::<f32>::from(&tch::no_grad(|| value.forward(&normed)));
        let (advantages, returns) = gae(&trajectories, &rewards, &values, g.discount, g.gae_lambda, |tail| {
            let t = normalize(&Tensor::of_slice(tail).view([1, FEATURE_COUNT as i64]), &normalization);
            tch::no_grad(|| value.forward(&t).double_value(&[0]))
        });
        let ret = Tensor::of_slice(&returns.iter().map(|&r| r as f32).collect::<Vec<_>>());
        for _ in 0..g.value.epochs {
            let loss = (value.forward(&normed) - &ret).square().mean(Kind::Float);
            value.opt.backward_step(&loss);
        }
        let adv = Tensor::of_slice(&advantages.iter().map(|&a| a as f32).collect::<Vec<_>>());
        let adv = (&adv - adv.mean(Kind::Float)) / (adv.std(true) + 1e-8);

        // 4. TRPO; a recurrent policy sees each car's whole sequence from a zero state
        let (batch_obs, mask) = if policy.is_recurrent() { padded(&trajectories) } else { (obs.shallow_clone(), None) };
        // the policy's means in the order of the flat samples
        let means = |p: &GaussianPolicy| -> Tensor {
            let m = p.mean(&batch_obs);
            match &mask {
                Some(mask) => m.masked_select(&mask.unsqueeze(-1)).view([-1, 2]),
                None => m,
            }
        };
        let old_mean = tch::no_grad(|| means(&policy));
        let old_log_std = policy.log_std().detach().copy();
        let old_logp = tch::no_grad(|| policy.log_prob(&old_mean, &units));
        let params = policy.var_store().trainable_variables();
        let surrogate = || {
            let logp = policy.log_prob(&means(&policy), &units);
            ((logp - &old_logp).exp() * &adv).mean(Kind::Float)
        };
        let kl = || {
            let mean = means(&policy);
            let log_std = policy.log_std();
            let var_ratio = ((&old_log_std - log_std) * 2.0).exp();
            let diff = (&old_mean - &mean) / log_std.exp();
            let per_dim: Tensor = (log_std - &old_log_std) + 0.5 * (var_ratio + diff.square()) - 0.5;
            per_dim.sum_dim_intlist(Some(&[-1i64][..]), false, Kind::Float).mean(Kind::Float)
        };
        let step = trpo::step(&params, &surrogate, &kl, &g.trpo);
        let policy_seconds = t2.elapsed().as_secs_f64();

        let count = |f: fn(&Events) -> bool| steps.iter().filter(|s| f(&s.events)).count() as f64 / n as f64;
        let line = IterationLog {
            iteration,
            samples: n,
            agents,
            rollout_seconds,
            critic_seconds,
            policy_seconds,
            critic_loss,
            kl: step.kl,
            mean_reward,
            collision_rate: count(|e| e.collision),
            off_road_rate: count(|e| e.off_road),
            hard_brake_rate: count(|e| e.hard_brake),
            position_error: if error_n > 0 { errors / error_n as f64 } else { f64::NAN },
        };
        on_iteration(&line);
        logs.push(line);
        if g.checkpoint_every > 0 && iteration % g.checkpoint_every == 0 {
            set_info(&mut policy, config, iteration);
            policy.save(&out.join(format!("policy-{iteration:05}.pt")))?;
        }
        if stop() {
            break;
        }
    }
    set_info(&mut policy, config, logs.last().map_or(done, |l| l.iteration));
    Ok((policy, logs))
}

fn set_info(policy: &mut GaussianPolicy, config: &TrainConfig, iterations: usize) {
    let rail = config.gail.as_ref().is_some_and(|g| g.rail.enabled);
    policy.set_training_info(TrainingInfo {
        method: if rail { "rail".into() } else { config.method.name().into() },
        data: config.data.demonstrations.display().to_string(),
        iterations,
        seed: config.seed,
        metrics: Default::default(),
    });
}

fn normalize(obs: &Tensor, n: &Normalization) -> Tensor {
    ((obs - Tensor::of_slice(&n.mean)) / Tensor::of_slice(&n.std)).clamp(-10.0, 10.0)
}

/// Trajectories as a zero-padded batch [B, T, 66] of raw observations and the
/// mask [B, T] of real steps (its row-major order is the order of the flat samples).
fn padded(trajectories: &[Trajectory]) -> (Tensor, Option<Tensor>) {
    let b = trajectories.len() as i64;
    let t = trajectories.iter().map(|t| t.steps.len()).max().unwrap_or(0) as i64;
    let mut obs = vec![0f32; (b * t) as usize * FEATURE_COUNT];
    let mut mask = vec![false; (b * t) as usize];
    for (i, tr) in trajectories.iter().enumerate() {
        for (k, s) in tr.steps.iter().enumerate() {
            let at = i * t as usize + k;
            obs[at * FEATURE_COUNT..(at + 1) * FEATURE_COUNT].copy_from_slice(&s.obs);
            mask[at] = true;
        }
    }
    (Tensor::of_slice(&obs).view([b, t, FEATURE_COUNT as i64]), Some(Tensor::of_slice(&mask).view([b, t])))
}

/// Expert (normalised observation, action in policy units) rows.
fn expert_batch(experts: &[DemoRecord], policy: &GaussianPolicy, n: &Normalization, count: usize, rng: &mut impl Rng) -> Tensor {
    let (mut obs, mut act) = (Vec::with_capacity(count * FEATURE_COUNT), Vec::with_capacity(count * 2));
    for _ in 0..count {
        let r = &experts[rng.gen_range(0..experts.len())];
        obs.extend(r.features);
        act.extend(policy.to_unit(&Action { accel: r.action[0] as f64, turn_rate: r.action[1] as f64 }));
    }
    let obs = normalize(&Tensor::of_slice(&obs).view([count as i64, FEATURE_COUNT as i64]), n);
    Tensor::cat(&[obs, Tensor::of_slice(&act).view([count as i64, 2])], 1)
}

/// Keeps the first `batch` agent-steps, in the (deterministic) order the
/// trajectories came in: later trajectories are dropped, and the one that
/// crosses the batch is cut and bootstrapped from the observation it was cut at.
fn cut_to_batch(trajectories: &mut Vec<Trajectory>, batch: usize) {
    let mut kept = 0;
    for (i, t) in trajectories.iter_mut().enumerate() {
        if kept + t.steps.len() >= batch {
            let keep = batch - kept;
            if keep < t.steps.len() {
                t.tail = Some(t.steps[keep].obs.clone());
                t.steps.truncate(keep);
            }
            let end = if keep == 0 { i } else { i + 1 };
            trajectories.truncate(end);
            return;
        }
        kept += t.steps.len();
    }
}

/// Generalised advantage estimation over each trajectory (bootstrapped with
/// the value of the tail observation where the horizon cut it).
fn gae(trajectories: &[Trajectory], rewards: &[f64], values: &[f32], gamma: f64, lambda: f64, tail_value: impl Fn(&[f32]) -> f64) -> (Vec<f64>, Vec<f64>) {
    let (mut adv, mut ret) = (vec![0.0; rewards.len()], vec![0.0; rewards.len()]);
    let mut start = 0;
    for t in trajectories {
        let len = t.steps.len();
        let mut next_value = t.tail.as_deref().map_or(0.0, &tail_value);
        let mut running = 0.0;
        for k in (start..start + len).rev() {
            let delta = rewards[k] + gamma * next_value - values[k] as f64;
            running = delta + gamma * lambda * running;
            adv[k] = running;
            ret[k] = running + values[k] as f64;
            next_value = values[k] as f64;
        }
        start += len;
    }
    (adv, ret)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rail_penalties_binary_and_smooth() {
        let binary = RailConfig { enabled: true, penalty: 100.0, smooth: false };
        let both = Events { collision: true, off_road: true, hard_brake: true, left_network: false };
        assert_eq!(binary.penalty(&both, -3.5, -0.5), 100.0, "the maximum of the active penalties");
        assert_eq!(binary.penalty(&Events { hard_brake: true, ..Events::default() }, -3.5, 2.0), 50.0);
        assert_eq!(binary.penalty(&Events::default(), 0.0, 2.0), 0.0);
        let smooth = RailConfig { smooth: true, ..binary.clone() };
        // half way from -2 to -3 m/s^2: a quarter of R
        assert!((smooth.penalty(&Events::default(), -2.5, 2.0) - 25.0).abs() < 1e-9);
        // 0.2 m from the edge: (0.5 - 0.2) / 0.6 of R
        assert!((smooth.penalty(&Events::default(), 0.0, 0.2) - 50.0).abs() < 1e-9);
        assert_eq!(RailConfig::default().penalty(&both, -5.0, -1.0), 0.0, "off unless enabled");
    }

    #[test]
    fn a_batch_is_cut_to_its_size_and_the_cut_trajectory_bootstraps() {
        let t = |n: usize| Trajectory {
            steps: (0..n).map(|k| Transition { obs: vec![k as f32; FEATURE_COUNT], unit: [0.0; 2], events: Events::default(), accel: 0.0, road_edge: 1.0 }).collect(),
            tail: None,
        };
        let mut trajs = vec![t(3), t(4), t(5)];
        cut_to_batch(&mut trajs, 6);
        assert_eq!(trajs.iter().map(|t| t.steps.len()).collect::<Vec<_>>(), vec![3, 3]);
        assert_eq!(trajs[0].tail, None, "an uncut trajectory keeps its end");
        assert_eq!(trajs[1].tail.as_deref().map(|o| o[0]), Some(3.0), "bootstrapped from the 4th observation");
        let mut exact = vec![t(3), t(3), t(2)];
        cut_to_batch(&mut exact, 6);
        assert_eq!((exact.len(), exact[1].tail.clone()), (2, None), "a batch that ends with a trajectory cuts nothing");
        let mut short = vec![t(3)];
        cut_to_batch(&mut short, 10);
        assert_eq!(short[0].steps.len(), 3, "fewer samples than the batch: all kept");
    }

    #[test]
    fn gae_discounts_and_bootstraps() {
        let t = |n: usize, tail: bool| Trajectory {
            steps: (0..n).map(|_| Transition { obs: vec![0.0; FEATURE_COUNT], unit: [0.0; 2], events: Events::default(), accel: 0.0, road_edge: 1.0 }).collect(),
            tail: tail.then(|| vec![0.0; FEATURE_COUNT]),
        };
        let trajs = vec![t(2, false), t(1, true)];
        let (adv, ret) = gae(&trajs, &[1.0, 1.0, 1.0], &[0.0, 0.0, 0.0], 0.5, 1.0, |_| 4.0);
        // first trajectory ends: returns 1 + 0.5, 1; second is cut: 1 + 0.5 * 4
        assert_eq!(ret, vec![1.5, 1.0, 3.0]);
        assert_eq!(adv, ret);
    }
}
