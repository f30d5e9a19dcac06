//! Generated highways (`sumo-gail nets random`): a fixed set of seeds (of the
//! development range, below 1000) built by netconvert, loaded by SUMO and
//! driven by IDM + MOBIL at 30 % and 100 % control. `make networks-check`
//! runs the measuring range at scale.
mod common;

use std::process::Command;

use common::scratch_dir;

fn sumo_gail() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
}

/// Seeds whose layouts, between them, have every element (the layout's test
/// checks that seeds do; these are a few fixed ones) and both kinds of junction.
const SEEDS: [u64; 4] = [0, 2, 3, 9];

#[test]
fn generated_networks_build_load_and_lose_no_car() {
    let dir = scratch_dir("generated_networks");
    let out = sumo_gail().args(["nets", "random", "--seed", "0", "--count", "10", "--out"]).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let made = summary.as_array().unwrap();
    assert_eq!(made.len(), 10);
    assert!(made.iter().any(|g| g["internal_links"] == false) && made.iter().any(|g| g["internal_links"] == true), "both kinds of junction");
    // the same seed, the same files
    let again = scratch_dir("generated_networks_again");
    assert!(sumo_gail().args(["nets", "random", "--seed", "3", "--out"]).arg(&again).status().unwrap().success());
    for ext in ["nod.xml", "edg.xml", "con.xml", "rou.xml", "sumocfg"] {
        assert_eq!(std::fs::read(dir.join(format!("random-3.{ext}"))).unwrap(), std::fs::read(again.join(format!("random-3.{ext}"))).unwrap(), "{ext}");
    }
    for seed in SEEDS {
        for fraction in ["0.3", "1"] {
            let cfg = dir.join(format!("random-{seed}.sumocfg"));
            let metrics = dir.join(format!("m-{seed}-{fraction}.json"));
            let run = sumo_gail().arg("run").arg(&cfg).args(["--policy", "idm-mobil", "--control-fraction", fraction, "--steps", "600", "--quiet", "--metrics-out"]).arg(&metrics).output().unwrap();
            assert!(run.status.success(), "seed {seed}: {}", String::from_utf8_lossy(&run.stderr));
            let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
            assert!(m["controlled_vehicles"].as_u64().unwrap() > 5, "seed {seed} at {fraction}: {m}");
            // a car crossing a junction without internal lanes is no longer put on no lane
            assert_eq!(m["placed_on_no_lane"], 0, "seed {seed} at {fraction}");
            assert!(m["background"]["mean_speed"].as_f64().unwrap() > 0.0 || fraction == "1", "seed {seed}: SUMO's own cars are measured");
        }
    }
}

#[test]
fn a_networks_check_runs_its_sweep_and_tabulates_by_model_demand_and_element() {
    let dir = scratch_dir("networks_check");
    let run = || {
        sumo_gail()
            .current_dir(common::repo())
            .args(["nets", "check", "--networks", "2", "--first-seed", "3", "--demands", "free", "--fractions", "0.3", "--steps", "200", "--models", "idm-mobil,env=route:safe:lateral:idm", "--out"])
            .arg(&dir)
            .output()
            .unwrap()
    };
    let out = run();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for row in ["| idm-mobil | 30 % | all |", "| env | 30 % | all |", "| idm-mobil | 30 % | free |"] {
        assert!(report.contains(row), "{row} in {report}");
    }
    // the envelopes' account of the enveloped model, none for the bare one
    let env_row = report.lines().find(|l| l.starts_with("| env | 30 % | all |")).unwrap();
    assert!(env_row.contains("route ") && env_row.contains("safe ") && env_row.contains("lateral "), "{env_row}");
    assert!(report.lines().find(|l| l.starts_with("| idm-mobil | 30 % | all |")).unwrap().ends_with("| - |"));
    assert_eq!(std::fs::read_to_string(dir.join("sweep/results.jsonl")).unwrap().lines().count(), 4);
    // run again: every cell is there already, the same report
    let again = run();
    assert!(again.status.success() && String::from_utf8_lossy(&again.stdout).contains("0 cells run now (4 already there)"), "{}", String::from_utf8_lossy(&again.stdout));
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), report);
}
