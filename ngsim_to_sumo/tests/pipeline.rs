//! The NGSIM pipeline end to end on generated NGSIM-format data: generate with
//! SUMO, convert, and compare with SUMO's own ground truth; plus bad inputs.

mod common;

use std::collections::HashMap;
use std::path::Path;

use common::{repo, scratch};
use std::process::{Command, Output};

use sumo_gail::math;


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
        let d = math::hypot(row["x"].parse::<f64>().unwrap() - x, row["y"].parse::<f64>().unwrap() - y);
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
    // the demand departs within the 120 s generated: give it 60 s more to enter
    for _ in 0..1800 {
        env.step(&[]).unwrap();
        most = most.max(env.scene().len());
    }
    assert!(most > 50, "SUMO inserts the converted demand: {most} vehicles at most");
    // every vehicle of the .rou.xml entered SUMO: none ignored, none dropped
    let vehicles = rou.matches("<vehicle ").count();
    let report = env.close().unwrap();
    assert_eq!(report.vehicles_dropped, 0, "{:?}", report.dropped);
    assert_eq!(report.vehicles_loaded, vehicles, "{report:?}");
    assert_eq!(report.vehicles_departed, vehicles, "{report:?}");
}

/// Quantiles p50 / p90 / p99 (nearest rank) of values.
fn quantiles(values: &mut [f64]) -> [f64; 3] {
    values.sort_by(f64::total_cmp);
    [0.5, 0.9, 0.99].map(|q| values[((values.len() - 1) as f64 * q).round() as usize])
}

/// The generator's truth of the first period: (store vehicle id, tenth of a
/// second) -> (x, y, heading, speed).
fn read_truth(gen: &Path) -> HashMap<(String, i64), [f64; 4]> {
    let mut truth = HashMap::new();
    for row in read_csv(&gen.join("truth.csv")) {
        let tenth = (row["global_time"].parse::<i64>().unwrap() - 1_118_847_000_000) / 100;
        let v = |k: &str| row[k].parse::<f64>().unwrap();
        truth.insert((format!("p1_{}", row["vehicle"]), tenth), [v("x"), v("y"), v("heading"), v("speed")]);
    }
    truth
}

/// The lateral channel of an expert store against the truth, for cars at 2-10
/// m/s: heading errors, |turn rate| of the store and of the truth.
fn lateral_channel(store: &Path, truth: &HashMap<(String, i64), [f64; 4]>) -> [Vec<f64>; 3] {
    let wrap = sumo_gail::angle::wrap_angle;
    let mut out: [Vec<f64>; 3] = Default::default();
    for row in read_csv(store) {
        let tenth = (row["time"].parse::<f64>().unwrap() * 10.0).round() as i64;
        let key = (row["vehicle"].clone(), tenth);
        let (Some(now), Some(next)) = (truth.get(&key), truth.get(&(key.0.clone(), tenth + 1))) else { continue };
        if !(2.0..10.0).contains(&now[3]) {
            continue;
        }
        let v = |k: &str| row[k].parse::<f64>().unwrap();
        out[0].push(wrap(v("heading") - now[2]).abs());
        out[1].push(v("turn_rate").abs());
        out[2].push((wrap(next[2] - now[2]) / 0.1).abs());
    }
    out
}

/// Tracking errors that wander sideways for a second or so (the generator's
/// jitter) look like a car turning to a smoother that takes errors as white;
/// the smoother's sideways-error state (`--sideways-sigma`) reads them as the
/// tracker's and keeps the headings and turn rates near the truth.
#[test]
fn the_smoothers_sideways_error_state_sees_through_a_wandering_tracker() {
    let gen = scratch("sideways_gen");
    ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "150", "--warmup", "60", "--seed", "4", "--jitter-ft", "0.5", "--jitter-seconds", "1"]));
    let truth = read_truth(&gen);
    let channel = |name: &str, sideways: &str| {
        let conv = scratch(name);
        let file = gen.join("trajectories-0750am-0805am.txt");
        ok(&tool(&["convert", file.to_str().unwrap(), "--out", conv.to_str().unwrap(), "--sideways-sigma", sideways]));
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(conv.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["smoother"]["sideways_sigma"].as_f64(), Some(sideways.parse().unwrap()), "{summary}");
        lateral_channel(&conv.join("expert-0750am-0805am.csv"), &truth).map(|mut v| quantiles(&mut v))
    };
    let [white_heading, white_turn, true_turn] = channel("sideways_white", "0");
    let [heading, turn, _] = channel("sideways_modelled", "0.15");
    println!("2-10 m/s, p50 / p90 / p99: heading error white {white_heading:.4?}, modelled {heading:.4?}; |turn rate| white {white_turn:.4?}, modelled {turn:.4?}, truth {true_turn:.4?}");
    assert!(heading[1] <= 0.7 * white_heading[1] && heading[2] <= 0.035, "heading error {heading:?} against {white_heading:?}");
    // the white model's turn rates are noise at twice the truth's; modelled, they are the truth's
    assert!(white_turn[1] > 2.0 * true_turn[1], "{white_turn:?} {true_turn:?}");
    assert!((turn[1] - true_turn[1]).abs() <= 0.005, "turn rate p90 {:.4} against the truth's {:.4}", turn[1], true_turn[1]);
    let bad = tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", scratch("sideways_bad").to_str().unwrap(), "--sideways-sigma=-1"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("sideways"), "{bad:?}");
}

/// The expert actions against the generator's truth, per speed band: the
/// lateral channel (turn rate, heading) as well as the longitudinal one, and
/// the actions integrated with the project's own dynamics. Five minutes of
/// data: in a shorter window most tracks are cut by its ends, where any
/// smoother sees one side only.
#[test]
fn expert_actions_match_the_truth_in_every_speed_band() {
    let gen = scratch("actions_gen");
    let conv = scratch("actions_conv");
    ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "300", "--warmup", "60", "--seed", "3"]));
    let text = ok(&tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", conv.to_str().unwrap()]));
    assert!(text.contains("expert actions") && text.contains("outside the action box"), "{text}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(conv.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["smoother"]["method"], "rts", "{summary}");

    let truth = read_truth(&gen);
    let wrap = sumo_gail::angle::wrap_angle;
    let store = read_csv(&conv.join("expert-0750am-0805am.csv"));
    // per band (2-5, 5-10, 10+ m/s by the true speed): |turn rate| of store and truth,
    // |accel| of store and truth, heading error
    let bands = [(2.0, 5.0), (5.0, 10.0), (10.0, 50.0)];
    let mut channel: Vec<[Vec<f64>; 5]> = (0..3).map(|_| Default::default()).collect();
    let (mut sq, mut outside_store, mut outside_truth, mut n) = (0.0, 0usize, 0usize, 0usize);
    let action_box = sumo_gail::dynamics::ActionBox::default();
    let outside = |a: f64, w: f64| a < action_box.accel.0 || a > action_box.accel.1 || w < action_box.turn_rate.0 || w > action_box.turn_rate.1;
    for row in &store {
        let tenth = (row["time"].parse::<f64>().unwrap() * 10.0).round() as i64;
        let key = (row["vehicle"].clone(), tenth);
        let (Some(now), Some(next)) = (truth.get(&key), truth.get(&(key.0.clone(), tenth + 1))) else { continue };
        let v = |k: &str| row[k].parse::<f64>().unwrap();
        sq += (v("x") - now[0]).powi(2) + (v("y") - now[1]).powi(2);
        n += 1;
        let (true_turn, true_accel) = (wrap(next[2] - now[2]) / 0.1, (next[3] - now[3]) / 0.1);
        outside_store += outside(v("accel"), v("turn_rate")) as usize;
        outside_truth += outside(true_accel, true_turn) as usize;
        let Some(b) = bands.iter().position(|&(lo, hi)| (lo..hi).contains(&now[3])) else { continue };
        let c = &mut channel[b];
        c[0].push(v("turn_rate").abs());
        c[1].push(true_turn.abs());
        c[2].push(v("accel").abs());
        c[3].push(true_accel.abs());
        c[4].push(wrap(v("heading") - now[2]).abs());
    }
    let rms = (sq / n as f64).sqrt();
    println!("position error {rms:.3} m RMS over {n} samples; outside the box: store {outside_store}, truth {outside_truth}");
    assert!(rms < 0.3, "position error {rms:.3} m RMS");
    assert!(outside_store as f64 / n as f64 <= outside_truth as f64 / n as f64 + 0.001, "{outside_store} vs {outside_truth} of {n} outside the action box");
    for (b, c) in channel.iter_mut().enumerate() {
        let band = bands[b];
        assert!(c[0].len() > 10_000, "{band:?}: {} samples", c[0].len());
        let [turn, true_turn, accel, true_accel, heading] = c.each_mut().map(|v| quantiles(v));
        println!("{band:?} m/s: turn rate {turn:.3?} (truth {true_turn:.3?}), |accel| {accel:.3?} (truth {true_accel:.3?}), heading error {heading:.4?}");
        for k in 0..3 {
            let (s, t) = (turn[k], true_turn[k]);
            assert!((s - t).abs() <= 0.01 || (s <= 1.5 * t && t <= 1.5 * s), "{band:?}: turn-rate quantile {k}: {s:.4} against the truth's {t:.4}");
            assert!((accel[k] - true_accel[k]).abs() <= 0.2 * true_accel[k], "{band:?}: |accel| quantile {k}: {:.3} against {:.3}", accel[k], true_accel[k]);
        }
        assert!(heading[0] <= 0.005 && heading[2] <= 0.02, "{band:?}: heading error median {:.4}, p99 {:.4}", heading[0], heading[2]);
    }

    // the actions drive the project's unicycle along the smoothed track
    let mut tracks: HashMap<&str, Vec<&HashMap<String, String>>> = HashMap::new();
    for row in &store {
        tracks.entry(row["vehicle"].as_str()).or_default().push(row);
    }
    // from a track's first state, and from 10 s into it (the first is an edge of the
    // smoothing, where its estimate is least sure)
    for (start, bound_1s, bound_5s) in [(0, 0.3, 0.3), (100, 0.02, 0.05)] {
        let mut drift: [Vec<f64>; 2] = Default::default();
        for rows in tracks.values().filter(|r| r.len() > start + 50) {
            let v = |r: &HashMap<String, String>, k: &str| r[k].parse::<f64>().unwrap();
            let first = rows[start];
            let mut state = sumo_gail::dynamics::UnicycleState { x: v(first, "x"), y: v(first, "y"), heading: v(first, "heading"), speed: v(first, "speed") };
            for (i, r) in rows[start..start + 50].iter().enumerate() {
                state = state.advance(sumo_gail::dynamics::Action { accel: v(r, "accel"), turn_rate: v(r, "turn_rate") }, 0.1, sumo_gail::dynamics::SUBSTEPS_PER_POLICY_STEP);
                let target = rows[start + i + 1];
                let error = math::hypot(state.x - v(target, "x"), state.y - v(target, "y"));
                match i + 1 {
                    10 => drift[0].push(error),
                    50 => drift[1].push(error),
                    _ => {}
                }
            }
        }
        let [after_1s, after_5s] = drift.each_mut().map(|d| quantiles(d));
        println!("integrating the expert actions from sample {start} of each track: position error after 1 s {after_1s:.3?} m, after 5 s {after_5s:.3?} m (p50 / p90 / p99)");
        // within the data's own noise (0.24 m) from the edge, within centimetres inside
        assert!(after_1s[2] < bound_1s && after_5s[2] < bound_5s, "from sample {start}: {after_1s:?} {after_5s:?}");
    }
}

/// The generator's wandering sideways error (off by default) leaves the truth
/// alone and moves the measured positions; bad numbers are named.
#[test]
fn the_generators_sideways_jitter_moves_only_the_measurements() {
    let plain = scratch("jitter_off");
    let jittered = scratch("jitter_on");
    let args = |dir: &Path, jitter: &str| -> Vec<String> {
        // without the white noise and the spikes, the difference is the jitter alone
        ["generate", "--out", dir.to_str().unwrap(), "--duration", "20", "--warmup", "30", "--seed", "4", "--noise-ft", "0", "--spike-rate", "0", "--jitter-ft", jitter]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    ok(&tool(&args(&plain, "0").iter().map(String::as_str).collect::<Vec<_>>()));
    ok(&tool(&args(&jittered, "2.0").iter().map(String::as_str).collect::<Vec<_>>()));
    assert_eq!(std::fs::read(plain.join("truth.csv")).unwrap(), std::fs::read(jittered.join("truth.csv")).unwrap());
    let xy = |dir: &Path| -> Vec<(f64, f64)> {
        read_csv(&dir.join("US101_generated.csv")).iter().map(|r| (r["Global_X"].parse().unwrap(), r["Global_Y"].parse().unwrap())).collect()
    };
    let (a, b) = (xy(&plain), xy(&jittered));
    assert_eq!(a.len(), b.len());
    let rms = (a.iter().zip(&b).map(|(p, q)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    assert!(rms > 1.5 && rms < 2.5, "the jitter's 2 ft: {rms}");
    let out = tool(&["generate", "--out", plain.to_str().unwrap(), "--jitter-seconds", "0"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--jitter-seconds"), "{out:?}");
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
fn convert_and_demos_refuse_an_output_that_is_an_input() {
    let dir = scratch("output_is_input");
    // an NGSIM file in --out under the name of the summary convert writes there
    let input = dir.join("summary.json");
    std::fs::write(&input, "1 2 3\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).current_dir(repo()).args(["convert", input.to_str().unwrap(), "--out", dir.to_str().unwrap()]).output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("is an NGSIM file to convert"), "{said}");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), "1 2 3\n");
    // a store named as the metadata the demonstrations would get
    let store = dir.join("d.json");
    std::fs::write(&store, "kept").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo")).current_dir(repo()).args(["demos", store.to_str().unwrap(), "--out", dir.join("d").to_str().unwrap()]).output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("is the store"), "{said}");
    assert_eq!(std::fs::read_to_string(&store).unwrap(), "kept");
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
    // rows that were not there: 3 within car 1's track, 30 in car 2's long hole
    assert_eq!((s["frames_missing"].as_u64(), s["frames_in_long_gaps"].as_u64(), s["rows_dropped"].as_u64()), (Some(3), Some(30), Some(0)), "{stdout}");
    assert!(stdout.contains("3 in short holes (interpolated), 30 in holes too long"), "{stdout}");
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
    let action_box = sumo_gail::dynamics::ActionBox::default();
    let expert = |row: &HashMap<String, String>| sumo_gail::dynamics::Action { accel: row["accel"].parse().unwrap(), turn_rate: row["turn_rate"].parse().unwrap() };
    // every action outside the box is clipped into it, and counted
    let outside = records
        .iter()
        .filter(|rec| {
            let e = expert(by_key[&(meta.vehicles[rec.vehicle as usize].clone(), format!("{:.1}", rec.time))]);
            action_box.clip(e) != e
        })
        .count();
    assert_eq!(meta.actions_clipped, outside);
    let mut checked = 0;
    for rec in records.iter().step_by(97) {
        let row = by_key[&(meta.vehicles[rec.vehicle as usize].clone(), format!("{:.1}", rec.time))];
        assert_eq!(row["class"], "2", "only cars are experts");
        assert!((rec.features[speed] - row["speed"].parse::<f32>().unwrap()).abs() < 1e-3);
        assert!((rec.features[offset] - row["offset"].parse::<f32>().unwrap()).abs() < 0.05, "{rec:?} {row:?}");
        let clipped = action_box.clip(expert(row));
        assert!((rec.action[0] as f64 - clipped.accel).abs() < 1e-3);
        assert!((rec.action[1] as f64 - clipped.turn_rate).abs() < 1e-4);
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
    use sumo_gail::episode::run_scenario as run;
    use sumo_gail::scenario::{Background, ExpertLog, ScenarioConfig, SumoCarries};

    let gen = scratch("scenario_gen");
    let conv = scratch("scenario_conv");
    ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "60", "--warmup", "60", "--seed", "9"]));
    ok(&tool(&["convert", gen.join("trajectories-0750am-0805am.txt").to_str().unwrap(), "--out", conv.to_str().unwrap()]));
    let log = ExpertLog::load(&conv.join("expert-0750am-0805am.csv")).unwrap();
    let mut config = ScenarioConfig { prime: 5.0, horizon: 10.0, agents: 3, background: Background::Replay, sumo_carries: SumoCarries::All };
    let window = log.sample(&config, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1)).expect("a window");
    assert_eq!(window.controlled.len(), 3);

    let mut env_config = EnvConfig::new(repo().join("sumo_nets/us101/us101.sumocfg"));
    env_config.selection = Selection::Ids(Vec::new());
    env_config.quiet_sumo = true;
    let (mut env, _) = Environment::open(env_config).unwrap();
    let mut idm = IdmController::new(IdmParams::default());

    let replay = run(&mut env, &log, &window, &config, &mut idm, 4).unwrap();
    assert_eq!(replay.steps, 100, "10 s of control");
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
    assert_eq!(reactive.steps, 100);
    let mut drifted = 0;
    let mut background = 0;
    for v in env.scene().vehicles().to_vec() {
        let id = env.vehicle_id(v.state.key).unwrap().to_string();
        if window.controlled.contains(&id) {
            continue;
        }
        background += 1;
        if let Some(row) = log.row(last_frame, &id) {
            drifted += (math::hypot(v.state.x - row.x, v.state.y - row.y) > 0.5) as usize;
        }
    }
    assert!(background > 10, "SUMO drives the background: {background}");
    assert!(drifted > 0, "SUMO's drivers do not follow the log exactly");
}

/// A raw NGSIM row of vehicle `id` at `frame` along mainline lane 3, with the
/// given v_length, Global_X and Global_Y texts.
fn lane3_row(id: u32, frame: u32, length: &str, position: Option<(&str, &str)>) -> String {
    let k = frame as f64 + 10.0 * id as f64;
    let (x, y) = (6451300.0 + 3.0 * k * 0.75, 1873100.0 - 3.0 * k * 0.66);
    let (xs, ys) = position.map_or((format!("{x:.3}"), format!("{y:.3}")), |(a, b)| (a.to_string(), b.to_string()));
    format!("{id} {frame} 30 {} 10.0 100.0 {xs} {ys} {length} 6.0 2 30.0 0.0 3 0 0 0.0 0.0\n", 1_118_847_000_000i64 + frame as i64 * 100)
}

fn convert_text(dir: &Path, name: &str, text: &[u8]) -> Output {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    tool(&["convert", path.to_str().unwrap(), "--out", dir.join(format!("{name}.out")).to_str().unwrap()])
}

fn summary_of(dir: &Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.out/summary.json"))).unwrap()).unwrap()
}

#[test]
fn impossible_sizes_are_repaired_from_the_vehicles_other_rows_or_refused_naming_line_and_column() {
    let dir = scratch("impossible_sizes");
    for bad in ["-15.1", "0", "-nan", "inf", "1e308"] {
        let text: String = (1..=30).map(|f| lane3_row(1, f, if f == 1 { bad } else { "15.0" }, None)).collect();
        let name = format!("size_{bad}.txt");
        ok(&convert_text(&dir, &name, text.as_bytes()));
        let s = summary_of(&dir, &name);
        assert_eq!(s["sizes_implausible"], 1, "{bad}: {s}");
        let rou = std::fs::read_to_string(dir.join(format!("{name}.out/us101-0750am-0805am.rou.xml"))).unwrap();
        assert!(rou.contains("length=\"4.57\""), "{bad}: the median of the plausible rows (15 ft): {rou}");
    }
    // no plausible length in any row: an error that names where
    let text: String = (1..=30).map(|f| lane3_row(1, f, "-15.1", None)).collect();
    let out = convert_text(&dir, "no_size.txt", text.as_bytes());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no_size.txt, line 1") && err.contains("column 9 (v_length)"), "{err}");
    // a size that changes along the track: the median, and every disagreeing row counted
    let text: String = (1..=30).map(|f| lane3_row(1, f, if f % 10 == 0 { "25.0" } else { "15.0" }, None)).collect();
    ok(&convert_text(&dir, "changing.txt", text.as_bytes()));
    assert_eq!(summary_of(&dir, "changing.txt")["size_disagreements"], 3);
}

#[test]
fn positions_and_times_out_of_range_never_reach_the_outputs() {
    let dir = scratch("impossible_positions");
    let text: String = (1..=30)
        .map(|f| match f {
            7 => lane3_row(1, f, "15.0", Some(("-nan", "1873000.0"))),
            8 => lane3_row(1, f, "15.0", Some(("inf", "-inf"))),
            // a Global_Time that disagrees with its frame
            1 => lane3_row(1, f, "15.0", None).replacen("1118847000100", "1118847000900", 1),
            _ => lane3_row(1, f, "15.0", None),
        })
        .collect();
    ok(&convert_text(&dir, "positions.txt", text.as_bytes()));
    let s = summary_of(&dir, "positions.txt");
    assert_eq!(s["positions_not_finite"], 2, "{s}");
    assert_eq!(s["times_inconsistent"], 1, "{s}");
    for file in ["expert-0750am-0805am.csv", "us101-0750am-0805am.rou.xml"] {
        let t = std::fs::read_to_string(dir.join("positions.txt.out").join(file)).unwrap().to_ascii_lowercase();
        assert!(!t.contains("nan") && !t.contains("inf"), "{file} holds a non-finite value");
    }
    let store = read_csv(&dir.join("positions.txt.out/expert-0750am-0805am.csv"));
    assert_eq!(store[0]["time"], "0.1", "the frame clock, not the first row's wrong time");
}

#[test]
fn files_that_are_not_plain_ngsim_text_say_so_with_a_line_number() {
    let dir = scratch("not_text");
    let good: String = (1..=30).map(|f| lane3_row(1, f, "15.0", None)).collect();
    let mut latin1 = good.clone().into_bytes();
    let third_line = latin1.iter().enumerate().filter(|(_, b)| **b == b'\n').nth(1).unwrap().0 + 1;
    latin1.insert(third_line + 3, 0xe9);
    let out = convert_text(&dir, "latin1.txt", &latin1);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("latin1.txt, line 3") && err.contains("not UTF-8"), "{err}");

    let mut bom = "\u{feff}".as_bytes().to_vec();
    bom.extend(good.as_bytes());
    let text = ok(&convert_text(&dir, "bom.txt", &bom));
    assert!(text.contains("byte-order mark"), "noted: {text}");
    assert_eq!(summary_of(&dir, "bom.txt")["rows_kept"], 30);

    let semicolons = good.replace(' ', ";");
    let out = convert_text(&dir, "semicolons.txt", semicolons.as_bytes());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("semicolons.txt, line 1") && err.contains("';'"), "{err}");
}

#[test]
fn a_short_generation_writes_only_the_periods_it_has_and_converts() {
    let gen = scratch("short_gen");
    let text = ok(&tool(&["generate", "--out", gen.to_str().unwrap(), "--duration", "60", "--warmup", "30", "--seed", "2"]));
    assert!(gen.join("trajectories-0750am-0805am.txt").is_file(), "{text}");
    assert!(!gen.join("trajectories-0805am-0820am.txt").exists() && !gen.join("trajectories-0820am-0835am.txt").exists(), "no empty period files: {text}");
    let files: Vec<String> = std::fs::read_dir(&gen).unwrap().filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("trajectories-")).map(|p| p.display().to_string()).collect();
    let conv = gen.join("out");
    let mut args = vec!["convert".to_string()];
    args.extend(files);
    args.extend(["--out".to_string(), conv.display().to_string()]);
    ok(&tool(&args.iter().map(String::as_str).collect::<Vec<_>>()));
}
