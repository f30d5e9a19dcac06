//! Fitting the static Gaussian baseline on the config's demonstrations (the
//! same held-out vehicles as BC, so their NLLs compare).
use super::bc::{read_records, split_by_vehicle};
use super::{TrainConfig, TrainError};
use crate::policy::baseline::StaticGaussian;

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
