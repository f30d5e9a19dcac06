//! The `sumo-gail` binary as a user runs it.
mod common;

use std::process::Command;

use common::{scratch_dir, sumo_lock, synthetic_config, synthetic_config_with_step};

fn sumo_gail() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
}

#[test]
fn run_writes_fcd_and_metrics_and_prints_a_summary() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_run");
    let (fcd, metrics) = (dir.join("fcd.csv"), dir.join("metrics.json"));
    let out = sumo_gail()
        .args(["run", synthetic_config().to_str().unwrap(), "--policy", "idm", "--steps", "600", "--seed", "3", "--quiet"])
        .arg("--fcd-out")
        .arg(&fcd)
        .arg("--metrics-out")
        .arg(&metrics)
        .args(["--sumo-arg=--no-warnings", "--sumo-arg=true"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for line in ["vehicles controlled", "collisions", "off-road", "hard brakes", "mean speed"] {
        assert!(stdout.contains(line), "summary lacks '{line}':\n{stdout}");
    }

    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    for key in ["controlled_vehicles", "collisions", "off_road", "hard_brakes", "mean_speed"] {
        assert!(json.get(key).is_some(), "metrics lack {key}: {json}");
    }
    assert!(json["controlled_vehicles"].as_u64().unwrap() > 20);
    assert_eq!(json["collisions"].as_u64(), Some(0));
    assert!(json["mean_speed"].as_f64().unwrap() > 20.0);

    let mut reader = csv::ReaderBuilder::new().delimiter(b';').from_path(&fcd).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    for col in ["timestep_time", "vehicle_id", "vehicle_x", "vehicle_y", "vehicle_angle", "vehicle_speed", "vehicle_lane", "vehicle_pos", "vehicle_type"] {
        assert!(header.iter().any(|h| h == col), "FCD lacks {col}: {header:?}");
    }
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert!(rows.len() > 1000);
    let last_time: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!((last_time - 60.0).abs() < 1e-6, "600 steps of 0.1 s end at 60 s, got {last_time}");
    // the FCD is in SUMO's frame: on the straight mainline the angle is 90 degrees
    let up = rows.iter().find(|r| r[3].starts_with("up_")).unwrap();
    assert_eq!(&up[1], "90.00");
}

/// `make demo`'s scene with the shipped policy: it loads, drives a third of
/// the cars, and stays within loose bounds of safe driving (the README gives
/// its measured rates).
#[test]
fn the_shipped_policy_drives_the_demo_scene() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_demo");
    let metrics = dir.join("metrics.json");
    let repo = common::repo();
    let policy = repo.join("configs/policies/us101_rail.pt");
    let meta = sumo_gail::policy::GaussianPolicy::load(&policy).unwrap().meta().clone();
    assert_eq!(meta.training.method, "rail");
    let out = sumo_gail()
        .arg("run")
        .arg(repo.join("sumo_nets/us101/demo/us101-0805am-0820am.sumocfg"))
        .arg("--policy")
        .arg(&policy)
        .args(["--control-fraction", "0.33", "--end-on-collision", "--seed", "42", "--steps", "1200", "--quiet"])
        .arg("--metrics-out")
        .arg(&metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert!(m["controlled_vehicles"].as_u64().unwrap() > 30, "{m}");
    assert!(m["agent_steps"].as_u64().unwrap() > 10_000, "{m}");
    for (rate, bound) in [("collision_rate", 0.01), ("off_road_rate", 0.03), ("hard_brake_rate", 0.03)] {
        assert!(m[rate].as_f64().unwrap() < bound, "{rate} over {bound}: {m}");
    }
    // congested, as the training data: SUMO's own drivers set the pace
    let speed = m["mean_speed"].as_f64().unwrap();
    assert!(speed > 2.0 && speed < 20.0, "{m}");
}

#[test]
fn run_refuses_bad_inputs_with_messages_that_name_them() {
    let _g = sumo_lock();
    let out = sumo_gail().args(["run", "/no/such/scenario.sumocfg", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/scenario.sumocfg"));

    let dir = scratch_dir("cli_bad");
    let cfg = synthetic_config_with_step(&dir, 0.25);
    let out = sumo_gail().args(["run", cfg.to_str().unwrap(), "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("step length of 0.25"), "{stderr}");

    let out = sumo_gail().args(["run", synthetic_config().to_str().unwrap(), "--policy", "nonsense", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown controller 'nonsense'"));

    let out = sumo_gail().args(["run", synthetic_config().to_str().unwrap(), "--control-fraction", "1.5", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1.5"));
}

#[test]
fn help_explains_every_run_flag() {
    let out = sumo_gail().args(["run", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in ["--policy", "--steps", "--seed", "--control-count", "--control-fraction", "--control-ids", "--control-type", "--initial-only", "--warmup", "--fcd-out", "--metrics-out", "--sumo-arg", "--quiet"] {
        assert!(help.contains(flag), "--help lacks {flag}");
    }
}
