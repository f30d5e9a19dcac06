//! The driving-styles experiment's expert data (issue 16): `sumo-gail styles
//! demos` on the oval track.
mod common;

use std::process::Command;

use common::{repo, scratch_dir, sumo_lock};
use sumo_gail::control::{ConstantVelocity, Controller, MobilParams, StyledTraffic};
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::episode::{self, Background, EpisodeError, Limits, Observer, Step};

#[test]
fn the_style_generator_writes_the_papers_demonstrations_in_four_separable_classes() {
    let out = scratch_dir("styles_demos");
    let run = Command::new(env!("CARGO_BIN_EXE_sumo-gail")).current_dir(repo()).args(["styles", "demos", "--out"]).arg(&out).output().unwrap();
    assert!(run.status.success(), "{}\n{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    // 960 and 480 demonstrations of 50 steps, each one car's, no id twice
    for (name, demos) in [("styles-train", 960), ("styles-validation", 480)] {
        let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join(format!("{name}.json"))).unwrap()).unwrap();
        let ids: Vec<&str> = meta["vehicles"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert_eq!((ids.len(), meta["records"].as_u64().unwrap()), (demos, demos as u64 * 50), "{name}");
        let unique: std::collections::HashSet<&&str> = ids.iter().collect();
        assert_eq!(unique.len(), demos);
        assert!(ids.iter().all(|id| ["aggressive.", "passive.", "speeder.", "tailgater."].iter().any(|s| id.starts_with(s)) && id.contains('#')), "{ids:?}");
        assert_eq!(std::fs::metadata(out.join(format!("{name}.bin"))).unwrap().len(), demos as u64 * 50 * 280);
    }
    // the classes differ as the paper specifies them: speed high for aggressive
    // and speeder, headway small for aggressive and tailgater, acceleration
    // large for aggressive and speeder
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("styles-summary.json")).unwrap()).unwrap();
    let get = |style: &str, key: &str| summary["train"][style][key].as_f64().unwrap_or_else(|| panic!("{style} {key}: {summary}"));
    let (fast, slow) = (["aggressive", "speeder"], ["passive", "tailgater"]);
    let (close, far) = (["aggressive", "tailgater"], ["passive", "speeder"]);
    let least = |styles: [&str; 2], key: &str| styles.iter().map(|s| get(s, key)).fold(f64::INFINITY, f64::min);
    let most = |styles: [&str; 2], key: &str| styles.iter().map(|s| get(s, key)).fold(f64::NEG_INFINITY, f64::max);
    assert!(least(fast, "mean_speed") > most(slow, "mean_speed") + 1.0, "speeds: {summary}");
    assert!(most(close, "following_time_gap") + 0.4 < least(far, "following_time_gap"), "headways: {summary}");
    assert!(least(fast, "mean_accel_abs") > 2.0 * most(slow, "mean_accel_abs"), "accelerations: {summary}");
    for style in ["aggressive", "passive", "speeder", "tailgater"] {
        assert!(get(style, "demonstrations") >= 150.0, "{style}: {summary}");
    }
}

/// Every action each car was given, by id.
#[derive(Default)]
struct Actions(std::collections::HashMap<String, Vec<(f64, f64)>>);

impl Observer for Actions {
    fn step(&mut self, _env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        for (a, action) in step.acted_on.agents.iter().filter(|a| !a.done).zip(step.actions) {
            self.0.entry(a.id.clone()).or_default().push((action.accel, action.turn_rate));
        }
        Ok(())
    }
}

#[test]
fn learners_among_the_experts_are_driven_by_the_learner_and_the_rest_by_their_styles() {
    let _g = sumo_lock();
    let mut config = EnvConfig::new(repo().join("sumo_nets/oval/oval.sumocfg"));
    config.selection = Selection::All;
    config.driving_context = true;
    config.quiet_sumo = true;
    let (mut env, first) = Environment::open(config).unwrap();
    let learners = ["aggressive.0".to_string(), "passive.3".to_string()];
    let mut traffic = StyledTraffic::new(Box::new(ConstantVelocity), learners.clone(), MobilParams::default());
    traffic.reset(1);
    let mut actions = Actions::default();
    let limits = Limits { steps: Some(100), without_agents: false, stop: None };
    episode::drive(&mut env, Background::Sumo, &mut traffic, first, &limits, &mut [&mut actions]).unwrap();
    for id in &learners {
        let given = &actions.0[id];
        // driven straight on, it may leave the curved track before the 100 steps end
        assert!(given.len() >= 20 && given.iter().all(|&(a, t)| a == 0.0 && t == 0.0), "{id}: the learner (constant velocity) drives it: {given:?}");
    }
    let experts_moved = actions.0.iter().filter(|(id, _)| !learners.contains(id)).filter(|(_, given)| given.iter().any(|&(a, _)| a.abs() > 0.05)).count();
    assert!(experts_moved > 50, "{experts_moved} experts accelerated or braked by their styles");
}
