//! A sweep's plan (`sumo-gail sweep plan.toml`): the models, the scenarios,
//! the parameters to vary and their distributions, the sampler and what
//! counts as a failure. Read and checked once (`Plan::load`); everything
//! after works on the checked form. Paths in it are relative to the
//! directory the sweep runs from, as on `sumo-gail run`'s command line.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use super::parameters::{Distribution, Parameter, Value};
use super::parameters::{dimensions, DimensionFile};
use super::SweepError;

/// The plan as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    name: String,
    #[serde(default)]
    seed: u64,
    models: Vec<Model>,
    scenarios: Vec<Scenario>,
    #[serde(default)]
    ego: Option<Ego>,
    #[serde(default)]
    parameters: BTreeMap<String, DimensionFile>,
    sampler: Sampler,
    #[serde(default)]
    failure: Failure,
    /// Seeds per parameter point (replicates).
    #[serde(default = "one")]
    seeds: usize,
    /// s of wall time a cell may take before it is stopped and failed.
    #[serde(default = "default_timeout")]
    cell_timeout: f64,
}

fn one() -> usize {
    1
}

fn default_timeout() -> f64 {
    600.0
}

/// A driver to validate the scenarios with: `driver` is a controller spec as
/// `sumo-gail run --policy` takes it (a policy file, `idm-mobil`, envelopes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub name: String,
    pub driver: String,
}

/// A scenario: a SUMO one (`sumocfg`: its demand and drivers are the
/// background) run for `steps` 0.1 s steps after `warmup` s of SUMO alone,
/// the model driving each vehicle (the ego's aside) with probability
/// `control_fraction` unless a parameter chooses them; or a window of a
/// period of an expert-trajectory store (`store`), drawn by the cell's seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sumocfg: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub store: Option<StoreScenario>,
    pub steps: usize,
    #[serde(default)]
    pub warmup: f64,
    #[serde(default = "all")]
    pub control_fraction: f64,
}

/// A window of an expert-trajectory store (`ngsim_to_sumo convert`'s CSV):
/// `prime` s of the log, then the model drives `agents` of its cars for the
/// scenario's steps, the others replayed as logged or driven by SUMO's models
/// (`background`), as `sumo-gail eval` runs its scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoreScenario {
    pub file: PathBuf,
    /// The network alone (e.g. sumo_nets/us101/us101.sumocfg).
    pub network: PathBuf,
    pub background: crate::scenario::Background,
    #[serde(default = "ten")]
    pub agents: usize,
    #[serde(default = "five")]
    pub prime: f64,
}

fn ten() -> usize {
    10
}

fn five() -> f64 {
    5.0
}

fn all() -> f64 {
    1.0
}

/// The system under test: the vehicles of this vType, or this one vehicle.
/// Its safety measures decide a cell's failure (without an ego, the
/// controlled vehicles' do). By default SUMO drives it (its own model is what
/// is validated) and the models drive a share of the others; with `driven =
/// true` the models drive the ego (a policy is what is validated) and SUMO
/// the rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ego {
    #[serde(default)]
    pub vtype: Option<String>,
    #[serde(default)]
    pub id: Option<String>,
    #[serde(default)]
    pub driven: bool,
}

/// When a cell fails: a collision of a subject, a TTC or a PET under its threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    #[serde(default = "yes")]
    pub collision: bool,
    #[serde(default)]
    pub ttc_below: Option<f64>,
    #[serde(default)]
    pub pet_below: Option<f64>,
}

fn yes() -> bool {
    true
}

impl Default for Failure {
    fn default() -> Self {
        Failure { collision: true, ttc_below: None, pet_below: None }
    }
}

/// How the parameter points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Sampler {
    /// Every combination of the dimensions' values.
    Grid,
    /// `points` independent draws.
    Random { points: usize },
    /// `points` of the Halton sequence (low discrepancy).
    Halton { points: usize },
    /// Cross-entropy search for failures: `generations` of `per_generation`
    /// points each per model and scenario, each generation drawn from a
    /// proposal fitted to the previous ones' most severe `elite` share.
    CrossEntropy {
        generations: usize,
        per_generation: usize,
        #[serde(default = "default_elite")]
        elite: f64,
        /// Weight of the new fit against the old proposal.
        #[serde(default = "default_smoothing")]
        smoothing: f64,
    },
}

fn default_elite() -> f64 {
    0.2
}

fn default_smoothing() -> f64 {
    0.7
}

/// The most cells a plan may have.
pub const MAX_CELLS: usize = 1_000_000;

/// The checked plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub name: String,
    pub seed: u64,
    pub models: Vec<Model>,
    pub scenarios: Vec<Scenario>,
    pub ego: Option<Ego>,
    /// In `Parameter` order.
    pub parameters: Vec<(Parameter, Distribution)>,
    pub sampler: Sampler,
    pub failure: Failure,
    pub seeds: usize,
    pub cell_timeout: f64,
    /// SHA-256 of the plan file's bytes: results of different plans never mix.
    pub hash: String,
}

impl Plan {
    pub fn load(path: &Path) -> Result<Plan, SweepError> {
        let bytes = std::fs::read(path).map_err(|e| SweepError::Io { file: path.to_path_buf(), message: e.to_string() })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            SweepError::Plan { file: path.to_path_buf(), message: format!("line {line}: not UTF-8 text (byte {at} is 0x{:02x}); TOML plans are UTF-8", e.as_bytes()[at]) }
        })?;
        Plan::parse(&text, path)
    }

    /// Parses and checks `text` (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Plan, SweepError> {
        let bad = |message: String| SweepError::Plan { file: path.to_path_buf(), message };
        let file: PlanFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        let plan = Plan {
            hash: super::results::sha256_hex(text.as_bytes()),
            parameters: dimensions(&file.parameters).map_err(bad)?,
            name: file.name,
            seed: file.seed,
            models: file.models,
            scenarios: file.scenarios,
            ego: file.ego,
            sampler: file.sampler,
            failure: file.failure,
            seeds: file.seeds,
            cell_timeout: file.cell_timeout,
        };
        plan.check().map_err(bad)?;
        Ok(plan)
    }

    fn check(&self) -> Result<(), String> {
        if self.name.trim().is_empty() {
            return Err("`name` is empty".into());
        }
        unique("models", self.models.iter().map(|m| m.name.as_str()))?;
        unique("scenarios", self.scenarios.iter().map(|s| s.name.as_str()))?;
        for s in &self.scenarios {
            if s.steps == 0 {
                return Err(format!("scenario '{}': `steps` must be 1 or more", s.name));
            }
            if !(s.warmup.is_finite() && s.warmup >= 0.0) {
                return Err(format!("scenario '{}': `warmup` must be 0 or more seconds", s.name));
            }
            if !(0.0..=1.0).contains(&s.control_fraction) {
                return Err(format!("scenario '{}': `control_fraction` must lie in [0, 1]", s.name));
            }
            self.check_source(s)?;
        }
        if let Some(ego) = &self.ego {
            if ego.vtype.is_some() == ego.id.is_some() {
                return Err("[ego] names exactly one of `vtype` and `id`".into());
            }
            if ego.driven && self.parameters.iter().any(|(p, _)| matches!(p, Parameter::ControlFraction | Parameter::ControlType)) {
                return Err("[ego] `driven = true`: the models drive the ego alone, so `control_fraction` and `control_type` choose nothing".into());
            }
        }
        if self.seeds == 0 {
            return Err("`seeds` must be 1 or more".into());
        }
        if !(self.cell_timeout.is_finite() && self.cell_timeout > 0.0) {
            return Err("`cell_timeout` must be a positive number of seconds".into());
        }
        for threshold in [self.failure.ttc_below, self.failure.pet_below].into_iter().flatten() {
            if !(threshold.is_finite() && threshold > 0.0) {
                return Err(format!("[failure] thresholds must be positive seconds; got {threshold}"));
            }
        }
        if !self.failure.collision && self.failure.ttc_below.is_none() && self.failure.pet_below.is_none() {
            return Err("[failure] counts nothing: set `collision`, `ttc_below` or `pet_below`".into());
        }
        let has = |p: Parameter| self.parameters.iter().any(|(q, _)| *q == p);
        if has(Parameter::ControlFraction) && has(Parameter::ControlType) {
            return Err("`control_fraction` and `control_type` both choose the controlled vehicles: vary one".into());
        }
        self.check_sampler()?;
        self.check_size()
    }

    /// Every cell is held in memory while the sweep runs, and a plan's size is
    /// a product that a typo can make astronomic: it is bounded here, before
    /// anything is drawn.
    fn check_size(&self) -> Result<(), String> {
        let cells = self.cell_count();
        if cells > MAX_CELLS as u128 {
            return Err(format!("the plan has {cells} cells, more than the {MAX_CELLS} one sweep holds: fewer points, seeds, grid steps or generations (or several plans)"));
        }
        Ok(())
    }

    /// How many cells the plan has (saturating: a product of the plan's counts).
    fn cell_count(&self) -> u128 {
        let per_point = (self.scenarios.len() as u128).saturating_mul(self.models.len() as u128);
        let points = match self.sampler {
            Sampler::Grid => self.parameters.iter().map(|(_, d)| d.grid_len().unwrap_or(1) as u128).fold(1u128, u128::saturating_mul),
            Sampler::Random { points } | Sampler::Halton { points } => points as u128,
            Sampler::CrossEntropy { generations, per_generation, .. } => (generations as u128).saturating_mul(per_generation as u128),
        };
        points.saturating_mul(self.seeds as u128).saturating_mul(per_point)
    }

    /// The plan's cell count (a checked plan's is at most `MAX_CELLS`).
    pub fn cells(&self) -> usize {
        self.cell_count() as usize
    }

    /// A scenario's files exist; a store scenario gets no parameter or ego
    /// that only a SUMO scenario has.
    fn check_source(&self, s: &Scenario) -> Result<(), String> {
        let exists = |what: &str, p: &Path| if p.is_file() { Ok(()) } else { Err(format!("scenario '{}': {what} '{}' is not a file", s.name, p.display())) };
        match (&s.sumocfg, &s.store) {
            (Some(cfg), None) => exists("`sumocfg`", cfg),
            (None, Some(store)) => {
                exists("the store's `file`", &store.file)?;
                exists("the store's `network`", &store.network)?;
                if store.agents == 0 || !(store.prime.is_finite() && store.prime >= 0.0) {
                    return Err(format!("scenario '{}': the store needs 1 or more `agents` and a `prime` of 0 or more seconds", s.name));
                }
                if self.ego.is_some() {
                    return Err(format!("scenario '{}': an [ego] needs SUMO scenarios (`sumocfg`); in a store's window the controlled cars are the subjects", s.name));
                }
                if let Some((p, _)) = self.parameters.iter().find(|(p, _)| matches!(p, Parameter::DemandScale | Parameter::ControlFraction | Parameter::ControlType)) {
                    return Err(format!("scenario '{}': '{}' has no meaning in a store's window (its demand is the log's, `agents` its controlled cars)", s.name, p.name()));
                }
                Ok(())
            }
            _ => Err(format!("scenario '{}': give exactly one of `sumocfg` and a [scenarios.store] table", s.name)),
        }
    }

    fn check_sampler(&self) -> Result<(), String> {
        match self.sampler {
            Sampler::Grid => {
                if let Some((p, _)) = self.parameters.iter().find(|(_, d)| d.grid_len().is_none()) {
                    return Err(format!("the grid sampler needs `values` or `range` with `steps` for '{}'", p.name()));
                }
            }
            Sampler::Random { points } | Sampler::Halton { points } if points == 0 => return Err("[sampler] `points` must be 1 or more".into()),
            Sampler::Random { .. } | Sampler::Halton { .. } => {}
            Sampler::CrossEntropy { generations, per_generation, elite, smoothing } => {
                if generations == 0 || per_generation < 2 {
                    return Err("[sampler] cross-entropy needs 1 or more `generations` of 2 or more points".into());
                }
                if !(elite > 0.0 && elite < 1.0) || !(smoothing > 0.0 && smoothing <= 1.0) {
                    return Err("[sampler] `elite` must lie in (0, 1) and `smoothing` in (0, 1]".into());
                }
                if self.parameters.is_empty() {
                    return Err("[sampler] cross-entropy needs parameters to search".into());
                }
                if self.seeds != 1 {
                    return Err("[sampler] cross-entropy draws a new point for every cell: `seeds` must be 1".into());
                }
                if let Some((p, _)) = self.parameters.iter().find(|(_, d)| matches!(d, Distribution::Values(_))) {
                    return Err(format!("[sampler] cross-entropy searches ranges and normals; '{}' has `values`", p.name()));
                }
            }
        }
        Ok(())
    }

    /// The parameter points' count for the non-adaptive samplers.
    pub fn points(&self) -> Option<usize> {
        match self.sampler {
            Sampler::Grid => Some(self.parameters.iter().map(|(_, d)| d.grid_len().unwrap_or(1)).product()),
            Sampler::Random { points } | Sampler::Halton { points } => Some(points),
            Sampler::CrossEntropy { .. } => None,
        }
    }
}

fn unique<'a>(what: &str, names: impl Iterator<Item = &'a str>) -> Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    let mut any = false;
    for n in names {
        any = true;
        if n.trim().is_empty() || n.contains(',') {
            return Err(format!("{what}: the name '{n}' is empty or has a comma"));
        }
        if !seen.insert(n) {
            return Err(format!("{what}: the name '{n}' is used twice"));
        }
    }
    if !any {
        return Err(format!("the plan names no {what}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(extra: &str) -> Result<Plan, SweepError> {
        let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/sumo_nets/highway_cases/merge_end.sumocfg");
        let text = format!(
            "name = \"t\"\nseed = 3\n[[models]]\nname = \"idm\"\ndriver = \"idm-mobil\"\n[[scenarios]]\nname = \"merge\"\nsumocfg = \"{cfg}\"\nsteps = 100\n{extra}"
        );
        Plan::parse(&text, Path::new("plan.toml"))
    }

    #[test]
    fn a_grid_plan_is_read_and_counted() {
        let p = plan("[sampler]\nkind = \"grid\"\n[parameters.demand_scale]\nvalues = [0.5, 1.0]\n[parameters.tau]\nrange = [0.5, 1.5]\nsteps = 3\n").unwrap();
        assert_eq!(p.points(), Some(6));
        assert_eq!(p.parameters[0].0, Parameter::DemandScale);
        assert_eq!(p.parameters[1].1.grid().unwrap(), vec![Value::Number(0.5), Value::Number(1.0), Value::Number(1.5)]);
        assert_eq!(p.hash.len(), 64);
    }

    #[test]
    fn bad_plans_say_what_is_wrong() {
        let err = |extra: &str| plan(extra).unwrap_err().to_string();
        assert!(err("[sampler]\nkind = \"grid\"\n[parameters.speed]\nvalues = [1.0]\n").contains("unknown parameter 'speed'"));
        assert!(err("[sampler]\nkind = \"grid\"\n[parameters.tau]\nrange = [0.5, 1.5]\n").contains("needs `values` or `range` with `steps` for 'tau'"));
        assert!(err("[sampler]\nkind = \"random\"\npoints = 4\n[parameters.control_fraction]\nvalues = [0.5, 2.0]\n").contains("2 is not a number from 0 to 1"));
        assert!(err("[sampler]\nkind = \"sobol\"\n").contains("plan.toml"));
        assert!(err("[sampler]\nkind = \"grid\"\n[ego]\nvtype = \"a\"\nid = \"b\"\n").contains("exactly one of `vtype` and `id`"));
        assert!(err("[sampler]\nkind = \"cross-entropy\"\ngenerations = 2\nper_generation = 4\n").contains("needs parameters"));
        assert!(err("[sampler]\nkind = \"grid\"\n[failure]\ncollision = false\n").contains("counts nothing"));
    }

    #[test]
    fn a_plan_too_large_to_hold_is_refused_with_its_count() {
        let err = plan("[sampler]\nkind = \"random\"\npoints = 1000000000000\n").unwrap_err().to_string();
        assert!(err.contains("1000000000000 cells") && err.contains(&MAX_CELLS.to_string()), "{err}");
        let err = plan("[sampler]\nkind = \"grid\"\n[parameters.tau]\nrange = [0.5, 1.5]\nsteps = 100000\n[parameters.sigma]\nrange = [0.1, 0.9]\nsteps = 100000\n").unwrap_err().to_string();
        assert!(err.contains("10000000000 cells"), "{err}");
        assert_eq!(plan("[sampler]\nkind = \"halton\"\npoints = 7\n").unwrap().cells(), 7);
    }

    #[test]
    fn distributions_map_the_unit_interval() {
        let u = Distribution::Uniform { lo: 1.0, hi: 3.0, steps: None };
        assert_eq!(u.at(0.25), Value::Number(1.5));
        let v = Distribution::Values(vec![Value::Bool(false), Value::Bool(true)]);
        assert_eq!((v.at(0.49), v.at(0.5), v.at(1.0)), (Value::Bool(false), Value::Bool(true), Value::Bool(true)));
        let n = Distribution::Normal { mean: 1.0, sd: 0.1, lo: 0.9, hi: 2.0 };
        assert!((n.at(0.5).number().unwrap() - 1.0).abs() < 1e-9);
        assert_eq!(n.at(0.0001).number(), Some(0.9), "clamped");
    }
}
