//! Fitting the non-neural baselines on the config's demonstrations (the
//! same held-out vehicles as BC, so their NLLs compare): the static Gaussian
//! and Gaussian mixture regression.
use super::bc::{read_records, split_by_vehicle};
use super::{TrainConfig, TrainError};
use crate::policy::baseline::{MixtureRegression, StaticGaussian};
use crate::policy::mixture::select_features;

/// The fit, and the mean NLL of the training and the held-out actions (nats).
pub fn fit_static_gaussian(config: &TrainConfig) -> Result<(StaticGaussian, f64, f64), TrainError> {
    let (vehicles, records) = read_records(config)?;
    let (train, test, _) = split_by_vehicle(config, vehicles, &records)?;
    let actions = |rows: &[&crate::demonstrations::DemoRecord]| -> Vec<[f64; 2]> { rows.iter().map(|r| [r.action[0] as f64, r.action[1] as f64]).collect() };
    let (train, test) = (actions(&train), actions(&test));
    let bad = |e: crate::policy::baseline::BaselineError| TrainError::Io { file: config.data.demonstrations.clone(), message: e.to_string() };
    let gaussian = StaticGaussian::fit(&train).map_err(bad)?;
    let nll = |a: &[[f64; 2]]| a.iter().map(|x| gaussian.nll(*x)).sum::<f64>() / a.len().max(1) as f64;
    Ok((gaussian, nll(&train), nll(&test)))
}

/// Gaussian mixture regression: features selected greedily by BIC among all
/// 66, on a seeded subsample of the training actions; with the held-out RMSE
/// of its predicted acceleration (m/s^2) and turn rate (rad/s).
pub fn fit_mixture_regression(config: &TrainConfig) -> Result<(MixtureRegression, [f64; 2]), TrainError> {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let (vehicles, records) = read_records(config)?;
    let (mut train, test, _) = split_by_vehicle(config, vehicles, &records)?;
    let m = &config.mixture;
    train.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(crate::seed::derive(config.seed, 0x6d6978)));
    train.truncate(m.samples);
    let features: Vec<Vec<f64>> = train.iter().map(|r| r.features.iter().map(|&v| v as f64).collect()).collect();
    let actions: Vec<[f64; 2]> = train.iter().map(|r| [r.action[0] as f64, r.action[1] as f64]).collect();
    let candidates: Vec<usize> = (0..crate::features::FEATURE_COUNT).collect();
    let too_few = || TrainError::Io { file: config.data.demonstrations.clone(), message: format!("{} training actions are too few for {} mixture components", train.len(), m.components) };
    if train.len() < m.components * 10 {
        return Err(too_few());
    }
    let (chosen, mixture) = select_features(&features, &actions, &candidates, m.components, m.max_features, m.iterations, config.seed);
    let model = MixtureRegression { features: chosen, mixture, samples: train.len() };
    let errors: Vec<[f64; 2]> = test
        .iter()
        .filter_map(|r| {
            let given: Vec<f64> = model.features.iter().map(|&i| r.features[i] as f64).collect();
            let p = model.mixture.predict(&given, 2)?;
            Some([(p[0] - r.action[0] as f64).powi(2), (p[1] - r.action[1] as f64).powi(2)])
        })
        .collect();
    let rmse = [0, 1].map(|k| (errors.iter().map(|e| e[k]).sum::<f64>() / errors.len().max(1) as f64).sqrt());
    Ok((model, rmse))
}
