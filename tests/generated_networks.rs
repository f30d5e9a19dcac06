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
