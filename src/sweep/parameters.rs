//! The parameters a plan varies (`[parameters.NAME]`), their values and
//! distributions as written and as checked: what a cell's draw in the unit
//! cube maps through.
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A parameter's distribution as written: exactly one of `values`, `range`
/// (uniform; `steps` points on a grid) or `normal` (clamped to `range` if given).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DimensionFile {
    #[serde(default)]
    values: Option<Vec<Value>>,
    #[serde(default)]
    range: Option<[f64; 2]>,
    #[serde(default)]
    steps: Option<usize>,
    #[serde(default)]
    normal: Option<NormalFile>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalFile {
    mean: f64,
    sd: f64,
}

/// A parameter's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Bool(bool),
    Number(f64),
    Text(String),
}

impl Value {
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Number(x) => Some(*x),
            _ => None,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Number(x) => write!(f, "{x}"),
            Value::Text(t) => write!(f, "{t}"),
        }
    }
}

/// What can be varied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// SUMO's `--scale`: the demand, as a multiple of the scenario's.
    DemandScale,
    /// The share of vehicles (the ego's aside) the model drives.
    ControlFraction,
    /// The vType whose vehicles the model drives (instead of a share).
    ControlType,
    /// Whether a learned model samples its actions (true) or acts with its mean.
    Stochastic,
    /// The background's SUMO driver parameters, on every vType but the ego's.
    Tau,
    Sigma,
    SpeedFactor,
}

impl Parameter {
    pub const ALL: [Parameter; 7] = [Parameter::DemandScale, Parameter::ControlFraction, Parameter::ControlType, Parameter::Stochastic, Parameter::Tau, Parameter::Sigma, Parameter::SpeedFactor];

    pub fn name(self) -> &'static str {
        match self {
            Parameter::DemandScale => "demand_scale",
            Parameter::ControlFraction => "control_fraction",
            Parameter::ControlType => "control_type",
            Parameter::Stochastic => "stochastic",
            Parameter::Tau => "tau",
            Parameter::Sigma => "sigma",
            Parameter::SpeedFactor => "speed_factor",
        }
    }

    fn parse(name: &str) -> Option<Parameter> {
        Parameter::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The values it may take: Err says why `v` is not one.
    fn check(self, v: &Value) -> Result<(), String> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        match (self, v) {
            (Parameter::ControlType, Value::Text(t)) if !t.is_empty() => Ok(()),
            (Parameter::Stochastic, Value::Bool(_)) => Ok(()),
            (Parameter::ControlFraction, Value::Number(x)) if (0.0..=1.0).contains(x) => Ok(()),
            (Parameter::Sigma, Value::Number(x)) if (0.0..=1.0).contains(x) => Ok(()),
            (Parameter::DemandScale | Parameter::Tau | Parameter::SpeedFactor, Value::Number(x)) if positive(*x) => Ok(()),
            (Parameter::ControlType, _) => Err("a vType id".into()),
            (Parameter::Stochastic, _) => Err("true or false".into()),
            (Parameter::ControlFraction | Parameter::Sigma, _) => Err("a number from 0 to 1".into()),
            _ => Err("a number above 0".into()),
        }
    }

    fn numeric(self) -> bool {
        !matches!(self, Parameter::ControlType | Parameter::Stochastic)
    }
}

/// A parameter's distribution, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Distribution {
    /// One of these, each as likely.
    Values(Vec<Value>),
    /// Uniform on [lo, hi]; on a grid, `steps` evenly spaced points.
    Uniform { lo: f64, hi: f64, steps: Option<usize> },
    /// Normal, clamped to [lo, hi].
    Normal { mean: f64, sd: f64, lo: f64, hi: f64 },
}

impl Distribution {
    /// The value at quantile `u` in [0, 1) (the samplers draw in the unit cube).
    pub fn at(&self, u: f64) -> Value {
        let u = u.clamp(0.0, 1.0 - 1e-12);
        match self {
            Distribution::Values(v) => v[((u * v.len() as f64) as usize).min(v.len() - 1)].clone(),
            Distribution::Uniform { lo, hi, .. } => Value::Number(lo + u * (hi - lo)),
            Distribution::Normal { mean, sd, lo, hi } => Value::Number((mean + sd * super::sampler::normal_quantile(u.max(1e-12))).clamp(*lo, *hi)),
        }
    }

    /// How many points the grid has, if it has a finite grid.
    pub fn grid_len(&self) -> Option<usize> {
        match self {
            Distribution::Values(v) => Some(v.len()),
            Distribution::Uniform { steps: Some(n), .. } => Some(*n),
            _ => None,
        }
    }

    /// The grid's points, if it has a finite grid.
    pub fn grid(&self) -> Option<Vec<Value>> {
        match self {
            Distribution::Values(v) => Some(v.clone()),
            Distribution::Uniform { lo, hi, steps: Some(n) } if *n == 1 => Some(vec![Value::Number(0.5 * (lo + hi))]),
            Distribution::Uniform { lo, hi, steps: Some(n) } => Some((0..*n).map(|i| Value::Number(lo + (hi - lo) * i as f64 / (*n - 1) as f64)).collect()),
            _ => None,
        }
    }
}

pub(super) fn dimensions(written: &BTreeMap<String, DimensionFile>) -> Result<Vec<(Parameter, Distribution)>, String> {
    let mut out = Vec::new();
    for (name, d) in written {
        let p = Parameter::parse(name).ok_or_else(|| format!("unknown parameter '{name}' (known: {})", Parameter::ALL.map(Parameter::name).join(", ")))?;
        let dist = match (&d.values, d.range, d.normal) {
            (Some(values), None, None) if d.steps.is_none() => {
                if values.is_empty() {
                    return Err(format!("parameter '{name}': `values` is empty"));
                }
                for v in values {
                    p.check(v).map_err(|want| format!("parameter '{name}': {v} is not {want}"))?;
                }
                Distribution::Values(values.clone())
            }
            (None, Some([lo, hi]), None) => {
                if !(lo < hi) || !p.numeric() {
                    return Err(format!("parameter '{name}': `range` needs a numeric parameter and lo < hi"));
                }
                for x in [lo, hi] {
                    p.check(&Value::Number(x)).map_err(|want| format!("parameter '{name}': {x} is not {want}"))?;
                }
                if d.steps == Some(0) {
                    return Err(format!("parameter '{name}': `steps` must be 1 or more"));
                }
                Distribution::Uniform { lo, hi, steps: d.steps }
            }
            (None, range, Some(NormalFile { mean, sd })) if d.steps.is_none() => {
                let [lo, hi] = range.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
                if !(sd > 0.0 && mean.is_finite()) || !p.numeric() {
                    return Err(format!("parameter '{name}': `normal` needs a numeric parameter, a finite mean and sd > 0"));
                }
                // the clamp must keep every value legal
                let (lo, hi) = (lo.max(if p == Parameter::ControlFraction || p == Parameter::Sigma { 0.0 } else { 1e-6 }), if p == Parameter::ControlFraction || p == Parameter::Sigma { hi.min(1.0) } else { hi });
                if !(lo < hi) {
                    return Err(format!("parameter '{name}': the clamp [{lo}, {hi}] is empty"));
                }
                Distribution::Normal { mean, sd, lo, hi }
            }
            _ => return Err(format!("parameter '{name}': give exactly one of `values`, `range` (with `steps` for a grid) or `normal` (with an optional `range` clamp)")),
        };
        out.push((p, dist));
    }
    out.sort_by_key(|(p, _)| *p);
    Ok(out)
}
