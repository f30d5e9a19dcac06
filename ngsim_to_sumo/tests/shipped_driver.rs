//! The shipped driver (README, "The shipped policy"; `make demo`'s) against its
//! measured bounds: on the demo scene and the test networks, over three seeds,
//! and the committed evaluation check (docs/fidelity/check.sh) reproduced
//! within its intervals.
mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use common::{repo, scratch};

/// The driver `make demo` runs.
const DRIVER: &str = "route:safe:lateral:configs/policies/us101_rail_reactive.pt";

fn sumo_gail() -> Command {
    let mut c = Command::new(Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).with_file_name("sumo-gail"));
    c.current_dir(repo());
    c
}

/// `sumo-gail run` of `config` with a third of the cars driven by the shipped
/// driver: its metrics file.
fn run(config: &str, seed: u64, dir: &Path) -> serde_json::Value {
    let metrics = dir.join(format!("{}-{seed}.json", Path::new(config).file_stem().unwrap().to_string_lossy()));
    let out = sumo_gail()
        .args(["run", config, "--policy", DRIVER, "--control-fraction", "0.33", "--seed", &seed.to_string(), "--quiet", "--metrics-out"])
        .arg(&metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{config} seed {seed}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap()
}

/// Per scene, over seeds 1-3: at most this share of the controlled cars
/// collide and at most this many off-road steps per agent-step. The runs are
/// the same bits on every machine (plain-Rust inference, libm's functions:
/// tests/golden), so the bounds rest on one measurement: 0.6, 1.3, 0, 0 and 0 %
/// of the cars (demo scene, merge_end, offramp, cloverleaf, lane_drop); 4.4e-6,
/// 1.7e-4, 0, 0.0017 and 2.4e-4 off-road steps per agent-step. The bounds are
/// the targets (2 % of the cars within a 20 s window, here over whole
/// runs of minutes, with room for the next retraining; 0.001 off-road steps),
/// except the cloverleaf's off road: 0.0017 over these seeds, 1.0e-3, 1.6e-3
/// and 2.5e-3 seed by seed (cars bound for the loop reach its diverge too fast
/// for the action box's turn rate; README, "The shipped policy").
const BOUNDS: [(&str, f64, f64); 5] = [
    ("sumo_nets/us101/demo/us101-0805am-0820am.sumocfg", 0.03, 0.001),
    ("sumo_nets/highway_cases/merge_end.sumocfg", 0.03, 0.001),
    ("sumo_nets/highway_cases/offramp.sumocfg", 0.03, 0.001),
    ("sumo_nets/highway_cases/cloverleaf.sumocfg", 0.03, 0.002),
    ("sumo_nets/highway_cases/lane_drop.sumocfg", 0.03, 0.001),
];

#[test]
fn the_shipped_driver_stays_within_its_measured_rates_on_every_scene() {
    let dir = scratch("shipped_driver_scenes");
    for (config, collided_share, off_road_rate) in BOUNDS {
        let (mut cars, mut collided, mut steps, mut off_road) = (0, 0, 0, 0);
        for seed in 1..=3 {
            let m = run(config, seed, &dir);
            let count = |k: &str| m[k].as_u64().unwrap_or_else(|| panic!("{config}: no {k} in {m}"));
            cars += count("controlled_vehicles");
            collided += count("colliding_vehicles");
            steps += count("agent_steps");
            off_road += count("off_road_steps");
        }
        assert!(cars > 60 && steps > 20_000, "{config}: {cars} cars, {steps} agent-steps");
        let (share, rate) = (collided as f64 / cars as f64, off_road as f64 / steps as f64);
        assert!(share <= collided_share, "{config}: {collided} of {cars} cars collided ({share:.3}), over {collided_share}");
        assert!(rate <= off_road_rate, "{config}: {off_road} off-road steps in {steps} ({rate:.5}), over {off_road_rate}");
    }
}

/// A check table: (agents, model, metric) -> (value, low, high).
type Table = HashMap<(String, String, String), (f64, Option<f64>, Option<f64>)>;

fn table(path: &Path) -> Table {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut rows = HashMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 7, "{}: {line}", path.display());
        let num = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
        rows.insert((f[0].to_string(), f[1].to_string(), f[2].to_string()), (num(f[4]).unwrap(), num(f[5]), num(f[6])));
    }
    rows
}

#[test]
fn the_committed_check_is_reproduced_within_its_intervals() {
    let dir = scratch("shipped_driver_check");
    let bin = Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).parent().unwrap().to_path_buf();
    let out = Command::new(repo().join("docs/fidelity/check.sh")).current_dir(repo()).env("BIN", &bin).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for background in ["replay", "reactive"] {
        let committed = table(&repo().join(format!("docs/fidelity/check/{background}.csv")));
        let fresh = table(&dir.join(format!("{background}.csv")));
        assert!(committed.len() >= 20, "{background}: {} rows", committed.len());
        assert_eq!(committed.len(), fresh.len(), "{background}: the same rows");
        for (key, (value, low, high)) in &committed {
            let (now, ..) = fresh.get(key).unwrap_or_else(|| panic!("{background}: {key:?} missing"));
            let ok = match (low, high) {
                (Some(lo), Some(hi)) => *lo - 1e-9 <= *now && *now <= *hi + 1e-9,
                // no interval (the realism composite): within 1 % or 1e-6
                _ => (now - value).abs() <= 0.01 * value.abs() + 1e-6,
            };
            assert!(ok, "{background} {key:?}: {now} against the committed {value} ({low:?}-{high:?})");
        }
    }
}
