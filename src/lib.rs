//! sumo-gail: learned human drivers co-simulated with SUMO.
//!
//! Layers, each using only those above it in this list ([`seed`], [`angle`],
//! [`math`] (sin, exp ... with the same bits on every processor), [`output`], [`fonts`],
//! [`compute`] and [`process`] (child processes answering JSON lines) are small helpers
//! every layer may use):
//! - [`ffi`]: the C shim over libsumo and its bindgen output;
//! - [`sumo`]: the safe handle on one SUMO simulation (SUMO's frame is converted here;
//!   SUMO's account of the demand and its messages come back at close);
//! - [`road`], [`scene`], [`features`], [`dynamics`], [`ngsim`]: pure geometry, observation,
//!   driving context, motion and NGSIM data code, with no SUMO calls;
//! - [`env`]: the co-simulation environment (SUMO + controlled vehicles + features + events);
//! - [`control`], [`policy`], [`scenario`], [`demonstrations`], [`style_demos`]: the rule-based
//!   drivers (IDM, IDM + MOBIL, the oval's four styles), learned policies (driven by a
//!   plain-Rust forward pass, `policy::net`, libtorch's only for training), NGSIM scenarios,
//!   demonstration extraction and the oval's style demonstrations; [`nets`]: random highway
//!   scenarios (a layout per seed, written as plain XML for netconvert, with demand);
//! - [`episode`]: the one episode loop, which hands every step to observers;
//! - [`train`]: behavioural cloning and the adversarial trainer; [`evaluation`]: models
//!   against the log (RMSE by horizon, emergent metrics) and against each other;
//!   [`sweep`]: batch safety-validation sweeps (plans, samplers, cells, results, reports);
//! - [`render`]: top-down animations of a run's FCD output on the network's lanes;
//! - the `sumo-gail` binary's `cli` module: run, render, bench, train, eval, sweep.
pub mod angle;
pub mod compute;
pub mod control;
pub mod demonstrations;
pub mod dynamics;
pub mod env;
pub mod episode;
pub mod evaluation;
pub mod features;
pub mod ffi;
pub mod fonts;
pub mod ngsim;
pub mod math;
pub mod nets;
pub mod output;
pub mod plot;
pub mod road;
pub mod scenario;
pub mod scene;
pub mod policy;
pub mod process;
pub mod render;
pub mod seed;
pub mod style_demos;
pub mod sumo;
pub mod sweep;
pub mod train;
