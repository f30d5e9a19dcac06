//! The driving-styles experiment's expert data (issue 16): `sumo-gail styles
//! demos` on the oval track.

mod common;

use std::process::Command;

use common::{repo, scratch_dir, sumo_lock};
use sumo_gail::control::{ConstantVelocity, Controller, MobilParams, StyledTraffic};
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::episode::{self, Background, EpisodeError, Limits, Observer, Step};
use sumo_gail::math;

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
    let mut traffic = StyledTraffic::new(ConstantVelocity, learners.clone(), MobilParams::default());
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

/// A tiny Burn-InfoGAIL config for `demos` (a styles-train dataset).
fn tiny_burn_info_gail(demos: &std::path::Path) -> String {
    format!(
        r#"method = "burn-info-gail"
seed = 3
[data]
demonstrations = "{demos}"
[policy]
architecture = "mlp"
hidden = [16, 16]
[gail]
iterations = 2
batch = 200
discount = 0.95
gae_lambda = 0.97
horizon = 20
agents = 5
curriculum_step = 0
curriculum_every = 10
max_agents = 5
reward_clip = 10.0
checkpoint_every = 0
[gail.scenes]
kind = "oval"
sumo_config = "{oval}"
warmup = 100
burn_in = 10
[gail.latent]
codes = 4
mi_weight = 1.0
posterior_hidden = [16]
posterior_epochs = 1
posterior_batch = 64
prior_share = 0.5
[gail.critic]
hidden = [16]
epochs = 1
batch = 64
[gail.evaluation]
every = 0
"#,
        demos = demos.display(),
        oval = repo().join("sumo_nets/oval/oval.sumocfg").display()
    )
}

#[test]
fn burn_info_gail_runs_a_few_tiny_iterations_end_to_end_and_its_policy_takes_cars_over() {
    let _g = sumo_lock();
    let out = scratch_dir("styles_burn_info_gail");
    let sumo_gail = |args: &[&str]| {
        let run = Command::new(env!("CARGO_BIN_EXE_sumo-gail")).current_dir(repo()).args(args).output().unwrap();
        assert!(run.status.success(), "{args:?}\n{}\n{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
        String::from_utf8_lossy(&run.stdout).into_owned()
    };
    let path = |p: &str| out.join(p).display().to_string();
    sumo_gail(&["styles", "demos", "--out", &path("demos"), "--train", "60", "--validation", "30", "--length", "10", "--warmup", "200"]);
    let config = out.join("burn_info_gail.toml");
    std::fs::write(&config, tiny_burn_info_gail(&out.join("demos/styles-train"))).unwrap();
    sumo_gail(&["train", "--config", &config.display().to_string(), "--out", &path("run"), "--quiet"]);

    // two iterations logged, with the mutual-information bound of the cars coded from the prior
    let log = std::fs::read_to_string(out.join("run/train_log.csv")).unwrap();
    let rows: Vec<&str> = log.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{log}");
    for row in &rows {
        let mi: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
        assert!(mi.is_finite() && mi <= math::ln(4f64) + 1e-9, "{row}");
    }
    // a loadable policy that reads a code of 4 values, and its posterior beside it
    let policy = sumo_gail::policy::GaussianPolicy::load(&out.join("run/policy.pt")).unwrap();
    assert_eq!((policy.latent_codes(), policy.meta().training.method.as_str()), (4, "burn-info-gail"));
    let model = sumo_gail::evaluation::styles::StyleModel::load(&out.join("run/policy.pt")).unwrap();
    assert_eq!(model.kind(), "Burn-InfoGAIL");
    let burn_in = vec![([0.5f32; sumo_gail::features::FEATURE_COUNT], sumo_gail::dynamics::Action { accel: 0.3, turn_rate: 0.0 }); 10];
    let log_q = model.code_of(&burn_in).unwrap();
    assert!((log_q.iter().map(|l| math::exp(*l)).sum::<f64>() - 1.0).abs() < 1e-4, "a distribution over the codes: {log_q:?}");

    // it takes validation cars over where their demonstrations end, among the experts
    let gail = sumo_gail::policy::GaussianPolicy::new(sumo_gail::policy::Architecture::Mlp { hidden: vec![8] }, policy.meta().normalization.clone(), Default::default(), 1);
    gail.save(&out.join("gail.pt")).unwrap();
    let summary = sumo_gail(&["eval", "--styles", &path("demos"), "--models", &format!("burn={},gail={}", path("run/policy.pt"), path("gail.pt")), "--takeovers", "4", "--takeovers-at-once", "2", "--horizon", "2", "--out", &path("eval"), "--quiet"]);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("eval/styles-eval.json")).unwrap()).unwrap();
    let models = report["models"].as_array().unwrap();
    assert_eq!(models.len(), 2, "{summary}");
    for m in models {
        assert_eq!(m["report"]["rollouts"].as_u64(), Some(4), "{m}");
        let rows = m["report"]["horizons"].as_array().unwrap();
        assert_eq!(rows.len(), 20);
        // right after the takeover a car is where its expert was, within a step's drift
        let first = rows[0]["position_rmse"]["value"].as_f64().unwrap();
        assert!(first.is_finite() && first < 1.0, "{}: {first}", m["label"]);
    }
    let accuracy = models[0]["style_recovery"]["accuracy"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&accuracy));
    assert!(models[1]["style_recovery"].is_null(), "GAIL has no code to recover a style from");
    assert!(out.join("eval/rmse_speed_position.svg").is_file() && out.join("eval/rmse_speed_position.png").is_file());
    assert!(summary.contains("burn (Burn-InfoGAIL)"), "{summary}");
}
