//! GAIL and PS-GAIL: every controlled vehicle of a scene acts from one shared
//! policy and its experience is pooled; a WGAN-GP critic scores (observation,
//! action) pairs against the experts' and its normalised score is the reward
//! (plus the RAIL penalties when enabled); a value baseline and generalised
//! advantage estimation feed a TRPO step. The agent curriculum adds agents
//! every few iterations. Recurrent policies are trained over each car's
//! whole sequence (from a zero state at its takeover). Rollouts: `rollout.rs`.
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::{Kind, Tensor};

use super::critic::{Critic, RewardScale};
use super::posterior::{self, Posterior};
use super::rollout::{Job, Learner, RolloutTimings, Rollouts, Trajectory, Transition};
use super::trpo;
use super::value::{ValueFit, ValueFunction};
use super::{initial_policy, GailConfig, RailConfig, TrainConfig, TrainError};
use crate::demonstrations::{self, DemoRecord};
use crate::dynamics::Action;
use crate::features::{Events, FEATURE_COUNT, HARD_BRAKE, OFF_ROAD_EDGE};
use crate::policy::{GaussianPolicy, Normalization, PolicyMeta, TrainingInfo};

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
    /// Critic minibatch updates this iteration.
    pub critic_updates: usize,
    pub kl: f64,
    pub mean_reward: f64,
    /// Share of the critic's rewards at the clip bounds.
    pub reward_clipped: f64,
    /// Explained variance of the value baseline on this batch's returns, before and after its refit.
    pub value_ev_before: f64,
    pub value_ev_after: f64,
    /// Cars that left the network before the horizon (truncations, bootstrapped).
    pub truncated: usize,
    pub collision_rate: f64,
    pub off_road_rate: f64,
    pub hard_brake_rate: f64,
    /// Mean distance to the log on NGSIM scenes (NaN on SUMO scenes).
    pub position_error: f64,
    /// The same with the mean action on the fixed evaluation scenes at a fixed number of
    /// cars (`[gail.evaluation]`), after this iteration's step; NaN when not evaluated.
    pub eval_position_error: f64,
    /// InfoGAIL's mutual-information lower bound on this batch, nats: the
    /// mean of log Q(z | s, a) + log(codes) over its steps, by the posterior
    /// before it trains on them (0: Q cannot tell the codes apart); NaN
    /// without a latent code.
    pub mi_bound: f64,
    /// Where the iteration's time went (the training benchmark prints it; not in the CSV).
    #[serde(skip)]
    pub split: IterationSplit,
}

/// Seconds per part of an iteration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IterationSplit {
    /// Summed over the episodes (in parallel on the workers).
    pub episodes: RolloutTimings,
    /// Processes the episodes ran in.
    pub parallelism: usize,
    /// The critic's scoring of the batch, GAE, the value refit, TRPO's gradient and
    /// conjugate gradient, its line search, the critic's training.
    pub scoring: f64,
    pub gae: f64,
    pub value_fit: f64,
    pub cg: f64,
    pub line_search: f64,
    pub critic: f64,
}

impl IterationLog {
    pub const CSV_HEADER: &'static str = "iteration,samples,agents,rollout_s,critic_s,policy_s,critic_loss,critic_updates,kl,mean_reward,reward_clipped,value_ev_before,value_ev_after,truncated,collision_rate,off_road_rate,hard_brake_rate,position_error,eval_position_error,mi_bound";

    /// The line's CSV row (with its newline), in `CSV_HEADER`'s order.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{:.3},{:.3},{:.3},{:.5},{},{:.6},{:.4},{:.4},{:.4},{:.4},{},{:.5},{:.5},{:.5},{:.3},{:.3},{:.4}\n",
            self.iteration,
            self.samples,
            self.agents,
            self.rollout_seconds,
            self.critic_seconds,
            self.policy_seconds,
            self.critic_loss,
            self.critic_updates,
            self.kl,
            self.mean_reward,
            self.reward_clipped,
            self.value_ev_before,
            self.value_ev_after,
            self.truncated,
            self.collision_rate,
            self.off_road_rate,
            self.hard_brake_rate,
            self.position_error,
            self.eval_position_error,
            self.mi_bound
        )
    }
}

/// What a run carries from one iteration to the next, all of which a
/// checkpoint holds (`TrainerState::save`), so that a resumed run continues
/// the one it resumes exactly.
pub struct TrainerState {
    pub policy: GaussianPolicy,
    critic: Critic,
    value: ValueFunction,
    reward_scale: RewardScale,
    /// Policy samples (normalised observation, unit action) of the last iterations, for the critic.
    memory: Vec<Tensor>,
    /// The policy's iterations when adversarial training began (the curriculum counts from there).
    started_after: usize,
    /// InfoGAIL's Q(z | s, a), for a policy that reads a latent code.
    pub posterior: Option<Posterior>,
}

/// The trainer state's files beside a policy file: `policy.pt` has
/// `trainer.pt` and `trainer.json`, `policy-00050.pt` `trainer-00050.*`.
pub fn trainer_state_files(policy: &Path) -> Option<(PathBuf, PathBuf)> {
    let stem = policy.file_stem()?.to_str()?;
    let rest = stem.strip_prefix("policy")?;
    Some((policy.with_file_name(format!("trainer{rest}.pt")), policy.with_file_name(format!("trainer{rest}.json"))))
}

#[derive(serde::Serialize, serde::Deserialize)]
struct StateMeta {
    format: String,
    iteration: usize,
    reward_scale: RewardScale,
    value_mean: f64,
    value_std: f64,
    memory: usize,
    started_after: usize,
}

const STATE_FORMAT: &str = "sumo-gail trainer state v1";

fn state_error(file: &Path, message: impl std::fmt::Display) -> TrainError {
    TrainError::Io { file: file.into(), message: message.to_string() }
}

impl TrainerState {
    /// What the rollouts drive with.
    fn learner(&self) -> Learner<'_> {
        Learner { policy: &self.policy, posterior: self.posterior.as_ref() }
    }

    /// The policy to train (a fresh one, or `resume`'s) with its trainer state
    /// when one lies beside it, otherwise a fresh critic and value baseline;
    /// and the iterations the policy has done.
    fn open(config: &TrainConfig, g: &GailConfig, resume: Option<&Path>, experts: &[DemoRecord]) -> Result<(TrainerState, usize), TrainError> {
        let (policy, done) = initial_policy(config, resume, || Normalization::fit(experts.iter().map(|r| &r.features)))?;
        let critic = Critic::new(FEATURE_COUNT as i64 + 2, g.critic.clone(), crate::seed::derive(config.seed, 1))?;
        let value = ValueFunction::new(FEATURE_COUNT as i64, &g.value, crate::seed::derive(config.seed, 2));
        let posterior = if policy.latent_codes() > 0 {
            let l = &g.latent;
            let beside = resume.map(posterior::file_beside).filter(|p| p.is_file());
            Some(match beside {
                Some(file) => Posterior::load(&file, l.posterior_learning_rate)?,
                None => Posterior::new(FEATURE_COUNT as i64 + 2, policy.latent_codes(), &l.posterior_hidden, l.posterior_learning_rate, crate::seed::derive(config.seed, 3) as i64)?,
            })
        } else {
            None
        };
        let mut state = TrainerState { policy, critic, value, reward_scale: RewardScale::default(), memory: Vec::new(), started_after: done, posterior };
        if let Some(path) = resume.filter(|p| has_trainer_state(p)) {
            state.restore(path, done)?;
        }
        Ok((state, done))
    }

    /// The policy file `path` after `iteration` and the whole trainer state beside it.
    fn checkpoint(&mut self, config: &TrainConfig, path: &Path, iteration: usize) -> Result<(), TrainError> {
        set_info(&mut self.policy, config, iteration);
        self.policy.save(path)?;
        if let Some(q) = &self.posterior {
            q.save(&posterior::file_beside(path))?;
        }
        self.save(path, iteration)
    }

    /// Writes the critic (weights and RMSProp state), the value baseline, the
    /// reward scale and the replay memory beside `policy` (`trainer_state_files`).
    pub fn save(&self, policy: &Path, iteration: usize) -> Result<(), TrainError> {
        let (tensors, meta) = trainer_state_files(policy).ok_or_else(|| state_error(policy, "the trainer state needs a policy file named policy*.pt"))?;
        let mut named: Vec<(String, Tensor)> = Vec::new();
        named.extend(self.critic.var_store().variables().into_iter().map(|(n, t)| (format!("critic.{n}"), t)));
        named.extend(self.critic.optimizer().mean_square.iter().enumerate().map(|(i, t)| (format!("critic_rms.{i}"), t.shallow_clone())));
        named.extend(self.value.var_store().variables().into_iter().map(|(n, t)| (format!("value.{n}"), t)));
        named.extend(self.memory.iter().enumerate().map(|(i, t)| (format!("memory.{i}"), t.shallow_clone())));
        let refs: Vec<(&str, &Tensor)> = named.iter().map(|(n, t)| (n.as_str(), t)).collect();
        crate::output::write_with(&tensors, |temp| Tensor::save_multi(&refs, temp).map_err(|e| std::io::Error::other(e.to_string()))).map_err(|e| state_error(&tensors, e))?;
        let m = StateMeta { format: STATE_FORMAT.into(), iteration, reward_scale: self.reward_scale.clone(), value_mean: self.value.target_mean, value_std: self.value.target_std, memory: self.memory.len(), started_after: self.started_after };
        let text = serde_json::to_string_pretty(&m).expect("state metadata serialises") + "\n";
        crate::output::write(&meta, text.as_bytes()).map_err(|e| state_error(&meta, e))
    }

    /// Restores what `save` wrote beside `policy`, checking that it belongs to
    /// the policy's iteration and fits this config's critic and value networks.
    fn restore(&mut self, policy: &Path, iteration: usize) -> Result<(), TrainError> {
        let (tensors, meta) = trainer_state_files(policy).ok_or_else(|| state_error(policy, "the trainer state needs a policy file named policy*.pt"))?;
        let text = std::fs::read_to_string(&meta).map_err(|e| state_error(&meta, e))?;
        let m: StateMeta = serde_json::from_str(&text).map_err(|e| state_error(&meta, e))?;
        if m.format != STATE_FORMAT || m.iteration != iteration {
            return Err(state_error(&meta, format!("is the state of iteration {} ({}); the policy's iteration is {iteration} ({STATE_FORMAT})", m.iteration, m.format)));
        }
        let named: HashMap<String, Tensor> = Tensor::load_multi(&tensors).map_err(|e| state_error(&tensors, e))?.into_iter().collect();
        let take = |name: &str, into: &Tensor| -> Result<(), TrainError> {
            let t = named.get(name).ok_or_else(|| state_error(&tensors, format!("has no tensor '{name}' (made for another critic or value network than this config's?)")))?;
            if t.size() != into.size() {
                return Err(state_error(&tensors, format!("'{name}' is {:?}, this config's is {:?}", t.size(), into.size())));
            }
            tch::no_grad(|| into.shallow_clone().copy_(t));
            Ok(())
        };
        for (n, t) in self.critic.var_store().variables() {
            take(&format!("critic.{n}"), &t)?;
        }
        for (i, t) in self.critic.optimizer().mean_square.iter().enumerate() {
            take(&format!("critic_rms.{i}"), t)?;
        }
        for (n, t) in self.value.var_store().variables() {
            take(&format!("value.{n}"), &t)?;
        }
        self.memory = (0..m.memory).map(|i| named.get(&format!("memory.{i}")).map(|t| t.copy()).ok_or_else(|| state_error(&tensors, format!("has no replay memory {i}")))).collect::<Result<_, _>>()?;
        self.reward_scale = m.reward_scale;
        self.started_after = m.started_after;
        self.value.target_mean = m.value_mean;
        self.value.target_std = m.value_std;
        Ok(())
    }
}

/// One iteration's rollouts.
struct Batch {
    trajectories: Vec<Trajectory>,
    /// Sum and count of the distances to the log.
    errors: (f64, usize),
    seconds: f64,
    timings: RolloutTimings,
    parallelism: usize,
    /// Controlled cars per scene (the curriculum's).
    agents: usize,
}

/// Trains a policy with GAIL / PS-GAIL (and RAIL when enabled).
/// `resume`: continue from a policy file (its weights, normalisation and
/// iteration count) and, when its trainer state lies beside it (checkpoints
/// and finished runs write one), the critic, value baseline, reward scale and
/// replay memory too; otherwise those start afresh (a BC policy).
/// `stop` is asked after every iteration (a signal, a wall-time limit): when
/// it says so, training ends with the policy of the last finished iteration.
///
/// Per iteration, in the reference's order: rollouts with the current policy;
/// rewards from the critic as it was before this batch; values, GAE and the
/// value refit; the TRPO step; then the critic trains on this batch and its
/// replay memory, for the next iteration's rewards.
pub fn train(config: &TrainConfig, out: &Path, resume: Option<&Path>, workers: usize, stop: impl Fn() -> bool, mut on_iteration: impl FnMut(&IterationLog)) -> Result<(GaussianPolicy, Vec<IterationLog>), TrainError> {
    let g = config.gail.as_ref().ok_or_else(|| TrainError::Config { file: config.source.clone().unwrap_or_default(), message: "the [gail] section is missing".into() })?;
    let (_, records) = demonstrations::open(&config.data.demonstrations)?;
    let experts: Vec<DemoRecord> = records.collect::<Result<_, _>>()?;
    if experts.is_empty() {
        return Err(TrainError::Io { file: config.data.demonstrations.clone(), message: "the demonstration dataset is empty".into() });
    }
    let (mut state, done) = TrainerState::open(config, g, resume, &experts)?;
    let mut rollouts = Rollouts::open(config, workers, out)?;
    // worker processes draw no random number of this one, so the critic can
    // train on a batch (which needs only the batch) beside the policy step and
    // the next rollouts: the two cores busy at once, the same numbers
    let overlap = g.overlap_critic && matches!(rollouts, Rollouts::Workers(_));
    let (first, last) = (done + 1, done + g.iterations);
    let mut logs = Vec::new();
    let mut next = (first <= last).then(|| collect_for(&mut rollouts, state.learner(), state.started_after, config, g, first, !overlap));
    for iteration in first..=last {
        let Some(batch) = next.take() else { break };
        let batch = batch?;
        let scored = score(&state.critic, &mut state.reward_scale, state.posterior.as_ref(), state.policy.meta(), &batch, g);
        let mut work = CriticWork { iteration, pairs: Some(scored.pairs.shallow_clone()), loss: f64::NAN, updates: 0, seconds: 0.0 };
        // the policy step's random draws: its own generator, seeded by (seed, iteration)
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(config.seed, 0xe4be ^ iteration as u64));
        let meta = state.policy.meta().clone();
        let (mut line, work, evaluated, following) = std::thread::scope(|scope| {
            let (critic, memory, experts) = (&mut state.critic, &mut state.memory, &experts);
            let training = if overlap {
                Ok(scope.spawn(move || {
                    work.run(critic, memory, experts, &meta, config, g);
                    work
                }))
            } else {
                work.run(critic, memory, experts, &meta, config, g);
                Err(work)
            };
            let mut line = learn(&mut state.policy, &mut state.value, &batch, &scored, g, iteration, &mut rng);
            line.mi_bound = scored.mi_bound;
            if let Some(q) = state.posterior.as_mut() {
                train_posterior(q, &batch.trajectories, &scored, &g.latent, &mut rng);
            }
            let learner = Learner { policy: &state.policy, posterior: state.posterior.as_ref() };
            let evaluated = g.evaluation.due(iteration - state.started_after).then(|| evaluate(&mut rollouts, learner, config, g));
            let following = (iteration < last && !stop()).then(|| collect_for(&mut rollouts, learner, state.started_after, config, g, iteration + 1, !overlap));
            let work = match training {
                Ok(thread) => thread.join().expect("the critic's training panicked"),
                Err(work) => work,
            };
            (line, work, evaluated, following)
        });
        (line.critic_loss, line.critic_updates, line.critic_seconds) = (work.loss, work.updates, work.seconds);
        line.split.critic = work.seconds;
        if let Some(error) = evaluated {
            line.eval_position_error = error?;
        }
        on_iteration(&line);
        logs.push(line);
        if g.checkpoint_every > 0 && iteration % g.checkpoint_every == 0 {
            state.checkpoint(config, &out.join(format!("policy-{iteration:05}.pt")), iteration)?;
        }
        next = following;
    }
    let last = logs.last().map_or(done, |l| l.iteration);
    state.checkpoint(config, &out.join("policy.pt"), last)?;
    Ok((state.policy, logs))
}

/// The rollouts of `iteration` with the current policy. `seed_torch`: they run
/// in this process, where sampling draws from libtorch's generator, seeded by
/// (seed, iteration) first (never while the critic's thread draws from it).
fn collect_for(rollouts: &mut Rollouts, learner: Learner, started_after: usize, config: &TrainConfig, g: &GailConfig, iteration: usize, seed_torch: bool) -> Result<Batch, TrainError> {
    if seed_torch {
        tch::manual_seed(crate::seed::derive(config.seed, 0x17e7 ^ iteration as u64) as i64);
    }
    collect(rollouts, learner, config, g, iteration, curriculum(g, iteration - started_after))
}

/// An iteration's critic training, which may run beside the policy step and
/// the next iteration's rollouts.
struct CriticWork {
    iteration: usize,
    /// This batch's (normalised observation, unit action) rows; taken by `run`.
    pairs: Option<Tensor>,
    loss: f64,
    updates: usize,
    seconds: f64,
}

impl CriticWork {
    /// The critic trains on this batch and the replayed ones against as many
    /// expert samples. Its random draws come from (seed, iteration) alone (it
    /// seeds libtorch's generator, which nothing else draws from meanwhile), so
    /// they are the same wherever it runs.
    fn run(&mut self, critic: &mut Critic, memory: &mut Vec<Tensor>, experts: &[DemoRecord], meta: &PolicyMeta, config: &TrainConfig, g: &GailConfig) {
        let Some(pairs) = self.pairs.take() else { return };
        let started = Instant::now();
        let iteration = self.iteration as u64;
        tch::manual_seed(crate::seed::derive(config.seed, 0xc217 ^ iteration) as i64);
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(config.seed, 0xc218 ^ iteration));
        let draw = pairs.size()[0] as usize;
        memory.push(pairs);
        if memory.len() > g.critic.replay_iterations.max(1) {
            drop(memory.remove(0));
        }
        let pool = Tensor::cat(memory, 0);
        (self.loss, self.updates) = critic.train_epochs(&pool, draw, |count| expert_batch(experts, meta, count, &mut rng));
        self.seconds = started.elapsed().as_secs_f64();
    }
}

/// Controlled cars at the `k`-th adversarial iteration (from 1): `agents`, plus
/// `curriculum_step` every `curriculum_every` iterations, at most `max_agents`.
fn curriculum(g: &GailConfig, k: usize) -> usize {
    (g.agents + g.curriculum_step * (k.saturating_sub(1) / g.curriculum_every.max(1))).min(g.max_agents.max(g.agents))
}

/// A trainer state lies beside this policy file.
pub fn has_trainer_state(policy: &Path) -> bool {
    trainer_state_files(policy).is_some_and(|(t, m)| t.is_file() && m.is_file())
}

/// Rollouts until the batch is full, cut back to its size.
fn collect(rollouts: &mut Rollouts, learner: Learner, config: &TrainConfig, g: &GailConfig, iteration: usize, agents: usize) -> Result<Batch, TrainError> {
    let started = Instant::now();
    let mut trajectories: Vec<Trajectory> = Vec::new();
    let (mut samples, mut errors, mut timings) = (0usize, (0.0, 0usize), RolloutTimings::default());
    let published = rollouts.publish(learner)?;
    // episodes are numbered per iteration; each one's seed is derived from (config seed, episode number)
    let mut episode = (iteration as u64).wrapping_mul(1 << 32);
    while samples < g.batch {
        // one episode per worker and round; seeds fixed by the episode count,
        // so a run is reproducible for a given worker count
        let jobs: Vec<Job> = (0..rollouts.parallelism()).map(|k| Job { seed: crate::seed::derive(config.seed, episode + k as u64), agents, mean_action: false, held_out: false }).collect();
        episode += jobs.len() as u64;
        let before = samples;
        for e in rollouts.collect(learner, &published, &jobs, g.horizon)? {
            samples += e.trajectories.iter().map(|t| t.steps.len()).sum::<usize>();
            errors.0 += e.error_sum;
            errors.1 += e.error_count;
            timings.add(&e.timings);
            trajectories.extend(e.trajectories);
        }
        if samples == before {
            break;
        }
    }
    // the round that crossed the batch overshoots it by up to a round: cut back
    cut_to_batch(&mut trajectories, g.batch);
    if trajectories.is_empty() {
        return Err(TrainError::Config { file: "[gail.scenes]".into(), message: "the scenes gave no controlled vehicle to train on".into() });
    }
    Ok(Batch { trajectories, errors, seconds: started.elapsed().as_secs_f64(), timings, parallelism: rollouts.parallelism(), agents })
}

/// The mean distance to the log of the policy's mean actions on the fixed
/// evaluation scenes (their seeds depend on the config's seed alone, so every
/// evaluation of a run drives the same windows and cars; of the held-out store
/// when the config names one), at the fixed number of cars.
fn evaluate(rollouts: &mut Rollouts, learner: Learner, config: &TrainConfig, g: &GailConfig) -> Result<f64, TrainError> {
    let published = rollouts.publish(learner)?;
    let jobs: Vec<Job> = (0..g.evaluation.scenes).map(|k| Job { seed: crate::seed::derive(config.seed, 0xe7a1_0000 + k as u64), agents: g.evaluation.agents, mean_action: true, held_out: g.evaluation.expert_store.is_some() }).collect();
    let (sum, count) = rollouts.collect(learner, &published, &jobs, g.horizon)?.iter().fold((0.0, 0), |(s, c), e| (s + e.error_sum, c + e.error_count));
    Ok(if count > 0 { sum / count as f64 } else { f64::NAN })
}

/// A batch in tensors, scored by the critic as it was before seeing it.
struct Scored {
    obs: Tensor,
    normed: Tensor,
    units: Tensor,
    /// (normalised observation, unit action): what the critic scores and trains on.
    pairs: Tensor,
    /// The critic's normalised rewards minus RAIL's penalties, plus InfoGAIL's λ log Q(z | s, a).
    rewards: Vec<f64>,
    reward_clipped: f64,
    /// Each step's latent code ([N] int64) and whether it was drawn from the
    /// prior ([N] bool), for a policy that reads one.
    codes: Option<(Tensor, Tensor)>,
    mi_bound: f64,
    seconds: f64,
}

/// Rewards from the critic before it sees this batch, minus RAIL's
/// penalties, plus InfoGAIL's mutual-information term.
fn score(critic: &Critic, reward_scale: &mut RewardScale, posterior: Option<&Posterior>, meta: &PolicyMeta, batch: &Batch, g: &GailConfig) -> Scored {
    let started = Instant::now();
    let steps: Vec<&Transition> = batch.trajectories.iter().flat_map(|t| &t.steps).collect();
    let n = steps.len() as i64;
    let obs = Tensor::of_slice(&steps.iter().flat_map(|s| s.obs.iter().copied()).collect::<Vec<f32>>()).view([n, FEATURE_COUNT as i64]);
    let normed = normalize(&obs, &meta.normalization);
    let units = Tensor::of_slice(&steps.iter().flat_map(|s| s.unit).collect::<Vec<f32>>()).view([n, 2]);
    let pairs = Tensor::cat(&[&normed, &units], 1);
    let scores: Vec<f64> = Vec::<f64>::from(&tch::no_grad(|| critic.score(&pairs, false)).to_kind(Kind::Double));
    let (critic_rewards, reward_clipped) = reward_scale.rewards(&scores, g.reward_clip);
    let mut rewards: Vec<f64> = steps.iter().zip(&critic_rewards).map(|(s, r)| r - g.rail.penalty(&s.events, s.accel, s.road_edge)).collect();
    let (mut codes, mut mi_bound) = (None, f64::NAN);
    if let Some(q) = posterior {
        let per_step = |f: &dyn Fn(&Trajectory) -> i64| batch.trajectories.iter().flat_map(|t| std::iter::repeat(f(t)).take(t.steps.len())).collect::<Vec<i64>>();
        let z = Tensor::of_slice(&per_step(&|t| t.code.unwrap_or(0)));
        let from_prior = per_step(&|t| t.code_from_prior as i64);
        let log_q: Vec<f64> = Vec::from(&tch::no_grad(|| q.step_log_probs(&Posterior::step_input(&normed, &units)).gather(1, &z.unsqueeze(1), false)).squeeze_dim(1).to_kind(Kind::Double));
        for (r, lq) in rewards.iter_mut().zip(&log_q) {
            *r += g.latent.mi_weight * lq;
        }
        // the bound holds for codes drawn from the uniform prior
        let prior_q: Vec<f64> = log_q.iter().zip(&from_prior).filter(|(_, p)| **p == 1).map(|(lq, _)| *lq).collect();
        mi_bound = prior_q.iter().sum::<f64>() / prior_q.len() as f64 + (q.codes as f64).ln();
        codes = Some((z, Tensor::of_slice(&from_prior).to_kind(Kind::Bool)));
    }
    Scored { obs, normed, units, pairs, rewards, reward_clipped, codes, mi_bound, seconds: started.elapsed().as_secs_f64() }
}

/// One iteration's policy learning from its scored batch: values, GAE, the
/// TRPO step. Returns its log line (the critic's part filled in later).
fn learn(policy: &mut GaussianPolicy, value: &mut ValueFunction, batch: &Batch, scored: &Scored, g: &GailConfig, iteration: usize, rng: &mut ChaCha8Rng) -> IterationLog {
    let started = Instant::now();
    let normalization = policy.meta().normalization.clone();
    let (advantages, fit, (gae, value_fit)) = advantages(value, &batch.trajectories, &scored.normed, &scored.rewards, &normalization, g, rng);
    let step = policy_step(policy, &batch.trajectories, (&scored.obs, scored.codes.as_ref().map(|(z, _)| z)), &scored.units, &advantages, &g.trpo, rng);
    let policy_seconds = scored.seconds + started.elapsed().as_secs_f64();
    let split = IterationSplit { episodes: batch.timings, parallelism: batch.parallelism, scoring: scored.seconds, gae, value_fit, cg: step.cg_seconds, line_search: step.search_seconds, critic: 0.0 };
    let steps: Vec<&Transition> = batch.trajectories.iter().flat_map(|t| &t.steps).collect();
    let n = steps.len();
    let share = |f: fn(&Events) -> bool| steps.iter().filter(|s| f(&s.events)).count() as f64 / n as f64;
    IterationLog {
        iteration,
        samples: n,
        agents: batch.agents,
        rollout_seconds: batch.seconds,
        critic_seconds: 0.0,
        policy_seconds,
        critic_loss: f64::NAN,
        critic_updates: 0,
        kl: step.kl,
        mean_reward: scored.rewards.iter().sum::<f64>() / n as f64,
        reward_clipped: scored.reward_clipped,
        value_ev_before: fit.explained_variance_before,
        value_ev_after: fit.explained_variance_after,
        truncated: batch.trajectories.iter().filter(|t| t.left).count(),
        collision_rate: share(|e| e.collision),
        off_road_rate: share(|e| e.off_road),
        hard_brake_rate: share(|e| e.hard_brake),
        position_error: if batch.errors.1 > 0 { batch.errors.0 / batch.errors.1 as f64 } else { f64::NAN },
        eval_position_error: f64::NAN,
        mi_bound: f64::NAN,
        split,
    }
}

/// GAE advantages (normalised to mean 0, std 1) with the value baseline as it
/// was, then the baseline refitted to this batch's returns; the seconds of each.
fn advantages(value: &mut ValueFunction, trajectories: &[Trajectory], normed: &Tensor, rewards: &[f64], normalization: &Normalization, g: &GailConfig, rng: &mut ChaCha8Rng) -> (Tensor, ValueFit, (f64, f64)) {
    let started = Instant::now();
    let values = value.predict(normed);
    let tail_value = |tail: &[f32]| value.predict(&normalize(&Tensor::of_slice(tail).view([1, FEATURE_COUNT as i64]), normalization))[0];
    let (advantages, returns) = gae(trajectories, rewards, &values, g.discount, g.gae_lambda, tail_value);
    let gae_seconds = started.elapsed().as_secs_f64();
    let fit = value.fit(normed, &returns, rng);
    let adv = Tensor::of_slice(&advantages.iter().map(|&a| a as f32).collect::<Vec<_>>());
    ((&adv - adv.mean(Kind::Float)) / (adv.std(true) + 1e-8), fit, (gae_seconds, started.elapsed().as_secs_f64() - gae_seconds))
}

/// The policy's means of a batch in the order of its flat samples (a recurrent
/// batch is padded: its mask picks the real steps).
fn means_of(policy: &GaussianPolicy, obs: &Tensor, mask: &Option<Tensor>, codes: Option<&Tensor>) -> Tensor {
    let m = match codes {
        Some(z) => policy.mean_with_codes(obs, z),
        None => policy.mean(obs),
    };
    match mask {
        Some(mask) => m.masked_select(&mask.unsqueeze(-1)).view([-1, 2]),
        None => m,
    }
}

/// Mean KL(old || policy) over a batch, from the old means and log std.
fn kl_of(policy: &GaussianPolicy, obs: &Tensor, mask: &Option<Tensor>, codes: Option<&Tensor>, old_mean: &Tensor, old_log_std: &Tensor) -> Tensor {
    let mean = means_of(policy, obs, mask, codes);
    let log_std = policy.log_std();
    let var_ratio = ((old_log_std - log_std) * 2.0).exp();
    let diff = (old_mean - &mean) / log_std.exp();
    let per_dim: Tensor = (log_std - old_log_std) + 0.5 * (var_ratio + diff.square()) - 0.5;
    per_dim.sum_dim_intlist(Some(&[-1i64][..]), false, Kind::Float).mean(Kind::Float)
}

/// A share of the batch's rows (samples, or a recurrent batch's sequences), drawn from `rng`.
fn subsample(obs: &Tensor, mask: &Option<Tensor>, codes: Option<&Tensor>, share: f64, rng: &mut ChaCha8Rng) -> (Tensor, Option<Tensor>, Option<Tensor>) {
    let rows = obs.size()[0];
    let keep = ((rows as f64 * share).ceil() as i64).clamp(1, rows.max(1));
    let idx = super::permutation(rows, rng).narrow(0, 0, keep);
    (obs.index_select(0, &idx), mask.as_ref().map(|m| m.index_select(0, &idx)), codes.map(|z| z.index_select(0, &idx)))
}

/// The TRPO step on the batch; a recurrent policy sees each car's whole
/// sequence from a zero state. The Fisher-vector products use
/// `fvp_subsample` of it; the KL bound is checked on all of it.
/// `codes`: each sample's latent code, for a policy that reads one (an MLP).
fn policy_step(policy: &mut GaussianPolicy, trajectories: &[Trajectory], (obs, codes): (&Tensor, Option<&Tensor>), units: &Tensor, adv: &Tensor, trpo_config: &trpo::TrpoConfig, rng: &mut ChaCha8Rng) -> trpo::TrpoStep {
    let (batch_obs, mask) = if policy.is_recurrent() { padded(trajectories) } else { (obs.shallow_clone(), None) };
    let old_mean = tch::no_grad(|| means_of(policy, &batch_obs, &mask, codes));
    let old_log_std = policy.log_std().detach().copy();
    let old_logp = tch::no_grad(|| policy.log_prob(&old_mean, units));
    let params = policy.var_store().trainable_variables();
    let surrogate = || {
        let logp = policy.log_prob(&means_of(policy, &batch_obs, &mask, codes), units);
        ((logp - &old_logp).exp() * adv).mean(Kind::Float)
    };
    let kl = || kl_of(policy, &batch_obs, &mask, codes, &old_mean, &old_log_std);
    if trpo_config.fvp_subsample >= 1.0 {
        return trpo::step(&params, &surrogate, &kl, &kl, trpo_config);
    }
    let (sub_obs, sub_mask, sub_codes) = subsample(&batch_obs, &mask, codes, trpo_config.fvp_subsample, rng);
    let sub_old_mean = tch::no_grad(|| means_of(policy, &sub_obs, &sub_mask, sub_codes.as_ref()));
    let fvp_kl = || kl_of(policy, &sub_obs, &sub_mask, sub_codes.as_ref(), &sub_old_mean, &old_log_std);
    trpo::step(&params, &surrogate, &kl, &fvp_kl, trpo_config)
}

/// InfoGAIL's posterior trains on the batch's steps whose codes were drawn
/// from the prior: `posterior_epochs` passes of minibatches in an order drawn from `rng`.
fn train_posterior(q: &mut Posterior, trajectories: &[Trajectory], scored: &Scored, l: &super::LatentConfig, rng: &mut ChaCha8Rng) {
    let Some((codes, from_prior)) = &scored.codes else { return };
    debug_assert_eq!(codes.size()[0], trajectories.iter().map(|t| t.steps.len() as i64).sum::<i64>());
    let rows = from_prior.nonzero().squeeze_dim(1);
    let (steps, codes) = (Posterior::step_input(&scored.normed, &scored.units).index_select(0, &rows), codes.index_select(0, &rows));
    let n = steps.size()[0];
    for _ in 0..l.posterior_epochs {
        let order = super::permutation(n, rng);
        for start in (0..n).step_by(l.posterior_batch) {
            let idx = order.narrow(0, start, (l.posterior_batch as i64).min(n - start));
            q.train_step(&steps.index_select(0, &idx).unsqueeze(1), &codes.index_select(0, &idx));
        }
    }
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
fn expert_batch(experts: &[DemoRecord], meta: &PolicyMeta, count: usize, rng: &mut impl Rng) -> Tensor {
    let (mut obs, mut act) = (Vec::with_capacity(count * FEATURE_COUNT), Vec::with_capacity(count * 2));
    for _ in 0..count {
        let r = &experts[rng.gen_range(0..experts.len())];
        obs.extend(r.features);
        act.extend(meta.action_box.to_unit(&Action { accel: r.action[0] as f64, turn_rate: r.action[1] as f64 }));
    }
    let obs = normalize(&Tensor::of_slice(&obs).view([count as i64, FEATURE_COUNT as i64]), &meta.normalization);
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
fn gae(trajectories: &[Trajectory], rewards: &[f64], values: &[f64], gamma: f64, lambda: f64, tail_value: impl Fn(&[f32]) -> f64) -> (Vec<f64>, Vec<f64>) {
    let (mut adv, mut ret) = (vec![0.0; rewards.len()], vec![0.0; rewards.len()]);
    let mut start = 0;
    for t in trajectories {
        let len = t.steps.len();
        let mut next_value = t.tail.as_deref().map_or(0.0, &tail_value);
        let mut running = 0.0;
        for k in (start..start + len).rev() {
            let delta = rewards[k] + gamma * next_value - values[k];
            running = delta + gamma * lambda * running;
            adv[k] = running;
            ret[k] = running + values[k];
            next_value = values[k];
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
        let both = Events { collision: true, off_road: true, hard_brake: true, ..Events::default() };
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
            left: false,
            code: None,
            code_from_prior: false,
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
            left: false,
            code: None,
            code_from_prior: false,
        };
        let trajs = vec![t(2, false), t(1, true)];
        let (adv, ret) = gae(&trajs, &[1.0, 1.0, 1.0], &[0.0, 0.0, 0.0], 0.5, 1.0, |_| 4.0);
        // first trajectory ends: returns 1 + 0.5, 1; second is cut: 1 + 0.5 * 4
        assert_eq!(ret, vec![1.5, 1.0, 3.0]);
        assert_eq!(adv, ret);
    }
}
