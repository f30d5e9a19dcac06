//! `sumo-gail eval` and the evaluation library on generated data, with
//! answers known in advance: the log replayed against itself, the
//! constant-velocity model against a direct computation from the store.

mod common;

use std::path::{Path, PathBuf};

use common::{repo, scratch};
use std::process::{Command, Output};

use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::evaluation::{self, EvalConfig, ModelReport};
use sumo_gail::math;
use sumo_gail::scenario::{Background, ExpertLog, ScenarioConfig, SumoCarries};


fn ok(out: Output) -> String {
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    text
}

/// A store of 90 s of generated traffic (seed 9).
fn store(name: &str) -> PathBuf {
    store_of_seed(name, 9)
}

/// A store of 90 s of generated traffic from generator seed `seed`.
fn store_of_seed(name: &str, seed: u64) -> PathBuf {
    let (gen, conv) = (scratch(&format!("{name}_gen")), scratch(&format!("{name}_conv")));
    let tool = |args: &[&str]| ok(Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).current_dir(repo()).args(args).output().unwrap());
    tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "90", "--warmup", "60", "--seed", &seed.to_string()]);
    tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", conv.to_str().unwrap()]);
    conv.join("expert-0750am-0805am.csv")
}

fn environment_config() -> EnvConfig {
    let mut c = EnvConfig::new(repo().join("sumo_nets/us101/us101.sumocfg"));
    c.selection = Selection::Ids(Vec::new());
    c.quiet_sumo = true;
    c
}

fn environment() -> Environment {
    Environment::open(environment_config()).unwrap().0
}

fn report(env: &mut Environment, log: &ExpertLog, config: &EvalConfig, model: &str) -> (ModelReport, Vec<sumo_gail::scenario::Window>) {
    let windows = evaluation::scenes(log, config);
    let mut controller = (model != evaluation::LOG_MODEL && model != evaluation::SUMO_MODEL).then(|| sumo_gail::policy::load_controller(model, &Default::default()).unwrap());
    let kind = match controller.as_deref_mut() {
        Some(c) => evaluation::Model::Controller(c),
        None if model == evaluation::SUMO_MODEL => evaluation::Model::Sumo,
        None => evaluation::Model::Log,
    };
    (evaluation::evaluate(env, log, &windows, config, model, kind, &mut || {}).unwrap(), windows)
}

#[test]
fn the_log_scores_zero_and_constant_velocity_scores_what_the_store_says() {
    let path = store("eval_known");
    let log = ExpertLog::load(&path).unwrap();
    let config = EvalConfig { scenario: ScenarioConfig { prime: 5.0, horizon: 10.0, agents: 2, background: Background::Replay, sumo_carries: SumoCarries::All }, scenes: 6, rollouts: 2, seed: 3, bootstrap: 200 };
    let mut env = environment();

    // the expert actions drive each car along its own log: centimetres at most
    let (replayed, windows) = report(&mut env, &log, &config, evaluation::LOG_MODEL);
    assert_eq!((replayed.scenes, replayed.rollouts, replayed.horizons.len()), (windows.len(), 2 * windows.len(), 100));
    assert!(windows.len() >= 4, "{} scenes", windows.len());
    for h in &replayed.horizons {
        assert!(h.position_rmse.value < 0.1 && h.speed_rmse.value < 0.05, "{h:?}");
    }
    assert_eq!(replayed.emergent.collision_rate, 0.0, "the log does not collide with itself: {:?}", replayed.emergent);

    // constant velocity: a straight line at the takeover's speed, against the
    // log (without the physical limit's braking beyond the action box, which
    // takes a car closing on its leader off that schedule)
    env.close().unwrap();
    let mut env = Environment::open(EnvConfig { emergency_braking: false, ..environment_config() }).unwrap().0;
    let (cv, _) = report(&mut env, &log, &config, "constant-velocity");
    for (k, h) in cv.horizons.iter().enumerate() {
        let t = (k + 1) as f64 * 0.1;
        let scene_mse: Vec<f64> = windows
            .iter()
            .filter_map(|w| {
                let start = w.start + 49;
                let squares: Vec<f64> = w
                    .controlled
                    .iter()
                    .filter_map(|id| {
                        let (a, b) = (log.row(start, id)?, log.row(start + 1 + k, id)?);
                        let (x, y) = (a.x + a.speed * t * math::cos(a.heading), a.y + a.speed * t * math::sin(a.heading));
                        Some((x - b.x).powi(2) + (y - b.y).powi(2))
                    })
                    .collect();
                (!squares.is_empty()).then(|| squares.iter().sum::<f64>() / squares.len() as f64)
            })
            .collect();
        let direct = (scene_mse.iter().sum::<f64>() / scene_mse.len() as f64).sqrt();
        assert!((h.position_rmse.value - direct).abs() < 1e-3 + 1e-3 * direct, "at {t:.1} s: eval {} against {direct}", h.position_rmse.value);
        assert!(h.position_rmse.low <= h.position_rmse.value && h.position_rmse.value <= h.position_rmse.high, "{h:?}");
    }
    // every model starts on the log
    assert!(cv.horizons[0].position_rmse.value < 0.05, "{:?}", cv.horizons[0]);
    assert!(cv.horizons[99].position_rmse.value > 10.0 * replayed.horizons[99].position_rmse.value);
}

/// The routes SUMO gets for logged cars are their logged edges: nearly all
/// drivable whole on the US-101 network (a few break where a car was seen on
/// a wrong edge near a diverge; those are cut at the break).
#[test]
fn logged_routes_are_drivable_on_the_network() {
    let log = ExpertLog::load(&store("routes")).unwrap();
    let env = environment();
    let (mut whole, mut all) = (0, 0);
    for id in log.vehicles() {
        let route = log.route(id);
        if route.is_empty() {
            continue;
        }
        all += 1;
        let k = env.road().drivable_prefix(route);
        assert!(k >= 1, "{id}: {route:?}");
        whole += (k == route.len()) as usize;
    }
    assert!(all > 100 && whole as f64 >= 0.97 * all as f64, "{whole} of {all} routes drivable whole");
}

#[test]
fn eval_writes_its_tables_the_same_for_the_same_seed_and_names_bad_models() {
    let path = store("eval_cli");
    let sumo_gail = Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).with_file_name("sumo-gail");
    assert!(sumo_gail.is_file(), "the workspace builds sumo-gail beside ngsim_to_sumo: {}", sumo_gail.display());
    let run_in = |out: &Path, models: &str, agents: &str, workers: &str| {
        Command::new(&sumo_gail)
            .current_dir(repo())
            .args(["eval", "--models", models, "--store", path.to_str().unwrap(), "--scenes", "3", "--rollouts", "2", "--horizon", "5", "--agents", agents, "--quiet", "--seed", "8"])
            .args(["--workers", workers, "--out", out.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let run_with = |out: &Path, models: &str, agents: &str| run_in(out, models, agents, "1");
    let run = |out: &Path, models: &str| run_with(out, models, "2");
    let (a, b) = (scratch("eval_cli_a"), scratch("eval_cli_b"));
    let said = ok(run(&a, "log,constant-velocity,idm-mobil"));
    for model in ["log", "constant-velocity", "idm-mobil"] {
        assert!(said.lines().any(|l| l.trim_start().starts_with(model)), "{said}");
    }
    // the terminal's columns are the horizons evaluated (5 s here, no 20 s)
    assert!(said.contains("position RMSE 5.0 s [m]") && !said.contains("RMSE 20"), "{said}");
    // a held --out is refused naming its holder, and an output that is an input is refused
    let held = scratch("eval_cli_held");
    let lock = sumo_gail::output::lock_folder(&held, ".sumo-gail.lock").unwrap();
    let refused = run(&held, "constant-velocity");
    let text = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && text.contains(&format!("pid {}", std::process::id())), "{text}");
    drop(lock);
    let own = held.join("eval.csv");
    std::fs::copy(&path, &own).unwrap();
    let clash = Command::new(&sumo_gail).current_dir(repo()).args(["eval", "--models", "constant-velocity", "--store"]).arg(&own).args(["--scenes", "1", "--quiet", "--out"]).arg(&held).output().unwrap();
    let text = String::from_utf8_lossy(&clash.stderr);
    assert!(!clash.status.success() && text.contains("is the --store"), "{text}");
    assert_eq!(std::fs::read(&own).unwrap(), std::fs::read(&path).unwrap(), "the store is untouched");
    // the same run in two worker processes: the scenes are shared, the numbers are the same
    ok(run_in(&b, "log,constant-velocity,idm-mobil", "2", "2"));
    let csv = std::fs::read_to_string(a.join("eval.csv")).unwrap();
    assert_eq!(csv, std::fs::read_to_string(b.join("eval.csv")).unwrap(), "same seed, same numbers, with or without workers");
    // 3 models x (50 horizons x 4 error rows + 10 emergent rows + 9 quantities x 3 realism rows + 4 scores) + the header
    assert_eq!(csv.lines().count(), 1 + 3 * (50 * 4 + 10 + 9 * 3 + 4), "{}", &csv[..300]);
    // the targets' rates carry their intervals over scenes: low <= value <= high
    for metric in ["collision_rate", "off_road_rate", "hard_brake_rate", "collided_share"] {
        let prefix = format!("2,constant-velocity,{metric},,");
        let row: Vec<f64> = csv.lines().find_map(|l| l.strip_prefix(&prefix)).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
        assert!(row.len() == 3 && row[1] <= row[0] && row[0] <= row[2], "{metric}: {row:?}");
    }
    let composite = |model: &str| -> f64 {
        let prefix = format!("2,{model},realism_composite,,");
        csv.lines().find_map(|l| l.strip_prefix(&prefix)).and_then(|rest| rest.split(',').next()).unwrap().parse().unwrap()
    };
    assert_eq!(composite("log"), 1.0, "the log against itself");
    assert!(composite("constant-velocity") < 1.0, "{}", composite("constant-velocity"));
    assert!(csv.contains("\n2,constant-velocity,position_rmse,5.0,"), "{}", &csv[..300]);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(a.join("eval.json")).unwrap()).unwrap();
    assert_eq!(json["runs"][0]["models"].as_array().unwrap().len(), 3);
    assert_eq!(json["runs"][0]["config"]["rollouts"], 2);
    // the figures: every model named in each
    for figure in ["rmse_position.svg", "rmse_speed.svg", "rmse_lane_offset.svg", "emergent.svg", "distributions.svg"] {
        let svg = std::fs::read_to_string(a.join(figure)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{figure}");
        for model in ["log", "constant-velocity", "idm-mobil"] {
            assert!(svg.contains(&format!(">\n{model}\n</text>")) || svg.contains(&format!(">{model}</text>")), "{figure} lacks {model}");
        }
        // its PNG twin: a PNG whose header gives the SVG's size
        let png = std::fs::read(a.join(figure).with_extension("png")).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && &png[12..16] == b"IHDR", "{figure} as PNG");
        let size = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
        assert!(svg.contains(&format!("width=\"{}\" height=\"{}\"", size(16), size(20))), "{figure}: PNG {}x{}", size(16), size(20));
        let ink = png.len();
        assert!(ink > 5_000, "{figure}: a PNG of {ink} bytes is a blank page (one is about 1.5 kB)");
    }
    // the Markdown tables: a row per model in the headline and the realism table
    let md = std::fs::read_to_string(a.join("summary.md")).unwrap();
    for model in ["log", "constant-velocity", "idm-mobil"] {
        assert_eq!(md.lines().filter(|l| l.starts_with(&format!("| {model} |"))).count(), 2, "{model} in {md}");
    }
    assert!(md.contains("| log | 0.0") && md.contains("2 controlled car(s) per scene"), "{md}");
    // several agent counts: one evaluation each, and the scaling curve; a label names the rows
    let scaling = scratch("eval_cli_scaling");
    ok(run_with(&scaling, "cv=constant-velocity", "1,3"));
    let csv = std::fs::read_to_string(scaling.join("eval.csv")).unwrap();
    assert!(csv.contains("\n1,cv,") && csv.contains("\n3,cv,") && !csv.contains("constant-velocity"), "{}", &csv[..200]);
    for file in ["scaling.svg", "agents_1/rmse_position.svg", "agents_3/distributions.svg"] {
        assert!(scaling.join(file).is_file(), "{file}");
    }
    interrupted_eval_writes_the_scenes_every_model_finished(&sumo_gail, &path);
    let bad = run(&scratch("eval_cli_bad"), "log,nonsense");
    let text = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && text.contains("'nonsense'") && text.contains("constant-velocity"), "{text}");
}

/// SIGINT to `eval --workers 2` (to the parent alone: it must stop its workers
/// itself) while it drives: exit 130, and whole tables of fewer scenes than asked.
fn interrupted_eval_writes_the_scenes_every_model_finished(sumo_gail: &Path, store: &Path) {
    let out = scratch("eval_cli_interrupted");
    let child = Command::new(sumo_gail)
        .current_dir(repo())
        .args(["eval", "--models", "constant-velocity,idm-mobil", "--store", store.to_str().unwrap(), "--scenes", "60", "--rollouts", "3", "--horizon", "5"])
        .args(["--workers", "2", "--quiet", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // the workers run once they exist; a few seconds later some scenes are done, most are not
    let children = format!("/proc/{pid}/task/{pid}/children");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&children).map_or(true, |c| c.split_whitespace().count() < 2) {
        assert!(started.elapsed().as_secs() < 120, "the eval workers never started");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    std::thread::sleep(std::time::Duration::from_secs(5));
    assert!(Command::new("kill").args(["-INT", &pid.to_string()]).status().unwrap().success());
    let done = child.wait_with_output().unwrap();
    let said = format!("{}{}", String::from_utf8_lossy(&done.stdout), String::from_utf8_lossy(&done.stderr));
    assert_eq!(done.status.code(), Some(130), "{said}");
    assert!(said.contains("SIGINT: stopped early"), "{said}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(json["interrupted"], true);
    let models = json["runs"][0]["models"].as_array().unwrap();
    let scenes: Vec<u64> = models.iter().map(|m| m["scenes"].as_u64().unwrap()).collect();
    assert!(scenes[0] > 0 && scenes[0] < 60 && scenes.iter().all(|&s| s == scenes[0]), "every model the same finished scenes: {scenes:?}");
    assert!(std::fs::read_to_string(out.join("summary.md")).unwrap().contains("(interrupted"));
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")), "no temporary file is left");
}

/// The `sumo` model leaves the window's cars to SUMO: in a reactive scene their
/// trajectories are those of the same cars as plain background of that scene.
#[test]
fn the_sumo_model_is_sumo_driving_the_cars() {
    use sumo_gail::scenario::{self, Drivers, Window};
    let path = store("eval_sumo");
    let log = ExpertLog::load(&path).unwrap();
    let config = EvalConfig { scenario: ScenarioConfig { prime: 5.0, horizon: 8.0, agents: 2, background: Background::Reactive, sumo_carries: SumoCarries::All }, scenes: 3, rollouts: 1, seed: 4, bootstrap: 100 };
    let mut env = environment();
    let (report, windows) = report(&mut env, &log, &config, evaluation::SUMO_MODEL);
    assert!(report.horizons.iter().all(|h| h.samples > 0), "the twins are measured at every horizon");
    assert!(report.horizons[79].position_rmse.value > 0.0 && report.emergent.agent_steps > 0, "{:?}", report.emergent);
    let window = &windows[0];
    let seed = config.rollout_seed(0, 0);
    // where SUMO has each car at every step: as the model's cars, and as background
    let mut after = |w: &Window, drivers: Drivers| -> Vec<Vec<Option<(f64, f64)>>> {
        scenario::start_with(&mut env, &log, w, &config.scenario, seed, drivers).unwrap();
        let mut track = Vec::new();
        for step in 0..80 {
            scenario::advance(&mut env, &log, w, &config.scenario, step, &[]).unwrap();
            let vehicles = env.scene().vehicles().to_vec();
            let mut at = Vec::new();
            for id in &window.controlled {
                let v = vehicles.iter().find(|v| env.vehicle_id(v.state.key).ok() == Some(id.as_str()));
                at.push(v.map(|v| (v.state.x, v.state.y)));
            }
            track.push(at);
        }
        track
    };
    let as_model = after(window, Drivers::Sumo);
    let as_background = after(&Window { start: window.start, controlled: Vec::new() }, Drivers::Controller);
    assert!(as_model[0].iter().all(Option::is_some), "on the road after the first step");
    assert_eq!(as_model, as_background, "SUMO drives them alike");
}

/// PS-GAIL on windows of a store: the trainer's own evaluation (mean actions,
/// fixed scenes, fixed number of cars) gives a distance to the log at the first
/// iteration and every `every`, and the same number for the same policy.
#[test]
fn the_trainer_evaluates_its_policy_on_fixed_scenes() {
    let path = store("train_eval");
    let demos = scratch("train_eval_demos").join("demos");
    ok(Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).current_dir(repo()).args(["demos", path.to_str().unwrap(), "--out", demos.to_str().unwrap()]).output().unwrap());
    let dir = scratch("train_eval_run");
    let config = dir.join("psgail.toml");
    let toml = format!(
        "method = \"ps-gail\"\nseed = 2\n[data]\ndemonstrations = \"{}\"\n[policy]\narchitecture = \"mlp\"\nhidden = [16]\n\
         [gail]\niterations = 3\nbatch = 200\ndiscount = 0.95\ngae_lambda = 0.97\nhorizon = 30\nagents = 2\ncurriculum_step = 1\ncurriculum_every = 1\nmax_agents = 4\nreward_clip = 10.0\ncheckpoint_every = 0\n\
         [gail.scenes]\nkind = \"ngsim\"\nexpert_store = \"{}\"\nnetwork = \"{}\"\nprime = 2.0\n\
         [gail.critic]\nhidden = [16]\ngradient_penalty = 2.0\ndropout = 0.0\nlearning_rate = 0.001\nepochs = 2\nbatch = 100\nreplay_iterations = 2\n\
         [gail.evaluation]\nevery = 2\nscenes = 2\nagents = 3\n",
        demos.display(),
        path.display(),
        repo().join("sumo_nets/us101/us101.sumocfg").display()
    );
    std::fs::write(&config, toml).unwrap();
    let sumo_gail = Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).with_file_name("sumo-gail");
    let train = |out: &str, extra: &[&str]| ok(Command::new(&sumo_gail).args(["train", "--config", config.to_str().unwrap(), "--out", dir.join(out).to_str().unwrap(), "--quiet"]).args(extra).output().unwrap());
    train("a", &[]);
    let log = std::fs::read_to_string(dir.join("a/train_log.csv")).unwrap();
    let column = log.lines().next().unwrap().split(',').position(|c| c == "eval_position_error").expect("the column");
    let evals: Vec<String> = log.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().to_string()).collect();
    assert_eq!(evals.len(), 3, "{log}");
    assert!(evals[0].parse::<f64>().is_ok_and(|e| e.is_finite() && e >= 0.0), "evaluated at the first iteration: {log}");
    assert!(evals[1].parse::<f64>().is_ok_and(|e| e.is_finite()) && evals[2] == "NaN", "and every second: {log}");
    // the agent curriculum changes the training cars (2, 3, 4), not the evaluation's
    let agents: Vec<&str> = log.lines().skip(1).map(|l| l.split(',').nth(2).unwrap()).collect();
    assert_eq!(agents, ["2", "3", "4"]);
    // the same seed, the same evaluation (with two rollout workers too)
    train("b", &["--workers", "2"]);
    let again = std::fs::read_to_string(dir.join("b/train_log.csv")).unwrap();
    assert_eq!(again.lines().nth(1).unwrap().split(',').nth(column), Some(evals[0].as_str()), "{again}");
    // on a held-out store (other traffic: another generator seed), other windows, another number
    let held_out = store_of_seed("train_eval_held", 10);
    train("c", &["--workers", "2", "--set", &format!("gail.evaluation.expert_store=\"{}\"", held_out.display())]);
    let held = std::fs::read_to_string(dir.join("c/train_log.csv")).unwrap();
    let first = held.lines().nth(1).unwrap().split(',').nth(column).unwrap().to_string();
    assert!(first.parse::<f64>().is_ok_and(|e| e.is_finite() && e >= 0.0) && first != evals[0], "held out: {first}, training store: {}", evals[0]);
    assert_eq!(held.lines().nth(1).unwrap().split(',').nth(1), again.lines().nth(1).unwrap().split(',').nth(1), "training itself is the same");
}

/// Priming (the log replayed before the takeover) only has to give the
/// features their history: 0.5 s of it yields the observations, and the
/// steps after, that 5 s does for the same takeover frame, in the replayed
/// background.
#[test]
fn half_a_second_of_priming_observes_what_five_seconds_do() {
    use sumo_gail::dynamics::Action;
    use sumo_gail::scenario::{self, Window};
    let log = ExpertLog::load(&store("eval_prime")).unwrap();
    let long = ScenarioConfig { prime: 5.0, horizon: 3.0, agents: 5, background: Background::Replay, sumo_carries: SumoCarries::All };
    let short = ScenarioConfig { prime: 0.5, ..long.clone() };
    let config = EvalConfig { scenario: long.clone(), scenes: 2, rollouts: 1, seed: 8, bootstrap: 10 };
    let mut env = environment();
    let mut run = |w: &Window, c: &ScenarioConfig| -> Vec<Vec<(String, Vec<f64>)>> {
        let first = scenario::start(&mut env, &log, w, c, 3).unwrap();
        let mut seen = vec![first.agents.iter().map(|a| (a.id.clone(), a.observation.features.to_vec())).collect::<Vec<_>>()];
        for step in 0..20 {
            let actions: Vec<Action> = env.agents().iter().enumerate().map(|(k, _)| Action { accel: 0.5 - 0.2 * k as f64, turn_rate: 0.01 * k as f64 }).collect();
            let Some(r) = scenario::advance(&mut env, &log, w, c, step, &actions).unwrap() else { break };
            seen.push(r.agents.iter().map(|a| (a.id.clone(), a.observation.features.to_vec())).collect());
        }
        seen
    };
    let windows = evaluation::scenes(&log, &config);
    assert_eq!(windows.len(), 2);
    for w in &windows {
        let later = Window { start: w.start + 45, controlled: w.controlled.clone() };
        let (a, b) = (run(w, &long), run(&later, &short));
        assert_eq!(a.len(), 21);
        assert!(!a[0].is_empty());
        for (step, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.len(), y.len(), "step {step}");
            for ((id, f), (id2, g)) in x.iter().zip(y) {
                assert_eq!(id, id2);
                for (k, (u, v)) in f.iter().zip(g).enumerate() {
                    assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "window {} step {step} {id} feature {k}: {u} after 5 s of priming, {v} after 0.5 s", w.start);
                }
            }
        }
    }
}

/// SUMO need not carry a replayed scene: with only the window's cars in SUMO
/// (`SumoCarries::Window`) the controlled cars observe what they do with every
/// logged car in SUMO, feature by feature, the collision flag included (a
/// collision is a box overlap, never SUMO's lane-based report); with nothing
/// in SUMO (`Nothing`), what they do with the window's cars in it.
#[test]
fn sumo_carrying_less_of_a_replayed_scene_observes_what_carrying_every_car_does() {
    use sumo_gail::dynamics::Action;
    use sumo_gail::scenario::{self, Window};
    let log = ExpertLog::load(&store("eval_carries")).unwrap();
    let all = ScenarioConfig { prime: 0.5, horizon: 4.0, agents: 10, background: Background::Replay, sumo_carries: SumoCarries::All };
    let window = ScenarioConfig { sumo_carries: SumoCarries::Window, ..all };
    let nothing = ScenarioConfig { sumo_carries: SumoCarries::Nothing, ..all };
    let config = EvalConfig { scenario: all, scenes: 3, rollouts: 1, seed: 5, bootstrap: 10 };
    let mut env = environment();
    type Seen = Vec<Vec<(String, Vec<f64>)>>;
    let mut run = |w: &Window, c: &ScenarioConfig| -> (Seen, Vec<usize>, Vec<usize>) {
        let first = scenario::start(&mut env, &log, w, c, 3).unwrap();
        let mut seen = vec![first.agents.iter().map(|a| (a.id.clone(), a.observation.features.to_vec())).collect::<Vec<_>>()];
        let (mut scene_sizes, mut in_sumo) = (Vec::new(), Vec::new());
        for step in 0..40 {
            // weaving: lane changes, and cars that meet the replayed ones
            let actions: Vec<Action> = env.agents().iter().enumerate().map(|(k, _)| Action { accel: if k % 2 == 0 { 2.0 } else { -1.0 }, turn_rate: if (step / 10 + k) % 2 == 0 { 0.05 } else { -0.05 } }).collect();
            let Some(r) = scenario::advance(&mut env, &log, w, c, step, &actions).unwrap() else { break };
            seen.push(r.agents.iter().map(|a| (a.id.clone(), a.observation.features.to_vec())).collect());
            scene_sizes.push(env.scene().len());
            in_sumo.push((0..env.scene().len()).filter(|&i| env.record(i).is_some()).count());
        }
        (seen, scene_sizes, in_sumo)
    };
    let mut compared = 0usize;
    for w in &evaluation::scenes(&log, &config) {
        let ((a, sizes_a, sumo_a), (b, sizes_b, sumo_b)) = (run(w, &all), run(w, &window));
        let (c, sizes_c, sumo_c) = run(w, &nothing);
        assert_eq!(sizes_c, sizes_b, "window {}: the same vehicles in the scene, none in SUMO", w.start);
        assert!(sumo_c.iter().all(|&n| n == 0), "window {}: {sumo_c:?}", w.start);
        let mut differ = 0;
        for (x, y) in b.iter().zip(&c) {
            assert_eq!(x.iter().map(|o| &o.0).collect::<Vec<_>>(), y.iter().map(|o| &o.0).collect::<Vec<_>>(), "window {}", w.start);
            for ((id, f), (_, g)) in x.iter().zip(y) {
                for (k, (u, v)) in f.iter().zip(g).enumerate() {
                    if (u - v).abs() > 1e-9 * u.abs().max(1.0) {
                        eprintln!("window {} {id} feature {k}: {u} with the window in SUMO, {v} with nothing", w.start);
                        differ += 1;
                    }
                }
            }
        }
        assert_eq!(differ, 0, "window {}: features differ with nothing in SUMO", w.start);
        assert_eq!(a.len(), 41, "window {}", w.start);
        assert_eq!(sizes_a, sizes_b, "window {}: the same vehicles in the scene", w.start);
        assert_eq!(sumo_a, sizes_a, "window {}: SUMO carries every car", w.start);
        assert!(sumo_b.iter().all(|&n| n <= w.controlled.len()) && sumo_b.iter().zip(&sizes_b).all(|(n, s)| n < s), "window {}: SUMO carries the window's {} cars alone: {sumo_b:?}", w.start, w.controlled.len());
        for (step, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.len(), y.len(), "step {step}");
            for ((id, f), (id2, g)) in x.iter().zip(y) {
                assert_eq!(id, id2);
                // the collision flag too: a collision is a box overlap whoever carries the cars
                for (k, (u, v)) in f.iter().zip(g).enumerate() {
                    assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "window {} step {step} {id} feature {k}: {u} with every car in SUMO, {v} with the window's alone", w.start);
                }
                compared += 1;
            }
        }
    }
    assert!(compared >= 3 * 40 * 5, "{compared} observations compared");
    // SUMO's own drivers would drive blind among cars it does not carry
    let w = &evaluation::scenes(&log, &config)[0];
    let err = scenario::start_with(&mut env, &log, w, &window, 3, scenario::Drivers::Sumo).unwrap_err().to_string();
    assert!(err.contains("sumo_carries"), "{err}");
    // a rule-based driver reads SUMO's route lanes: not of cars SUMO does not carry
    env.set_observation(sumo_gail::features::FeatureLayout::default(), true);
    let first = scenario::start(&mut env, &log, w, &nothing, 3).unwrap();
    let idle = vec![Action { accel: 0.0, turn_rate: 0.0 }; first.agents.len()];
    let err = scenario::advance(&mut env, &log, w, &nothing, 0, &idle).unwrap_err().to_string();
    assert!(err.contains("driving context") && err.contains(&w.controlled[0]), "{err}");
}

#[test]
fn a_sweep_runs_windows_of_a_store_in_both_backgrounds_and_replays_one() {
    let store = store("sweep_store");
    let dir = scratch("sweep_store_run");
    let scenario = |name: &str, background: &str| {
        format!(
            "[[scenarios]]\nname = \"{name}\"\nsteps = 60\n[scenarios.store]\nfile = \"{}\"\nnetwork = \"{}\"\nbackground = \"{background}\"\nagents = 2\n",
            store.display(),
            repo().join("sumo_nets/us101/us101.sumocfg").display()
        )
    };
    let text = format!(
        "name = \"store\"\nseed = 2\n[[models]]\nname = \"idm\"\ndriver = \"idm-mobil\"\n{}{}[parameters.sigma]\nvalues = [0.0, 0.9]\n[sampler]\nkind = \"grid\"\n",
        scenario("replay", "replay"),
        scenario("reactive", "reactive")
    );
    let plan = dir.join("plan.toml");
    std::fs::write(&plan, &text).unwrap();
    let sumo_gail = || Command::new(Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).with_file_name("sumo-gail"));
    let out = dir.join("out");
    ok(sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&out).args(["--quiet", "--jobs", "2"]).output().unwrap());
    let results = out.join("results.jsonl");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&results).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 4);
    for r in &lines {
        let o = &r["outcome"];
        assert_eq!(r["status"], "ok", "{r}");
        // the window's two cars are the subjects, driven for at most the 60 steps
        assert!(o["controlled_vehicles"].as_u64().unwrap() == 2 && o["subjects"].as_u64().unwrap() == 2, "{o}");
        assert!((1..=60).contains(&o["steps"].as_u64().unwrap()), "{o}");
    }
    let replay = ok(sumo_gail().args(["sweep", "replay"]).arg(&results).arg("3").output().unwrap());
    assert!(replay.contains("bit for bit"), "{replay}");
    // what only a SUMO scenario has is refused for a store's windows
    std::fs::write(&plan, text.replace("[parameters.sigma]\nvalues = [0.0, 0.9]", "[parameters.demand_scale]\nvalues = [1.0]")).unwrap();
    let refused = sumo_gail().arg("sweep").arg(&plan).output().unwrap();
    assert!(String::from_utf8_lossy(&refused.stderr).contains("'demand_scale' has no meaning in a store's window"), "{}", String::from_utf8_lossy(&refused.stderr));
}
