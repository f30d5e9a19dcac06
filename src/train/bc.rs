//! Behavioural cloning: maximise the Gaussian log-likelihood of the expert
//! actions under the policy, on the demonstration dataset, with a held-out
//! split by vehicle (a vehicle's samples are all in one side).
use std::collections::HashSet;
use std::time::Instant;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::nn::OptimizerConfig;
use tch::{nn, Kind, Tensor};

use super::{initial_policy, TrainConfig, TrainError};
use crate::demonstrations::{self, DemoRecord};
use crate::dynamics::Action;
use crate::features::FEATURE_COUNT;
use crate::policy::{GaussianPolicy, Normalization, TrainingInfo};

/// One line of the training log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpochLog {
    pub epoch: usize,
    pub samples: usize,
    pub train_nll: f64,
    pub holdout_nll: f64,
    pub seconds: f64,
}

/// A split of the dataset into tensors the network takes.
struct Split {
    obs: Tensor,
    actions: Tensor,
}

/// Trains a policy by behavioural cloning. `on_epoch` sees every log line
/// (epoch 0 is the untrained policy). `stop` is asked after every epoch (a
/// signal, a wall-time limit): when it says so, training ends there.
/// `resume`: continue from a policy file (its architecture and normalisation).
pub fn train(config: &TrainConfig, resume: Option<&std::path::Path>, stop: impl Fn() -> bool, mut on_epoch: impl FnMut(&EpochLog)) -> Result<(GaussianPolicy, Vec<EpochLog>), TrainError> {
    let started = Instant::now();
    let (vehicles, records) = read_records(config)?;
    let (train, test, held) = split_by_vehicle(config, vehicles, &records)?;

    let (mut policy, done) = initial_policy(config, resume, || Normalization::fit(train.iter().map(|r| &r.features)))?;
    let recurrent = policy.is_recurrent();
    let seq = config.bc.sequence.max(1);
    let to_split = |rows: &[&DemoRecord]| -> Split {
        if recurrent {
            sequences(rows, seq, &policy)
        } else {
            let obs: Vec<f32> = rows.iter().flat_map(|r| r.features).collect();
            let act: Vec<f32> = rows.iter().flat_map(|r| unit_action(&policy, r)).collect();
            Split { obs: Tensor::of_slice(&obs).view([rows.len() as i64, FEATURE_COUNT as i64]), actions: Tensor::of_slice(&act).view([rows.len() as i64, 2]) }
        }
    };
    let train_split = to_split(&train);
    let test_split = to_split(&test);
    let n = train_split.obs.size()[0];
    if n == 0 {
        return Err(TrainError::Io {
            file: config.data.demonstrations.clone(),
            message: format!("no training {} (sequences need {seq} consecutive samples of one vehicle)", if recurrent { "sequences" } else { "samples" }),
        });
    }

    if test_split.obs.size()[0] == 0 {
        return Err(TrainError::Io {
            file: config.data.demonstrations.clone(),
            message: format!("the {held} held-out vehicles give no {} to validate on (data.holdout = {})", if recurrent { format!("sequence of {seq} samples") } else { "sample".into() }, config.data.holdout),
        });
    }
    let mut opt = nn::Adam::default().build(policy.var_store(), config.bc.learning_rate)?;
    let mut log = Vec::new();
    let evaluate = |p: &GaussianPolicy, s: &Split| -> f64 {
        if s.obs.size()[0] == 0 {
            return f64::NAN;
        }
        tch::no_grad(|| nll(p, &s.obs, &s.actions).double_value(&[]))
    };
    let first = EpochLog { epoch: done, samples: 0, train_nll: evaluate(&policy, &train_split), holdout_nll: evaluate(&policy, &test_split), seconds: started.elapsed().as_secs_f64() };
    on_epoch(&first);
    log.push(first);
    let batch = config.bc.batch.max(1) as i64;
    let mut samples = 0usize;
    for epoch in done + 1..=done + config.bc.epochs {
        let order = Tensor::randperm(n, (Kind::Int64, tch::Device::Cpu));
        let (mut total, mut batches) = (0.0, 0);
        let mut start = 0;
        while start < n {
            let len = batch.min(n - start);
            let idx = order.narrow(0, start, len);
            let loss = nll(&policy, &train_split.obs.index_select(0, &idx), &train_split.actions.index_select(0, &idx));
            opt.backward_step(&loss);
            total += loss.double_value(&[]);
            batches += 1;
            samples += len as usize * if recurrent { seq } else { 1 };
            start += len;
        }
        let line = EpochLog { epoch, samples, train_nll: total / batches as f64, holdout_nll: evaluate(&policy, &test_split), seconds: started.elapsed().as_secs_f64() };
        on_epoch(&line);
        log.push(line);
        if stop() {
            break;
        }
    }
    let last = log.last().expect("at least the initial line");
    let mut metrics = std::collections::BTreeMap::new();
    metrics.insert("holdout_nll".to_string(), last.holdout_nll);
    metrics.insert("train_nll".to_string(), last.train_nll);
    policy.set_training_info(TrainingInfo {
        method: "bc".into(),
        data: config.data.demonstrations.display().to_string(),
        iterations: last.epoch,
        seed: config.seed,
        metrics,
    });
    Ok((policy, log))
}

/// Mean negative log-likelihood of the actions.
fn nll(policy: &GaussianPolicy, obs: &Tensor, actions: &Tensor) -> Tensor {
    let mean = policy.mean(obs);
    -policy.log_prob(&mean, actions).mean(Kind::Float)
}

fn unit_action(policy: &GaussianPolicy, r: &DemoRecord) -> [f32; 2] {
    policy.to_unit(&Action { accel: r.action[0] as f64, turn_rate: r.action[1] as f64 })
}

/// Non-overlapping sequences of `len` consecutive samples of one vehicle
/// (the remainder of each vehicle's samples is not used).
fn sequences(rows: &[&DemoRecord], len: usize, policy: &GaussianPolicy) -> Split {
    let mut by_vehicle: std::collections::BTreeMap<u32, Vec<&DemoRecord>> = std::collections::BTreeMap::new();
    for r in rows {
        by_vehicle.entry(r.vehicle).or_default().push(r);
    }
    let (mut obs, mut act, mut count) = (Vec::new(), Vec::new(), 0i64);
    for samples in by_vehicle.values_mut() {
        samples.sort_by(|a, b| a.time.total_cmp(&b.time));
        // split where the vehicle's samples are not consecutive
        for run in samples.chunk_by(|a, b| (b.time - a.time - 0.1).abs() < 0.05) {
            for chunk in run.chunks_exact(len) {
                obs.extend(chunk.iter().flat_map(|r| r.features));
                act.extend(chunk.iter().flat_map(|r| unit_action(policy, r)));
                count += 1;
            }
        }
    }
    Split {
        obs: Tensor::of_slice(&obs).view([count, len as i64, FEATURE_COUNT as i64]),
        actions: Tensor::of_slice(&act).view([count, len as i64, 2]),
    }
}

/// Every record of the config's demonstration dataset (an empty one is an error).
pub(crate) fn read_records(config: &TrainConfig) -> Result<(usize, Vec<DemoRecord>), TrainError> {
    let (meta, records) = demonstrations::open(&config.data.demonstrations)?;
    let records: Vec<DemoRecord> = records.collect::<Result<_, _>>()?;
    if records.is_empty() {
        return Err(TrainError::Io { file: config.data.demonstrations.clone(), message: "the demonstration dataset is empty".into() });
    }
    Ok((meta.vehicles.len(), records))
}

/// The training and held-out records: `data.holdout` of the dataset's
/// `vehicles`, drawn by the seed, and how many vehicles are held out.
pub(crate) type VehicleSplit<'r> = (Vec<&'r DemoRecord>, Vec<&'r DemoRecord>, usize);

pub(crate) fn split_by_vehicle<'r>(config: &TrainConfig, vehicles: usize, records: &'r [DemoRecord]) -> Result<VehicleSplit<'r>, TrainError> {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut vehicles: Vec<u32> = (0..vehicles as u32).collect();
    vehicles.shuffle(&mut rng);
    let held = ((vehicles.len() as f64 * config.data.holdout).round() as usize).min(vehicles.len().saturating_sub(1));
    if held == 0 {
        return Err(TrainError::Config {
            file: config.source.clone().unwrap_or_default(),
            message: format!(
                "data.holdout = {} of {} vehicles holds out none, so there is nothing to measure the held-out NLL on: use more vehicles or a larger share",
                config.data.holdout,
                vehicles.len()
            ),
        });
    }
    let holdout: HashSet<u32> = vehicles[..held].iter().copied().collect();
    let (train, test) = records.iter().partition(|r| !holdout.contains(&r.vehicle));
    Ok((train, test, held))
}
