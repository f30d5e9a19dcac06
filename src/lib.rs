//! sumo-gail: learned human drivers co-simulated with SUMO.
//!
//! Layers, each using only those above it in this list ([`seed`], [`angle`]
//! and [`output`] are small helpers every layer may use):
//! - [`ffi`]: the C shim over libsumo and its bindgen output;
//! - [`sumo`]: the safe handle on one SUMO simulation (SUMO's frame is converted here);
//! - [`road`], [`scene`], [`features`], [`dynamics`]: pure geometry, observation and motion
//!   code working on a scene snapshot, with no SUMO calls;
//! - [`env`]: the co-simulation environment (SUMO + controlled vehicles + features + events);
//! - [`control`]: controllers (the rule-based IDM baseline; learned policies later);
//! - [`cli`]: the `sumo-gail` command line (run, bench).
pub mod angle;
pub mod control;
pub mod demonstrations;
pub mod dynamics;
pub mod env;
pub mod features;
pub mod ffi;
pub mod ngsim;
pub mod output;
pub mod road;
pub mod scenario;
pub mod scene;
pub mod policy;
pub mod seed;
pub mod sumo;
pub mod train;
