//! What `--policy` names, resolved into a `Controller` the same way for
//! `run`, evaluation and sweeps: a built-in driver by name, a sumo-gail policy
//! file, or a TorchScript module.
use std::path::{Path, PathBuf};

use super::baseline::{self, BaselineError, MixtureController, StaticGaussianController};
use super::{GaussianPolicy, PolicyController, TorchScriptController};
use crate::control::{self, ConstantVelocity, ControlError, Controller, DriverParams, Lateral, LateralParams, Route, SafeSpeed, SafeSpeedParams};

/// The built-in drivers' names.
pub const BUILTIN: [&str; 4] = ["idm-mobil", "idm", "constant-velocity", "styled"];

/// A spec starting with this is the rest's controller in the safe-speed envelope.
pub const SAFE_PREFIX: &str = "safe:";
/// A spec starting with this is the rest's controller in the lateral envelope.
pub const LATERAL_PREFIX: &str = "lateral:";
/// A spec starting with this is the rest's controller in the route envelope.
pub const ROUTE_PREFIX: &str = "route:";

#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    #[error("unknown controller '{0}' (built in: {list}; or the path of a policy file; `safe:`, `lateral:` or `route:` before either for the safe-speed, the lateral or the route envelope)", list = BUILTIN.join(", "))]
    Unknown(String),
    #[error("the policy file '{0}' does not exist")]
    Missing(PathBuf),
    #[error("loading the policy '{path}': {own}; as TorchScript: {torchscript}")]
    Policy { path: PathBuf, own: String, torchscript: String },
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error(transparent)]
    Baseline(#[from] BaselineError),
}

/// How a spec's controller acts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ControllerOptions {
    /// Sample a learned policy's actions (seeded by the episode) instead of taking its mean.
    pub stochastic: bool,
    /// The rule-based drivers' parameters file (TOML, see `DriverParams`).
    pub driver_params: Option<PathBuf>,
}

/// The policy or baseline file a spec names, if any (its envelopes' prefixes
/// taken off): what a sweep's provenance hashes.
pub fn spec_file(spec: &str) -> Option<&Path> {
    let mut inner = spec;
    while let Some(rest) = [SAFE_PREFIX, LATERAL_PREFIX, ROUTE_PREFIX].iter().find_map(|p| inner.strip_prefix(p)) {
        inner = rest;
    }
    Some(Path::new(inner)).filter(|p| p.is_file())
}

/// The controller a spec names: a `.json` file is a fitted baseline (the
/// static Gaussian); another file path (or a name ending in `.pt`) is a
/// policy file, else TorchScript; anything else is a built-in name.
/// `safe:SPEC` is SPEC's controller inside the safe-speed envelope
/// (`control::SafeSpeed`), `lateral:SPEC` inside the lateral one
/// (`control::Lateral`), `route:SPEC` inside the route one (`control::Route`,
/// IDM + MOBIL's parameters from `driver_params`); they nest
/// (`route:safe:lateral:SPEC`).
pub fn load_controller(spec: &str, options: &ControllerOptions) -> Result<Box<dyn Controller>, SpecError> {
    if let Some(inner) = spec.strip_prefix(SAFE_PREFIX) {
        return Ok(Box::new(SafeSpeed::new(load_controller(inner, options)?, SafeSpeedParams::default())));
    }
    if let Some(inner) = spec.strip_prefix(LATERAL_PREFIX) {
        return Ok(Box::new(Lateral::new(load_controller(inner, options)?, LateralParams::default())));
    }
    let params = || match &options.driver_params {
        Some(file) => DriverParams::load(file),
        None => Ok(DriverParams::default()),
    };
    if let Some(inner) = spec.strip_prefix(ROUTE_PREFIX) {
        let p = params()?;
        return Ok(Box::new(Route::new(load_controller(inner, options)?, p.idm, p.mobil)));
    }
    let path = Path::new(spec);
    if (spec.ends_with(".json") || spec.ends_with(".pt")) && !path.exists() {
        return Err(SpecError::Missing(path.to_path_buf()));
    }
    if spec.ends_with(".json") {
        // a fitted baseline
        return Ok(match baseline::load(path)? {
            baseline::BaselineFile::StaticGaussian(g) => Box::new(StaticGaussianController::new(g, options.stochastic, spec.to_string())?),
            baseline::BaselineFile::MixtureRegression(m) => Box::new(MixtureController::new(m, options.stochastic, spec.to_string())),
        });
    }
    if path.is_file() || spec.ends_with(".pt") {
        return match GaussianPolicy::load(path) {
            Ok(policy) if policy.latent_codes() > 0 => Err(SpecError::Policy { path: path.to_path_buf(), own: format!("it reads a latent code of {} values (InfoGAIL), which nothing chooses for it here yet", policy.latent_codes()), torchscript: "not tried".into() }),
            Ok(policy) => Ok(Box::new(PolicyController::new(policy, options.stochastic, spec.to_string()))),
            Err(own) => match TorchScriptController::load(path) {
                Ok(module) => Ok(Box::new(module)),
                Err(ts) => Err(SpecError::Policy { path: path.to_path_buf(), own: own.to_string(), torchscript: ts.to_string() }),
            },
        };
    }
    match spec {
        "constant-velocity" => Ok(Box::new(ConstantVelocity)),
        "idm" | "idm-mobil" | "styled" => Ok(control::builtin_with(spec, params()?)?),
        other => Err(SpecError::Unknown(other.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelopes_nest_in_the_order_written() {
        let c = load_controller("route:safe:lateral:idm", &ControllerOptions::default()).unwrap();
        assert_eq!(c.name(), "route:safe:lateral:idm");
        assert!(c.wants_context(), "the route envelope decides from the driving context");
        let plain = load_controller("safe:constant-velocity", &ControllerOptions::default()).unwrap();
        assert!(!plain.wants_context());
        assert!(matches!(load_controller("route:nothing", &ControllerOptions::default()), Err(SpecError::Unknown(n)) if n == "nothing"));
        // the route envelope's MOBIL reads the driver parameters: a bad file is an error naming it
        let options = ControllerOptions { driver_params: Some("/nonexistent/driver.toml".into()), ..Default::default() };
        let err = load_controller("route:safe:constant-velocity", &options).err().expect("a missing parameters file");
        assert!(err.to_string().contains("/nonexistent/driver.toml"), "{err}");
    }
}
