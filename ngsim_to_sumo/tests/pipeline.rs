//! The NGSIM pipeline end to end on generated NGSIM-format data: generate with
//! SUMO, convert, and compare with SUMO's own ground truth; plus bad inputs.
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = repo().join("target/test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn tool(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).current_dir(repo()).args(args).output().unwrap()
}

fn ok(out: &Output) -> String {
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    text
}

fn read_csv(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect()
}

#[test]
fn generated_data_round_trips_to_sumos_ground_truth() {
    let gen = scratch("round_trip_gen");
    let conv = scratch("round_trip_conv");
    let text = ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "120", "--warmup", "60", "--seed", "3"]));
    assert!(text.contains("not real NGSIM"), "{text}");
    // Convert the raw layout and, separately, the CSV export: both layouts read alike.
    let raw = gen.join("trajectories-0750am-0805am.txt");
    let text = ok(&tool(&["convert", raw.to_str().unwrap(), "--out", conv.to_str().unwrap()]));
    assert!(text.contains("lane agreement"), "{text}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(conv.join("summary.json")).unwrap()).unwrap();
    let agreement = summary["lane_agreed"].as_f64().unwrap() / summary["lane_compared"].as_f64().unwrap();
    assert!(agreement > 0.99, "lane agreement {agreement}");
    assert!(summary["jumps_repaired"].as_u64().unwrap() > 0, "the generator's spikes are found: {summary}");
    assert_eq!(summary["rows_read"], summary["rows_kept"]);

    // Positions after smoothing against SUMO's own (centre) positions.
    let mut truth: HashMap<(String, i64), (f64, f64)> = HashMap::new();
    for row in read_csv(&gen.join("truth.csv")) {
        let tenth = (row["global_time"].parse::<i64>().unwrap() - 1_118_847_000_000) / 100;
        truth.insert((format!("p1_{}", row["vehicle"]), tenth), (row["x"].parse().unwrap(), row["y"].parse().unwrap()));
    }
    let store = read_csv(&conv.join("expert-0750am-0805am.csv"));
    assert!(store.len() > 10_000);
    let (mut sum, mut n) = (0.0, 0usize);
    for row in &store {
        let tenth = (row["time"].parse::<f64>().unwrap() * 10.0).round() as i64;
        let (x, y) = truth[&(row["vehicle"].clone(), tenth)];
        let d = (row["x"].parse::<f64>().unwrap() - x).hypot(row["y"].parse::<f64>().unwrap() - y);
        sum += d * d;
        n += 1;
    }
    let rms = (sum / n as f64).sqrt();
    assert!(rms < 0.3, "position error after smoothing: {rms:.3} m RMS");

    // The CSV export gives the same tracks.
    let conv_csv = scratch("round_trip_conv_csv");
    ok(&tool(&["convert", gen.join("US101_generated.csv").to_str().unwrap(), "--out", conv_csv.to_str().unwrap()]));
    let a = std::fs::read_to_string(conv.join("expert-0750am-0805am.csv")).unwrap();
    let b = std::fs::read_to_string(conv_csv.join("expert-0750am-0805am.csv")).unwrap();
    assert_eq!(a, b, "both layouts convert to the same store");

    // The demand loads in SUMO and its vehicles drive.
    let rou = std::fs::read_to_string(conv.join("us101-0750am-0805am.rou.xml")).unwrap();
    assert!(rou.contains("<route edges=\"main_in weave main_out\"/>"));
    assert!(rou.contains("on_ramp weave"), "on-ramp routes");
    assert!(rou.contains("weave off_ramp"), "off-ramp routes");
    let mut c = sumo_gail::env::EnvConfig::new(conv.join("us101-0750am-0805am.sumocfg"));
    c.selection = sumo_gail::env::Selection::Ids(Vec::new());
    c.quiet_sumo = true;
    let (mut env, _) = sumo_gail::env::Environment::open(c).unwrap();
    let mut most = 0;
    for _ in 0..300 {
        env.step(&[]).unwrap();
        most = most.max(env.scene().len());
    }
    assert!(most > 50, "SUMO inserts the converted demand: {most} vehicles at most");
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = scratch("bad_inputs");
    let run = |name: &str, content: &str| -> String {
        let path = dir.join(name);
        std::fs::write(&path, content).unwrap();
        let out = tool(&["convert", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
        assert!(!out.status.success(), "{name} was accepted");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let good = "1 1 3 1118847000000 10.0 100.0 6451500.0 1872900.0 15.0 6.0 2 30.0 0.0 3 0 0 0.0 0.0\n";
    let err = run("empty.txt", "");
    assert!(err.contains("empty.txt") && err.contains("empty"), "{err}");
    let err = run("short_row.txt", &format!("{good}1 2 3 1118847000100 10.0 100.0 6451500.0\n"));
    assert!(err.contains("short_row.txt, line 2") && err.contains("7 columns"), "{err}");
    // I-80 coordinates (another NGSIM site) are not US-101
    let err = run("i80.txt", "1 1 3 1113433136100 16.467 35.381 6042842.116 2133117.346 14.3 6.4 2 12.5 0.0 2 0 0 0.0 0.0\n");
    assert!(err.contains("i80.txt") && err.contains("no US-101 rows"), "{err}");
    let csv = format!(
        "{}\n1,1,3,1113433136100,16.4,35.3,6042842.1,2133117.3,14.3,6.4,2,12.5,0.0,2,,,,,,,0,0,0.0,0.0,i-80\n",
        sumo_gail::ngsim::records::CSV_HEADER.join(",")
    );
    let err = run("other_location.csv", &csv);
    assert!(err.contains("i-80 (1 rows)"), "{err}");
}

#[test]
fn repairs_are_counted() {
    let dir = scratch("repairs");
    // one car: frames 1..=40 with frame 10 duplicated, frames 20-22 missing, a spike at 30,
    // and frame 35 without a position; then a second car with a 3 s hole (split)
    let mut text = String::new();
    let row = |id: u32, frame: u32, x: f64, y: f64| {
        format!("{id} {frame} 40 {} 10.0 100.0 {x:.3} {y:.3} 15.0 6.0 2 30.0 0.0 3 0 0 0.0 0.0\n", 1_118_847_000_000i64 + frame as i64 * 100)
    };
    // along lane 3 of the mainline, heading south-east
    let at = |k: f64| (6451300.0 + 3.0 * k * 0.75, 1873100.0 - 3.0 * k * 0.66);
    for f in 1..=40u32 {
        if (20..=22).contains(&f) {
            continue;
        }
        let (mut x, y) = at(f as f64);
        if f == 30 {
            x += 20.0;
        }
        if f == 35 {
            text.push_str(&format!("1 35 40 {} 10.0 100.0 NA NA 15.0 6.0 2 30.0 0.0 3 0 0 0.0 0.0\n", 1_118_847_000_000i64 + 3500));
            continue;
        }
        text.push_str(&row(1, f, x, y));
        if f == 10 {
            text.push_str(&row(1, f, x, y));
        }
    }
    for f in (1..=20u32).chain(51..=70) {
        let (x, y) = at(f as f64 + 5.0);
        text.push_str(&row(2, f, x - 12.0, y - 10.0));
    }
    let path = dir.join("repairs.txt");
    std::fs::write(&path, text).unwrap();
    let out = tool(&["convert", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let stdout = ok(&out);
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(s["duplicated_frames"], 1, "{stdout}");
    assert_eq!(s["missing_positions"], 1, "{stdout}");
    assert_eq!(s["jumps_repaired"], 1, "{stdout}");
    assert_eq!(s["tracks_split"], 1, "{stdout}");
    // 3 missing frames + 1 missing position + 1 jump
    assert_eq!(s["samples_interpolated"], 5, "{stdout}");
    assert_eq!(s["vehicles_read"], 2);
    let store = std::fs::read_to_string(dir.join("out/expert-0750am-0805am.csv")).unwrap();
    assert!(store.contains(",p1_2#2,"), "the split part has its own id");
}

#[test]
fn demonstrations_replay_the_log_and_extract_features_and_actions() {
    let gen = scratch("demos_gen");
    let conv = scratch("demos_conv");
    ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "40", "--warmup", "60", "--seed", "5"]));
    ok(&tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", conv.to_str().unwrap()]));
    let store = conv.join("expert-0750am-0805am.csv");
    let out = conv.join("demos");
    let text = ok(&tool(&["demos", store.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    assert!(text.contains("demonstration samples"), "{text}");

    let (meta, records) = sumo_gail::demonstrations::open(&out).unwrap();
    let records: Vec<_> = records.collect::<Result<_, _>>().unwrap();
    assert_eq!(records.len(), meta.records);
    assert!(meta.records > 5000, "{}", meta.records);
    assert_eq!(meta.features.len(), 66);
    assert_eq!(meta.not_placed, 0);

    // Each record is its logged car: speed, lane offset and action as in the store.
    let rows = read_csv(&store);
    let by_key: HashMap<(String, String), &HashMap<String, String>> =
        rows.iter().map(|r| ((r["vehicle"].clone(), format!("{:.1}", r["time"].parse::<f64>().unwrap())), r)).collect();
    let speed = sumo_gail::features::index::SPEED;
    let offset = sumo_gail::features::index::OFFSET;
    let mut checked = 0;
    for rec in records.iter().step_by(97) {
        let row = by_key[&(meta.vehicles[rec.vehicle as usize].clone(), format!("{:.1}", rec.time))];
        assert_eq!(row["class"], "2", "only cars are experts");
        assert!((rec.features[speed] - row["speed"].parse::<f32>().unwrap()).abs() < 1e-3);
        assert!((rec.features[offset] - row["offset"].parse::<f32>().unwrap()).abs() < 0.05, "{rec:?} {row:?}");
        assert!((rec.action[0] - row["accel"].parse::<f32>().unwrap()).abs() < 1e-3);
        assert!((rec.action[1] - row["turn_rate"].parse::<f32>().unwrap()).abs() < 1e-4);
        // the lidar sees the other replayed vehicles
        assert!(rec.features[sumo_gail::features::index::LIDAR_RANGE..sumo_gail::features::index::LIDAR_RANGE + 20].iter().any(|r| *r < 50.0));
        checked += 1;
    }
    assert!(checked > 50);
}

#[test]
fn scenarios_prime_on_the_log_then_control_with_either_background() {
    use rand::SeedableRng;
    use sumo_gail::control::{IdmController, IdmParams};
    use sumo_gail::env::{EnvConfig, Environment, Selection};
    use sumo_gail::scenario::{run, Background, ExpertLog, ScenarioConfig};

    let gen = scratch("scenario_gen");
    let conv = scratch("scenario_conv");
    ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "60", "--warmup", "60", "--seed", "9"]));
    ok(&tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", conv.to_str().unwrap()]));
    let log = ExpertLog::load(&conv.join("expert-0750am-0805am.csv")).unwrap();
    let mut config = ScenarioConfig { prime: 5.0, horizon: 10.0, agents: 3, background: Background::Replay };
    let window = log.sample(&config, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1)).expect("a window");
    assert_eq!(window.controlled.len(), 3);

    let mut env_config = EnvConfig::new(repo().join("sumo_nets/us101/us101.sumocfg"));
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config).unwrap();
    let mut idm = IdmController::new(IdmParams::default());

    let replay = run(&mut env, &log, &window, &config, &mut idm, 4).unwrap();
    assert_eq!(replay.results.len(), 100, "10 s of control");
    assert_eq!(replay.metrics.controlled_vehicles, 3);
    // the cars start where the log has them: one step of IDM moves them little
    assert!(replay.errors.iter().filter(|e| e.step == 0).all(|e| e.position < 0.5), "{:?}", &replay.errors[..3]);
    assert!(replay.position_rmse().is_finite() && replay.position_rmse() > 0.0);
    // background vehicles are exactly on their logs
    let last_frame = window.start + 50 + 99;
    let mut on_log = 0;
    for v in env.scene().vehicles().to_vec() {
        let id = env.vehicle_id(v.state.key).unwrap().to_string();
        if window.controlled.contains(&id) {
            continue;
        }
        let row = log.row(last_frame, &id).expect("every background vehicle is in the log");
        assert!((v.state.x - row.x).abs() < 1e-9 && (v.state.y - row.y).abs() < 1e-9);
        on_log += 1;
    }
    assert!(on_log > 10);
    // same seed, same run
    let again = run(&mut env, &log, &window, &config, &mut idm, 4).unwrap();
    assert_eq!(again.errors, replay.errors);

    config.background = Background::Reactive;
    let reactive = run(&mut env, &log, &window, &config, &mut idm, 4).unwrap();
    assert_eq!(reactive.results.len(), 100);
    let mut drifted = 0;
    let mut background = 0;
    for v in env.scene().vehicles().to_vec() {
        let id = env.vehicle_id(v.state.key).unwrap().to_string();
        if window.controlled.contains(&id) {
            continue;
        }
        background += 1;
        if let Some(row) = log.row(last_frame, &id) {
            drifted += ((v.state.x - row.x).hypot(v.state.y - row.y) > 0.5) as usize;
        }
    }
    assert!(background > 10, "SUMO drives the background: {background}");
    assert!(drifted > 0, "SUMO's drivers do not follow the log exactly");
}
