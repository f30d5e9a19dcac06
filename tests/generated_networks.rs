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
}

/// Every demand level x controlled share x step length once, the seeds taken
/// in turn: (demand, share, step length, seed).
fn cases() -> Vec<(&'static str, &'static str, &'static str, u64)> {
    let mut cases = Vec::new();
    for demand in ["free", "moderate", "congested"] {
        for fraction in ["0.3", "1"] {
            for step in ["0.1", "0.2"] {
                cases.push((demand, fraction, step, SEEDS[cases.len() % SEEDS.len()]));
            }
        }
    }
    cases
}

#[test]
fn idm_mobil_on_generated_networks_at_every_demand_share_and_step_length() {
    let dir = scratch_dir("generated_networks_driven");
    let mut failures = Vec::new();
    for (demand, fraction, step, seed) in cases() {
        let nets = dir.join(demand);
        let cfg = nets.join(format!("random-{seed}.sumocfg"));
        if !cfg.exists() {
            let out = sumo_gail().args(["nets", "random", "--seed", &seed.to_string(), "--demand", demand, "--out"]).arg(&nets).output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        }
        // the generator's own step length replaced by the one under test
        let text = std::fs::read_to_string(&cfg).unwrap();
        let at = text.find("<step-length value=\"").unwrap() + "<step-length value=\"".len();
        let stepped = nets.join(format!("random-{seed}-step{step}.sumocfg"));
        std::fs::write(&stepped, format!("{}{step}{}", &text[..at], &text[at + text[at..].find('"').unwrap()..])).unwrap();
        let metrics = nets.join(format!("m-{seed}-{fraction}-{step}.json"));
        let run = sumo_gail().arg("run").arg(&stepped).args(["--policy", "idm-mobil", "--control-fraction", fraction, "--steps", "600", "--quiet", "--metrics-out"]).arg(&metrics).output().unwrap();
        let case = format!("seed {seed}, {demand}, {fraction} controlled, step {step} s");
        assert!(run.status.success(), "{case}: {}", String::from_utf8_lossy(&run.stderr));
        let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
        assert!(m["controlled_vehicles"].as_u64().unwrap() > 5, "{case}: {m}");
        assert!(m["background"]["mean_speed"].as_f64().unwrap() > 0.0 || fraction == "1", "{case}: SUMO's own cars are measured");
        // a car crossing a junction without internal lanes is no longer put on no lane
        for (key, most) in [("placed_on_no_lane", 0), ("colliding_vehicles", 0)] {
            let n = m[key].as_u64().unwrap();
            if n > most {
                failures.push(format!("{case}: {key} {n}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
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

#[test]
fn zero_networks_steps_or_jobs_are_refused_naming_the_option() {
    let dir = scratch_dir("networks_check_zero");
    for (option, args) in [("--networks", ["--networks", "0"]), ("--steps", ["--steps", "0"]), ("--jobs", ["--jobs", "0"])] {
        let out = sumo_gail().args(["nets", "check"]).args(args).arg("--out").arg(&dir).output().unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && text.contains(option), "{option}: {text}");
    }
    let out = sumo_gail().args(["nets", "random", "--count", "0", "--out"]).arg(&dir).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--count"));
    assert!(!dir.join("networks.json").exists(), "nothing written");
}
