//! Policies, policy files and behavioural cloning (real libtorch).
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{scratch_dir, sumo_lock, synthetic_config};
use rand::{Rng, SeedableRng};
use sumo_gail::demonstrations::DemoWriter;
use sumo_gail::dynamics::ActionBox;
use sumo_gail::features::{FeatureLayout, FEATURE_COUNT};
use sumo_gail::policy::{Architecture, GaussianPolicy, Normalization};
use sumo_gail::train::{bc, TrainConfig};
use tch::Tensor;

fn observations(rows: i64, seed: u64) -> Tensor {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let v: Vec<f32> = (0..rows * FEATURE_COUNT as i64).map(|_| rng.gen_range(-3.0..3.0)).collect();
    Tensor::of_slice(&v).view([rows, FEATURE_COUNT as i64])
}

fn bits(t: &Tensor) -> Vec<u32> {
    Vec::<f32>::from(&t.flatten(0, -1)).into_iter().map(f32::to_bits).collect()
}

#[test]
fn policy_files_round_trip_bit_for_bit() {
    let dir = scratch_dir("policy_round_trip");
    for (name, arch) in [("mlp.pt", Architecture::paper_mlp()), ("gru.pt", Architecture::Gru { hidden: vec![32], units: 16 })] {
        let mut norm = Normalization::identity();
        norm.mean[2] = 20.0;
        norm.std[2] = 5.0;
        let policy = GaussianPolicy::new(arch.clone(), norm, ActionBox::default(), 3);
        let path = dir.join(name);
        policy.save(&path).unwrap();
        let loaded = GaussianPolicy::load(&path).unwrap();
        assert_eq!(loaded.meta(), policy.meta());
        let obs = observations(7, 1);
        let (a, sa) = tch::no_grad(|| policy.step(&obs, None));
        let (b, sb) = tch::no_grad(|| loaded.step(&obs, None));
        assert_eq!(bits(&a), bits(&b), "{name}: same actions for the same input");
        if let (Some(sa), Some(sb)) = (sa, sb) {
            let (a2, _) = tch::no_grad(|| policy.step(&obs, Some(&sa)));
            let (b2, _) = tch::no_grad(|| loaded.step(&obs, Some(&sb)));
            assert_eq!(bits(&a2), bits(&b2), "{name}: same recurrent step");
        }
        assert_eq!(bits(policy.log_std()), bits(loaded.log_std()));
    }
}

#[test]
fn a_latent_code_policy_acts_by_its_code_and_round_trips() {
    let dir = scratch_dir("policy_latent");
    let arch = Architecture::Mlp { hidden: vec![32, 16] };
    let policy = GaussianPolicy::with_latent_codes(arch.clone(), Normalization::identity(), ActionBox::default(), 4, 5).unwrap();
    assert_eq!(policy.latent_codes(), 4);
    let obs = observations(6, 2);
    let codes = |c: i64| Tensor::of_slice(&[c; 6]);
    // the code reaches the action (the head starts near zero: compare before it)
    let means: Vec<Vec<u32>> = (0..4).map(|c| bits(&tch::no_grad(|| policy.mean_with_codes(&obs, &codes(c))))).collect();
    assert!(means.windows(2).all(|w| w[0] != w[1]), "every code its own actions");
    let path = dir.join("latent.pt");
    policy.save(&path).unwrap();
    let loaded = GaussianPolicy::load(&path).unwrap();
    assert_eq!(loaded.meta(), policy.meta());
    assert_eq!(bits(&tch::no_grad(|| loaded.mean_with_codes(&obs, &codes(3)))), means[3]);
    // a policy without codes writes no `latent_codes` (older files read the same)
    let plain = GaussianPolicy::new(arch, Normalization::identity(), ActionBox::default(), 5);
    assert_eq!(plain.latent_codes(), 0);
    assert!(!serde_json::to_string(plain.meta()).unwrap().contains("latent_codes"));
    // a GRU cannot read one; `run` refuses a latent policy with its reason
    assert!(GaussianPolicy::with_latent_codes(Architecture::paper_gru(), Normalization::identity(), ActionBox::default(), 4, 5).is_err());
    let err = sumo_gail::policy::load_controller(path.to_str().unwrap(), &Default::default()).err().expect("refused");
    assert!(err.to_string().contains("latent code of 4 values"), "{err}");
    // a behavioural-cloning policy given a code with zero weights drives exactly as before, whatever the code
    let plain_means = bits(&tch::no_grad(|| plain.mean(&obs)));
    let widened = plain.reading_codes(4, 0.0, 1).unwrap();
    assert_eq!(widened.latent_codes(), 4);
    for c in 0..4 {
        assert_eq!(bits(&tch::no_grad(|| widened.mean_with_codes(&obs, &codes(c)))), plain_means, "code {c}");
    }
    assert!(widened.reading_codes(4, 0.0, 1).is_err(), "it reads one already");
    // with drawn weights each code drives a little differently, the same for the same seed
    let drawn = plain.reading_codes(4, 1.0, 7).unwrap();
    let by_code: Vec<Vec<u32>> = (0..4).map(|c| bits(&tch::no_grad(|| drawn.mean_with_codes(&obs, &codes(c))))).collect();
    assert!(by_code.windows(2).all(|w| w[0] != w[1]) && by_code.iter().all(|m| *m != plain_means));
    assert_eq!(bits(&tch::no_grad(|| plain.reading_codes(4, 1.0, 7).unwrap().mean_with_codes(&obs, &codes(2)))), by_code[2]);
}

#[test]
fn a_policy_file_for_another_feature_layout_is_refused() {
    let dir = scratch_dir("policy_layout");
    let policy = GaussianPolicy::new(Architecture::paper_mlp(), Normalization::identity(), ActionBox::default(), 1);
    let path = dir.join("p.pt");
    policy.save(&path).unwrap();
    assert_eq!(GaussianPolicy::load(&path).unwrap().feature_layout(), FeatureLayout::V2, "new policies observe the reference's layout");
    // rewrite the metadata as another build would have written it
    let with_layout = |version: u32, name: &str| {
        let mut tensors = Tensor::load_multi(&path).unwrap();
        let meta = tensors.iter_mut().find(|(n, _)| n == "__metadata__").unwrap();
        let mut json: serde_json::Value = serde_json::from_slice(&Vec::<u8>::from(&meta.1)).unwrap();
        json["feature_layout_version"] = serde_json::Value::from(version);
        meta.1 = Tensor::of_slice(&serde_json::to_vec(&json).unwrap());
        let other = dir.join(name);
        Tensor::save_multi(&tensors.iter().map(|(n, t)| (n.as_str(), t)).collect::<Vec<_>>(), &other).unwrap();
        other
    };
    let err = GaussianPolicy::load(&with_layout(0, "old.pt")).err().unwrap().to_string();
    assert!(err.contains("old.pt") && err.contains("feature layout 0"), "{err}");
    // layout 1 (the shipped policy's) still loads, and its controller asks the environment for layout 1
    let v1 = with_layout(1, "v1.pt");
    let loaded = GaussianPolicy::load(&v1).unwrap();
    assert_eq!(loaded.feature_layout(), FeatureLayout::V1);
    let controller = sumo_gail::policy::PolicyController::new(loaded, false, "v1".into());
    assert_eq!(sumo_gail::control::Controller::feature_layout(&controller), FeatureLayout::V1);
    // but training, which observes layout 2, does not continue it
    let config_path = dir.join("bc.toml");
    std::fs::write(&config_path, "method = \"bc\"\n[data]\ndemonstrations = \"demos\"\n").unwrap();
    let config = TrainConfig::load(&config_path).unwrap();
    let err = sumo_gail::train::resumable(&config, &v1).err().unwrap().to_string();
    assert!(err.contains("feature layout 1") && err.contains("new policy"), "{err}");
    // and something that is not a policy file at all
    std::fs::write(dir.join("junk.pt"), b"not a policy").unwrap();
    let err = GaussianPolicy::load(&dir.join("junk.pt")).err().unwrap().to_string();
    assert!(err.contains("junk.pt") && err.contains("not a sumo-gail policy file"), "{err}");
}

/// A dataset where the expert's action depends on the observation: accel on
/// feature 2 (speed), turn rate on feature 0 (lane offset), plus noise.
fn synthetic_demos(out: &Path, vehicles: usize, steps: usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut w = DemoWriter::create(out, Path::new("synthetic")).unwrap();
    for v in 0..vehicles {
        let mut features = [0f32; FEATURE_COUNT];
        for t in 0..steps {
            for f in features.iter_mut() {
                *f = 0.8 * *f + rng.gen_range(-1.0..1.0);
            }
            features[2] = 10.0 + 5.0 * features[2];
            let accel = (-0.3 * (features[2] - 10.0)).clamp(-3.5, 3.5) + rng.gen_range(-0.2..0.2);
            let turn = (-0.1 * features[0]).clamp(-0.14, 0.14) + rng.gen_range(-0.005..0.005);
            w.push(&format!("car{v}"), t as f32 * 0.1, features, [accel, turn]).unwrap();
            features[2] = (features[2] - 10.0) / 5.0;
        }
    }
    w.finish().unwrap();
}

/// `sumo-gail run` of a policy on the synthetic net for `steps` steps; the run's metrics.
fn drive(policy: &Path, steps: usize, metrics: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
        .args(["run", synthetic_config().to_str().unwrap(), "--policy", policy.to_str().unwrap(), "--steps", &steps.to_string(), "--quiet", "--sumo-arg=--no-warnings", "--sumo-arg=true"])
        .arg("--metrics-out")
        .arg(metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(metrics).unwrap()).unwrap()
}

fn config(dir: &Path, architecture: &str, extra: &str) -> TrainConfig {
    let path = dir.join(format!("{architecture}.toml"));
    std::fs::write(
        &path,
        format!(
            "method = \"bc\"\nseed = 5\n[data]\ndemonstrations = \"demos\"\nholdout = 0.2\n[policy]\narchitecture = \"{architecture}\"\n{extra}\n[bc]\nepochs = 6\nbatch = 64\nsequence = 10\nlearning_rate = 0.003\n"
        ),
    )
    .unwrap();
    TrainConfig::load(&path).unwrap()
}

#[test]
fn behavioural_cloning_lowers_the_held_out_nll_for_both_architectures() {
    let dir = scratch_dir("bc");
    synthetic_demos(&dir.join("demos"), 60, 60);
    for (arch, extra) in [("mlp", "hidden = [64, 32]"), ("gru", "hidden = [32]\ngru_units = 16")] {
        let cfg = config(&dir, arch, extra);
        let mut seen = 0;
        let (policy, log) = bc::train(&cfg, None, || false, |_| seen += 1).unwrap();
        assert_eq!(seen, 7, "{arch}: the untrained policy, then 6 epochs");
        let (first, last) = (log[0].holdout_nll, log.last().unwrap().holdout_nll);
        assert!(last < first - 0.3, "{arch}: held-out NLL {first} -> {last}");
        assert_eq!(policy.meta().training.method, "bc");
        assert_eq!(policy.meta().training.iterations, 6);
        assert!(policy.is_recurrent() == (arch == "gru"));
    }
}

#[test]
fn train_writes_a_policy_that_drives_in_run() {
    let _g = sumo_lock();
    let dir = scratch_dir("train_cli");
    synthetic_demos(&dir.join("demos"), 30, 40);
    config(&dir, "mlp", "hidden = [32]");
    let bin = env!("CARGO_BIN_EXE_sumo-gail");
    let out = Command::new(bin).args(["train", "--config"]).arg(dir.join("mlp.toml")).arg("--out").arg(dir.join("run")).arg("--quiet").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.join("run/train_log.csv")).unwrap();
    assert_eq!(log.lines().count(), 1 + 7, "{log}");
    let m = drive(&dir.join("run/policy.pt"), 100, &dir.join("metrics.json"));
    assert!(m["agent_steps"].as_u64().unwrap() > 100, "{m}");
    assert!(m["policy"].as_str().unwrap().ends_with("policy.pt"));
}

/// The static Gaussian baseline: `train` fits it on the same held-out split
/// as BC, writes a file that `run --policy` drives with, and its mean is the
/// expert actions' mean.
#[test]
fn train_fits_the_static_gaussian_and_run_drives_it() {
    let _g = sumo_lock();
    let dir = scratch_dir("static_gaussian");
    synthetic_demos(&dir.join("demos"), 30, 40);
    std::fs::write(dir.join("g.toml"), "method = \"static-gaussian\"\nseed = 5\n[data]\ndemonstrations = \"demos\"\nholdout = 0.2\n").unwrap();
    let out = train_command(&dir.join("g.toml"), &dir.join("run")).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(said.contains("held-out NLL"), "{said}");
    let file = dir.join("run/static_gaussian.json");
    let sumo_gail::policy::baseline::BaselineFile::StaticGaussian(g) = sumo_gail::policy::baseline::load(&file).unwrap() else { panic!("a static Gaussian") };
    // the synthetic expert's acceleration pulls the speed feature to 10: its mean is near 0
    assert!(g.mean[0].abs() < 0.5 && g.mean[1].abs() < 0.05, "{g:?}");
    assert!(g.samples > 0 && g.samples < 30 * 40, "the held-out vehicles are not fitted on: {}", g.samples);
    let m = drive(&file, 50, &dir.join("metrics.json"));
    assert!(m["agent_steps"].as_u64().unwrap() > 50, "{m}");
    // mixture regression: fitted on the same split, its features chosen by BIC
    std::fs::write(dir.join("m.toml"), "method = \"mixture-regression\"\nseed = 5\n[data]\ndemonstrations = \"demos\"\nholdout = 0.2\n[mixture]\ncomponents = 2\nmax_features = 2\nsamples = 800\niterations = 15\n").unwrap();
    let out = train_command(&dir.join("m.toml"), &dir.join("mix")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let file = dir.join("mix/mixture_regression.json");
    let sumo_gail::policy::baseline::BaselineFile::MixtureRegression(m) = sumo_gail::policy::baseline::load(&file).unwrap() else { panic!("a mixture") };
    // the synthetic expert's actions depend on features 2 (speed) and 0 (lane offset)
    assert!(m.features.contains(&2), "{:?}", m.features);
    drive(&file, 50, &dir.join("metrics_mix.json"));
    // without held-out vehicles there is no held-out NLL: refused by name
    std::fs::write(dir.join("bad.toml"), "method = \"static-gaussian\"\n[data]\ndemonstrations = \"demos\"\nholdout = 0.01\n").unwrap();
    let out = train_command(&dir.join("bad.toml"), &dir.join("bad")).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("data.holdout"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn the_torchscript_fixture_loads_and_drives() {
    let _g = sumo_lock();
    let fixture = common::repo().join("tests/fixtures/torchscript_policy.pt");
    let module = sumo_gail::policy::TorchScriptController::load(&fixture).unwrap();
    // its rule, by hand: accel = clamp(0.5 (25 - v), -3, 2), turn = clamp(-0.05 offset - heading, -0.15, 0.15)
    let mut rows = vec![0f32; 2 * FEATURE_COUNT];
    rows[2] = 20.0; // speed
    rows[0] = 1.0; // lane offset
    rows[FEATURE_COUNT + 2] = 30.0;
    rows[FEATURE_COUNT + 1] = 0.2; // heading
    let actions = module.actions(&Tensor::of_slice(&rows).view([2, FEATURE_COUNT as i64])).unwrap();
    assert!((actions[0].accel - 2.0).abs() < 1e-6 && (actions[0].turn_rate + 0.05).abs() < 1e-6, "{actions:?}");
    assert!((actions[1].accel + 2.5).abs() < 1e-6 && (actions[1].turn_rate + 0.15).abs() < 1e-6, "{actions:?}");
    // a sumo-gail policy file is not TorchScript, and the other way round: both say so
    assert!(GaussianPolicy::load(&fixture).err().unwrap().to_string().contains("not a sumo-gail policy file"));

    let dir = scratch_dir("torchscript_run");
    let m = drive(&fixture, 300, &dir.join("metrics.json"));
    assert!(m["agent_steps"].as_u64().unwrap() > 500, "{m}");
    assert_eq!(m["off_road"].as_u64(), Some(0), "{m}");
    assert!(m["mean_speed"].as_f64().unwrap() > 20.0, "{m}");
}


/// A tiny RAIL run on the synthetic net: a few iterations of a few hundred agent-steps.
fn tiny_gail_toml(iterations: usize) -> String {
    format!(
        r#"method = "rail"
seed = 3
[data]
demonstrations = "demos"
[policy]
architecture = "mlp"
hidden = [32, 32]
[gail]
iterations = {iterations}
batch = 300
discount = 0.95
gae_lambda = 0.97
horizon = 40
agents = 4
curriculum_step = 2
curriculum_every = 2
max_agents = 6
reward_clip = 10.0
checkpoint_every = 2
[gail.scenes]
kind = "sumo"
sumo_config = "{net}"
warmup = 20.0
[gail.critic]
hidden = [32, 32]
gradient_penalty = 2.0
dropout = 0.2
learning_rate = 0.0004
epochs = 3
batch = 64
replay_iterations = 3
[gail.rail]
enabled = true
penalty = 2.0
smooth = true
"#,
        net = synthetic_config().display()
    )
}

/// A scratch folder with small synthetic demonstrations and `gail.toml`.
fn gail_dir(name: &str, toml: &str) -> PathBuf {
    let dir = scratch_dir(name);
    synthetic_demos(&dir.join("demos"), 30, 40);
    std::fs::write(dir.join("gail.toml"), toml).unwrap();
    dir
}

/// `sumo-gail train --config CONFIG --out OUT --quiet`, to add to and run.
fn train_command(config: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sumo-gail"));
    c.args(["train", "--config"]).arg(config).arg("--out").arg(out).arg("--quiet");
    c
}

#[test]
fn a_tiny_ps_gail_run_on_the_synthetic_net_writes_a_policy_that_drives() {
    let _g = sumo_lock();
    let dir = gail_dir("gail_tiny", &tiny_gail_toml(3));
    let out = train_command(&dir.join("gail.toml"), &dir.join("run")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.join("run/train_log.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 1 + 3, "{log}");
    // the curriculum: 4, 4, then 6 agents
    let agents: Vec<&str> = lines[1..].iter().map(|l| l.split(',').nth(2).unwrap()).collect();
    assert_eq!(agents, vec!["4", "4", "6"], "{log}");
    for l in &lines[1..] {
        let kl: f64 = l.split(',').nth(8).unwrap().parse().unwrap();
        assert!(kl <= 0.01 + 1e-9, "TRPO keeps the KL bound: {l}");
    }
    assert!(dir.join("run/policy-00002.pt").is_file(), "checkpoint");
    let policy = GaussianPolicy::load(&dir.join("run/policy.pt")).unwrap();
    assert_eq!(policy.meta().training.method, "rail");
    assert_eq!(policy.meta().training.iterations, 3);
    drive(&dir.join("run/policy.pt"), 50, &dir.join("metrics.json"));
    // --resume from a checkpoint continues the run exactly: its trainer state
    // (critic, RMSProp, value baseline, reward scale, replay memory, curriculum)
    // lies beside it, and iteration 3 repeats the uninterrupted run's
    assert!(dir.join("run/trainer-00002.pt").is_file() && dir.join("run/trainer-00002.json").is_file() && dir.join("run/trainer.pt").is_file());
    let out = train_command(&dir.join("gail.toml"), &dir.join("resumed")).arg("--resume").arg(dir.join("run/policy-00002.pt")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let resumed = std::fs::read_to_string(dir.join("resumed/train_log.csv")).unwrap();
    let untimed = |l: &str| l.split(',').enumerate().filter(|(i, _)| !(3..=5).contains(i)).map(|(_, v)| v.to_string()).collect::<Vec<_>>().join(",");
    assert_eq!(untimed(resumed.lines().nth(1).unwrap()), untimed(lines[3]), "resumed:\n{resumed}\nuninterrupted:\n{log}");
    assert_eq!(GaussianPolicy::load(&dir.join("resumed/policy.pt")).unwrap().meta().training.iterations, 5);
    // a trainer state that does not fit the config's critic is refused, naming the tensor
    let out = train_command(&dir.join("gail.toml"), &dir.join("misfit")).arg("--resume").arg(dir.join("run/policy-00002.pt")).args(["--set", "gail.critic.hidden=[16]"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("trainer-00002.pt") && text.contains("critic."), "{text}");
}

#[test]
fn the_shipped_configs_parse() {
    for name in ["bc", "bc_gru", "gail", "psgail", "psgail_finetune", "rail", "rail_finetune", "static_gaussian", "mixture_regression"] {
        let path = common::repo().join(format!("configs/{name}.toml"));
        let c = TrainConfig::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        if name.starts_with("bc") {
            assert_eq!(c.method, sumo_gail::train::Method::Bc);
        } else if name == "static_gaussian" {
            assert_eq!(c.method, sumo_gail::train::Method::StaticGaussian);
        } else if name == "mixture_regression" {
            assert_eq!((c.method, c.mixture.components), (sumo_gail::train::Method::MixtureRegression, 4));
        } else {
            let g = c.gail.as_ref().unwrap();
            assert_eq!(g.critic.hidden, vec![128, 128, 64], "{name}");
            assert_eq!(c.gail.as_ref().unwrap().rail.enabled, name.starts_with("rail"));
        }
    }
    for name in ["psgail_finetune", "rail_finetune"] {
        let ft = TrainConfig::load(&common::repo().join(format!("configs/{name}.toml"))).unwrap();
        let g = ft.gail.unwrap();
        assert_eq!((g.iterations, g.batch, g.discount, g.agents), (200, 40000, 0.99, 100), "{name}");
    }
    // the shipped policy's own configs
    for name in ["bc", "rail_phase1", "rail_phase2"] {
        let path = common::repo().join(format!("docs/shipped_policy/{name}.toml"));
        TrainConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn a_recurrent_policy_trains_adversarially_over_whole_sequences() {
    let _g = sumo_lock();
    // and the largest seed there is: episode seeds are derived, never overflow
    let toml = tiny_gail_toml(2)
        .replace("architecture = \"mlp\"\nhidden = [32, 32]", "architecture = \"gru\"\nhidden = []\ngru_units = 8")
        .replace("seed = 3", "seed = \"18446744073709551615\"");
    assert!(toml.contains("gru_units = 8") && toml.contains("seed = \"18446744073709551615\""));
    let dir = gail_dir("gail_gru", &toml);
    // the conjugate gradient's Fisher-vector products on a third of the sequences; the bound holds on all
    let out = train_command(&dir.join("gail.toml"), &dir.join("run")).args(["--set", "gail.trpo.fvp_subsample=0.3"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.join("run/train_log.csv")).unwrap();
    for l in log.lines().skip(1) {
        let kl: f64 = l.split(',').nth(8).unwrap().parse().unwrap();
        assert!(kl > 0.0 && kl <= 0.01 + 1e-9, "a TRPO step within the bound: {l}");
    }
    let policy = GaussianPolicy::load(&dir.join("run/policy.pt")).unwrap();
    assert!(policy.is_recurrent());
    let m = drive(&dir.join("run/policy.pt"), 50, &dir.join("metrics.json"));
    assert!(m["agent_steps"].as_u64().unwrap() > 0, "{m}");
}

#[test]
fn rollout_workers_are_reproducible_and_a_dead_worker_is_replaced() {
    let _g = sumo_lock();
    let dir = gail_dir("gail_workers", &tiny_gail_toml(2));
    let train = |out: &str, abort: Option<&Path>| {
        let mut c = train_command(&dir.join("gail.toml"), &dir.join(out));
        c.args(["--workers", "2"]);
        if out == "sequential" {
            c.args(["--set", "gail.overlap_critic=false"]);
        }
        if let Some(marker) = abort {
            c.env(sumo_gail::train::rollout::ABORT_ONCE_VARIABLE, marker);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let log = std::fs::read_to_string(dir.join(out).join("train_log.csv")).unwrap();
        // without the timing columns
        let rows: Vec<String> = log.lines().map(|l| l.split(',').enumerate().filter(|(i, _)| !(3..=5).contains(i)).map(|(_, v)| v).collect::<Vec<_>>().join(",")).collect();
        (rows, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (a, _) = train("a", None);
    let (b, _) = train("b", None);
    assert_eq!(a, b, "same seed, same worker count, same run");
    // each critic trained beside the policy step and the next rollouts, or before them: the same numbers
    let (sequential, _) = train("sequential", None);
    assert_eq!(a, sequential, "overlapped and sequential critic training");
    let marker = dir.join("aborted.marker");
    let (c, stderr) = train("c", Some(&marker));
    assert!(marker.exists(), "a worker aborted");
    assert!(stderr.contains("rollout worker") && stderr.contains("died"), "{stderr}");
    assert_eq!(a, c, "the replaced worker reran the same episodes");
}

/// A policy whose mean is NaN for every observation (its output bias is NaN).
fn nan_policy(path: &Path) {
    let policy = GaussianPolicy::new(Architecture::Mlp { hidden: vec![8] }, Normalization::identity(), ActionBox::default(), 1);
    tch::no_grad(|| {
        for (name, mut t) in policy.var_store().variables() {
            if name == "mean.bias" {
                let _ = t.fill_(f64::NAN);
            }
        }
    });
    policy.save(path).unwrap();
}

#[test]
fn a_policy_that_outputs_nan_is_an_error_naming_it_or_a_counted_hand_back() {
    let _g = sumo_lock();
    let dir = scratch_dir("nan_policy");
    let policy = dir.join("nan.pt");
    nan_policy(&policy);
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
            .args(["run", synthetic_config().to_str().unwrap(), "--policy", policy.to_str().unwrap(), "--steps", "50", "--quiet"])
            .args(extra)
            .arg("--metrics-out")
            .arg(dir.join("m.json"))
            .output()
            .unwrap()
    };
    let out = run(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a NaN action must not pass silently");
    assert!(err.contains("nan.pt") && err.contains("non-finite action") && err.contains("vehicle '") && err.contains(": step "), "{err}");
    let out = run(&["--on-non-finite-action", "hand-back"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("non-finite actions"), "{stdout}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    assert!(m["non_finite_actions"].as_u64().unwrap() > 0, "{m}");
    assert_eq!(m["non_finite_actions"], m["controlled_vehicles"], "every controlled vehicle was handed back: {m}");
}

#[test]
fn a_policy_file_changed_after_saving_is_refused_and_libtorch_frames_are_hidden() {
    let _g = sumo_lock();
    let dir = scratch_dir("policy_checksum");
    let path = dir.join("p.pt");
    GaussianPolicy::new(Architecture::Mlp { hidden: vec![8] }, Normalization::identity(), ActionBox::default(), 1).save(&path).unwrap();
    // one weight changed inside the archive, the metadata (and its checksum) kept
    let mut tensors = Tensor::load_multi(&path).unwrap();
    let w = tensors.iter_mut().find(|(n, _)| n == "mean.bias").unwrap();
    w.1 = &w.1 + 0.5;
    let changed = dir.join("changed.pt");
    Tensor::save_multi(&tensors.iter().map(|(n, t)| (n.as_str(), t)).collect::<Vec<_>>(), &changed).unwrap();
    let err = GaussianPolicy::load(&changed).err().unwrap().to_string();
    assert!(err.contains("changed.pt") && err.contains("checksum"), "{err}");
    // a truncated file: one clear line, libtorch's stack only with --verbose
    let bytes = std::fs::read(&path).unwrap();
    let truncated = dir.join("truncated.pt");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let run = |verbose: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_sumo-gail"));
        c.args(["run", synthetic_config().to_str().unwrap(), "--steps", "5", "--quiet", "--policy", truncated.to_str().unwrap()]);
        if verbose {
            c.arg("--verbose");
        }
        String::from_utf8_lossy(&c.output().unwrap().stderr).into_owned()
    };
    let short = run(false);
    assert!(short.contains("truncated.pt") && !short.contains("frame #"), "{short}");
    assert!(short.lines().count() <= 8, "{short}");
    assert!(run(true).contains("frame #"), "--verbose shows libtorch's frames");
}

#[test]
fn train_refuses_a_used_out_folder_too_many_workers_and_a_resume_of_another_architecture() {
    let _g = sumo_lock();
    let dir = scratch_dir("train_refusals");
    synthetic_demos(&dir.join("demos"), 30, 40);
    config(&dir, "mlp", "hidden = [16]");
    let cfg = dir.join("mlp.toml");
    let train = |extra: &[&str]| {
        let o = train_command(&cfg, &dir.join("run")).args(extra).output().unwrap();
        (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    assert!(train(&[]).0);
    let (ok, err) = train(&[]);
    assert!(!ok && err.contains("holds an earlier run") && err.contains("--overwrite"), "{err}");
    let (ok, err) = train(&["--overwrite"]);
    assert!(ok, "{err}");
    let (ok, err) = train(&["--workers", "64", "--overwrite"]);
    assert!(!ok && err.contains("--workers 64"), "{err}");
    // the run's MLP resumed by a config that asks for a GRU
    config(&dir, "gru", "hidden = []\ngru_units = 8");
    let o = train_command(&dir.join("gru.toml"), &dir.join("resumed")).arg("--resume").arg(dir.join("run/policy.pt")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--resume") && err.contains("an MLP (16 units)") && err.contains("a GRU of 8 units"), "{err}");
    // impossible values are named by their key
    std::fs::write(dir.join("bad.toml"), std::fs::read_to_string(&cfg).unwrap().replace("hidden = [16]", "hidden = [0]").replace("batch = 64", "batch = 0")).unwrap();
    let o = train_command(&dir.join("bad.toml"), &dir.join("bad")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("policy.hidden = [0]") && err.contains("bc.batch = 0"), "{err}");
}

#[test]
fn sigterm_stops_training_after_an_iteration_and_writes_its_policy() {
    let _g = sumo_lock();
    let dir = gail_dir("gail_sigterm", &tiny_gail_toml(500));
    let child = train_command(&dir.join("gail.toml"), &dir.join("run")).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let log = dir.join("run/train_log.csv");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(300);
    while std::fs::read_to_string(&log).map_or(0, |l| l.lines().count()) < 3 && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    // SAFETY: a signal to our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(143), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&log).unwrap();
    let last: usize = text.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(last < 500, "stopped early: {text}");
    let policy = GaussianPolicy::load(&dir.join("run/policy.pt")).unwrap();
    assert_eq!(policy.meta().training.iterations, last, "policy.pt is the last finished iteration's");
}

/// Rollouts on the synthetic net, long enough that cars reach its end: a car
/// that leaves is a truncation (bootstrapped from the last observation it acted
/// on), never a terminal state, and no penalty input comes from the all-zero
/// observation of a car that is gone.
#[test]
fn a_car_that_leaves_the_network_is_a_truncation_not_a_terminal() {
    let _g = sumo_lock();
    let dir = gail_dir("gail_truncation", &tiny_gail_toml(1).replace("horizon = 40", "horizon = 600"));
    let config = TrainConfig::load(&dir.join("gail.toml")).unwrap();
    let (scenes, mut env) = sumo_gail::train::rollout::open_scenes(&config).unwrap();
    let policy = GaussianPolicy::new(Architecture::Mlp { hidden: vec![8] }, Normalization::identity(), ActionBox::default(), 1);
    let episode = sumo_gail::train::rollout::episode(&mut env, &scenes, sumo_gail::train::rollout::Learner { policy: &policy, posterior: None }, sumo_gail::train::rollout::Job { seed: 4, agents: 6, mean_action: false, held_out: false }, 600).unwrap();
    let left: Vec<_> = episode.trajectories.iter().filter(|t| t.left).collect();
    assert!(!left.is_empty(), "some cars reach the network's end in 60 s");
    for t in &episode.trajectories {
        let tail = t.tail.as_ref().expect("every trajectory is cut short, none ends in a terminal state");
        let last = t.steps.last().unwrap();
        assert!(!last.events.left_network, "no transition carries the placeholder's event");
        if t.left {
            assert_eq!(tail, &last.obs, "a car that left bootstraps from the observation it last acted on");
            assert!(tail.iter().any(|&f| f != 0.0), "a real observation, not the placeholder");
            assert_eq!((last.accel, last.road_edge), (0.0, 1.0), "no penalty inputs from the placeholder");
        }
    }
}
