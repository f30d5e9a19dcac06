//! Property tests of the parsers a user feeds: NGSIM files in both layouts,
//! policy-file metadata and training configs. Valid inputs are damaged at
//! random (impossible numbers, NaN and infinities, missing and extra fields,
//! bytes that are not UTF-8, other separators); whatever comes in, nothing
//! panics, and every input that is accepted gives finite outputs.
mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use sumo_gail::ngsim::cad::from_network;
use sumo_gail::ngsim::convert::convert;
use sumo_gail::ngsim::records::CSV_HEADER;
use sumo_gail::road::RoadNetwork;

/// Cases per property: together well under a minute in CI.
const CASES: u32 = 400;

/// A seeded runner: the same cases in every run, so a failure reproduces.
fn runner() -> TestRunner {
    let config = Config { cases: CASES, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha))
}

fn road() -> &'static RoadNetwork {
    static ROAD: OnceLock<RoadNetwork> = OnceLock::new();
    ROAD.get_or_init(|| {
        let _g = common::sumo_lock();
        sumo_gail::env::road_of_network(&common::repo().join("sumo_nets/us101/us101.net.xml")).expect("the US-101 network")
    })
}

/// Field texts that have broken parsers before.
const HOSTILE: &[&str] = &["nan", "-nan", "NaN", "inf", "-inf", "1e308", "-1e308", "-15.1", "0", "", "NA", "abc", "1e", "0x10", "4294967296", "-1", "9999999999999999999", "1.5"];

/// One car driving along a mainline lane at about 10 m/s: its rows in the
/// 25-column schema, as text fields (NGSIM feet, front-centre positions).
fn valid_rows(vehicle: u32, start_frame: u32, frames: u32, lane: usize) -> Vec<Vec<String>> {
    let l = &road().lanes()[lane];
    (0..frames)
        .map(|k| {
            let frame = start_frame + k;
            let (p, _) = l.centre.point_at((5.0 + k as f64).min(l.centre.length()));
            let (gx, gy) = from_network(p.x, p.y);
            let mut f = vec![String::new(); 25];
            let values: [(usize, String); 21] = [
                (0, vehicle.to_string()),
                (1, frame.to_string()),
                (2, frames.to_string()),
                (3, (1_118_847_000_000i64 + frame as i64 * 100).to_string()),
                (4, "30.0".into()),
                (5, (100.0 + k as f64 * 3.3).to_string()),
                (6, format!("{gx:.3}")),
                (7, format!("{gy:.3}")),
                (8, "15.0".into()),
                (9, "6.0".into()),
                (10, "2".into()),
                (11, "32.8".into()),
                (12, "0.0".into()),
                (13, "3".into()),
                (20, "0".into()),
                (21, "0".into()),
                (22, "0.0".into()),
                (23, "0.0".into()),
                (24, "us-101".into()),
                (14, String::new()),
                (15, String::new()),
            ];
            for (i, v) in values {
                f[i] = v;
            }
            f
        })
        .collect()
}

/// A damage to a file's rows.
#[derive(Debug, Clone)]
enum Damage {
    /// A field of a row becomes one of the hostile texts (or random text).
    Field { row: usize, field: usize, text: String },
    /// A row loses or gains a field.
    Width { row: usize, extra: bool },
    /// Bytes that are not UTF-8 in a row.
    Bytes { row: usize },
    /// A byte-order mark at the start, or `;` between the fields of a row.
    Bom,
    Semicolons { row: usize },
}

fn damage() -> impl Strategy<Value = Damage> {
    let text = prop_oneof![proptest::sample::select(HOSTILE).prop_map(String::from), "[ -~]{0,12}", any::<f64>().prop_map(|v| v.to_string())];
    prop_oneof![
        6 => (0..40usize, 0..25usize, text).prop_map(|(row, field, text)| Damage::Field { row, field, text }),
        1 => (0..40usize, any::<bool>()).prop_map(|(row, extra)| Damage::Width { row, extra }),
        1 => (0..40usize).prop_map(|row| Damage::Bytes { row }),
        1 => Just(Damage::Bom),
        1 => (0..40usize).prop_map(|row| Damage::Semicolons { row }),
    ]
}

/// The rows as a file in one of the layouts, damaged.
fn file_bytes(rows: &[Vec<String>], csv: bool, damages: &[Damage]) -> Vec<u8> {
    let mut rows: Vec<Vec<String>> = rows.to_vec();
    let n = rows.len().max(1);
    let mut raw_bytes: Vec<usize> = Vec::new();
    let mut semicolons: Vec<usize> = Vec::new();
    let mut bom = false;
    for d in damages {
        match d {
            Damage::Field { row, field, text } => {
                if let Some(r) = rows.get_mut(row % n) {
                    r[*field] = text.replace([',', '\n', ' '], "");
                }
            }
            Damage::Width { row, extra } => {
                if let Some(r) = rows.get_mut(row % n) {
                    if *extra {
                        r.push("1".into());
                    } else {
                        r.pop();
                    }
                }
            }
            Damage::Bytes { row } => raw_bytes.push(row % n),
            Damage::Bom => bom = true,
            Damage::Semicolons { row } => semicolons.push(row % n),
        }
    }
    let mut out: Vec<u8> = Vec::new();
    if bom {
        out.extend("\u{feff}".as_bytes());
    }
    if csv {
        out.extend(CSV_HEADER.join(",").as_bytes());
        out.push(b'\n');
    }
    for (i, r) in rows.iter().enumerate() {
        // the raw layout has 18 columns: the schema without the zone columns and Location
        let fields: Vec<&str> = if csv {
            r.iter().map(String::as_str).collect()
        } else {
            r.iter().enumerate().filter(|(k, _)| !(14..=19).contains(k) && *k != 24).map(|(_, v)| if v.is_empty() { "NA" } else { v.as_str() }).chain(r.iter().skip(25).map(String::as_str)).collect()
        };
        let sep = if semicolons.contains(&i) { ";" } else if csv { "," } else { " " };
        out.extend(fields.join(sep).as_bytes());
        if raw_bytes.contains(&i) {
            out.extend([0xff, 0xfe, 0x80]);
        }
        out.push(b'\n');
    }
    out
}

fn scratch() -> PathBuf {
    let dir = common::repo().join("target/test-scratch").join(format!("fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

#[test]
fn damaged_ngsim_files_never_panic_and_accepted_ones_give_finite_outputs() {
    let road = road();
    let lane = road.lanes().iter().position(|l| l.id == "main_in_2").expect("a mainline lane");
    let dir = scratch();
    let (accepted, refused) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let strategy = (1u32..4, 5u32..25, any::<bool>(), proptest::collection::vec(damage(), 0..6));
    runner()
        .run(&strategy, |(vehicles, frames, csv, damages)| {
            let rows: Vec<Vec<String>> = (0..vehicles).flat_map(|v| valid_rows(v + 1, 10 + 3 * v, frames, lane)).collect();
            let path = dir.join(if csv { "f.csv" } else { "f.txt" });
            std::fs::write(&path, file_bytes(&rows, csv, &damages)).unwrap();
            match convert(&[path.clone()], road, &Default::default()) {
                Err(e) => {
                    // a refusal names the file
                    prop_assert!(e.to_string().contains(path.file_name().unwrap().to_str().unwrap()), "{e}");
                    refused.set(refused.get() + 1);
                }
                Ok((tracks, _)) => {
                    accepted.set(accepted.get() + 1);
                    for t in &tracks {
                        prop_assert!(all_finite(&[t.length, t.width]) && t.length > 0.0 && t.width > 0.0, "{} {} x {}", t.sumo_id(), t.length, t.width);
                        for s in &t.samples {
                            prop_assert!(all_finite(&[s.time, s.x, s.y, s.heading, s.speed, s.accel, s.turn_rate, s.s, s.offset]), "{} {s:?}", t.sumo_id());
                        }
                    }
                    let refs: Vec<&sumo_gail::ngsim::convert::ExpertTrack> = tracks.iter().collect();
                    sumo_gail::ngsim::expert::write_store(&dir.join("store.csv"), &refs, road).map_err(|e| TestCaseError::fail(e.to_string()))?;
                    sumo_gail::ngsim::demand::write_demand(&dir, "demand", Path::new("net.xml"), &refs, road).map_err(|e| TestCaseError::fail(e.to_string()))?;
                }
            }
            Ok(())
        })
        .unwrap();
    let (accepted, refused) = (accepted.get(), refused.get());
    println!("NGSIM files: {accepted} accepted, {refused} refused");
    assert!(accepted > 0 && refused > 0, "both outcomes are exercised: {accepted} accepted, {refused} refused");
}

/// A small policy file to damage.
fn policy_file(dir: &Path) -> PathBuf {
    use sumo_gail::dynamics::ActionBox;
    use sumo_gail::policy::{Architecture, GaussianPolicy, Normalization};
    let path = dir.join("p.pt");
    GaussianPolicy::new(Architecture::Mlp { hidden: vec![8] }, Normalization::identity(), ActionBox::default(), 1).save(&path).unwrap();
    path
}

/// Numbers that are legal JSON but impossible as widths, statistics or bounds.
const ODD_NUMBERS: &[f64] = &[0.0, -1.0, 1e300, -1e300, 1e-300, 0.5, 123456.0, 4097.0, -0.0];

/// A JSON value changed at one place, chosen by `pick`: mostly a number
/// replaced by another number (so that the damage gets past the parser to the
/// checks behind it), sometimes a key removed, an array cut, or a value of
/// another type.
fn mutate_json(v: &mut serde_json::Value, pick: &mut impl FnMut() -> u32, replacement: &serde_json::Value) {
    match v {
        serde_json::Value::Object(m) if !m.is_empty() => {
            let keys: Vec<String> = m.keys().cloned().collect();
            let key = &keys[pick() as usize % keys.len()];
            if pick() % 10 == 0 {
                m.remove(key);
            } else {
                mutate_json(m.get_mut(key).unwrap(), pick, replacement);
            }
        }
        serde_json::Value::Array(a) if !a.is_empty() => {
            let i = pick() as usize % a.len();
            if pick() % 8 == 0 {
                a.truncate(i);
            } else {
                mutate_json(&mut a[i], pick, replacement);
            }
        }
        serde_json::Value::Number(_) if pick() % 5 != 0 => *v = serde_json::Value::from(ODD_NUMBERS[pick() as usize % ODD_NUMBERS.len()]),
        other => *other = replacement.clone(),
    }
}

#[test]
fn damaged_policy_metadata_never_panics_and_what_loads_acts_finitely() {
    use sumo_gail::policy::GaussianPolicy;
    use tch::Tensor;
    let dir = scratch();
    let original = policy_file(&dir);
    let tensors = Tensor::load_multi(&original).unwrap();
    let meta_at = tensors.iter().position(|(n, _)| n == "__metadata__").unwrap();
    let meta: serde_json::Value = serde_json::from_slice(&Vec::<u8>::from(&tensors[meta_at].1)).unwrap();
    let replacement = prop_oneof![
        Just(serde_json::Value::Null),
        any::<i64>().prop_map(serde_json::Value::from),
        (-1e6f64..1e6).prop_map(serde_json::Value::from),
        "[a-z ]{0,8}".prop_map(serde_json::Value::from),
        Just(serde_json::json!([0])),
        Just(serde_json::json!([-1, 100000])),
        Just(serde_json::json!({"kind": "gru", "hidden": [], "units": 0})),
    ];
    let (loaded, refused) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let strategy = (replacement, proptest::collection::vec(any::<u32>(), 16), proptest::option::of(proptest::collection::vec(any::<u8>(), 0..64)));
    let path = dir.join("damaged.pt");
    runner()
        .run(&strategy, |(replacement, picks, garbage)| {
            let mut m = meta.clone();
            let mut it = picks.into_iter().cycle();
            mutate_json(&mut m, &mut || it.next().unwrap(), &replacement);
            let bytes = garbage.unwrap_or_else(|| serde_json::to_vec(&m).unwrap());
            let named: Vec<(&str, Tensor)> = tensors.iter().enumerate().map(|(i, (n, t))| (n.as_str(), if i == meta_at { Tensor::of_slice(&bytes) } else { t.shallow_clone() })).collect();
            Tensor::save_multi(&named.iter().map(|(n, t)| (*n, t)).collect::<Vec<_>>(), &path).unwrap();
            match GaussianPolicy::load(&path) {
                Err(e) => {
                    prop_assert!(e.to_string().contains("damaged.pt"), "{e}");
                    refused.set(refused.get() + 1);
                }
                Ok(p) => {
                    loaded.set(loaded.get() + 1);
                    let obs = Tensor::rand(&[3, sumo_gail::features::FEATURE_COUNT as i64], tch::kind::FLOAT_CPU) * 40.0;
                    let (mean, _) = tch::no_grad(|| p.step(&obs, None));
                    let values = Vec::<f32>::from(&mean.flatten(0, -1));
                    prop_assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
                    for u in values.chunks(2) {
                        let a = p.from_unit([u[0] as f64, u[1] as f64]);
                        prop_assert!(a.accel.is_finite() && a.turn_rate.is_finite());
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    let (loaded, refused) = (loaded.get(), refused.get());
    println!("policy files: {loaded} loaded, {refused} refused");
    assert!(loaded > 0 && refused > 0, "{loaded} loaded, {refused} refused");
}

/// One damage to a TOML file's lines: line `at` removed (`how` 0), an
/// unknown key inserted before it (1), or its value replaced by `v`.
fn edit_toml(lines: &mut Vec<String>, at: usize, v: &str, how: u8) {
    let i = at % lines.len();
    match how {
        0 => {
            lines.remove(i);
        }
        1 => lines.insert(i, format!("unknown_key = {v}")),
        _ => {
            if let Some((key, _)) = lines[i].split_once(" = ") {
                lines[i] = format!("{key} = {v}");
            }
        }
    }
}

#[test]
fn damaged_training_configs_never_panic_and_accepted_ones_are_in_range() {
    use sumo_gail::train::{SceneConfig, TrainConfig};
    let configs: Vec<String> = ["bc", "bc_gru", "gail", "psgail", "rail_finetune"]
        .iter()
        .map(|n| std::fs::read_to_string(common::repo().join(format!("configs/{n}.toml"))).unwrap())
        .collect();
    let dir = scratch().join("configs");
    std::fs::create_dir_all(&dir).unwrap();
    let value = prop_oneof![
        proptest::sample::select(&["0", "-1", "nan", "inf", "-inf", "1e308", "0.5", "18446744073709551615", "18446744073709551616", "[0]", "[]", "\"x\"", "true", "[1, -2]", "1e-300"][..]).prop_map(String::from),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| if v.is_finite() { format!("{v:?}") } else { "nan".into() }),
    ];
    let (accepted, refused) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let strategy = (0..configs.len(), proptest::collection::vec((0usize..80, value, 0u8..10), 1..4));
    runner()
        .run(&strategy, |(which, edits)| {
            let mut lines: Vec<String> = configs[which].lines().map(String::from).collect();
            for (at, v, how) in &edits {
                edit_toml(&mut lines, *at, v, *how);
            }
            let path = dir.join("c.toml");
            std::fs::write(&path, lines.join("\n")).unwrap();
            match TrainConfig::load(&path) {
                Err(e) => {
                    prop_assert!(e.to_string().contains("c.toml"), "{e}");
                    refused.set(refused.get() + 1);
                }
                Ok(c) => {
                    accepted.set(accepted.get() + 1);
                    // the ranges, stated again independently of the validation code
                    prop_assert!(c.data.holdout > 0.0 && c.data.holdout < 1.0);
                    if let Some(p) = &c.policy {
                        prop_assert!(p.hidden.iter().flatten().all(|&w| w >= 1));
                    }
                    if c.method == sumo_gail::train::Method::Bc {
                        prop_assert!(c.bc.epochs >= 1 && c.bc.batch >= 1 && c.bc.learning_rate.is_finite() && c.bc.learning_rate > 0.0);
                    } else {
                        let g = c.gail.as_ref().expect("adversarial methods have [gail]");
                        prop_assert!(g.batch >= 1 && g.iterations >= 1 && g.horizon >= 1 && g.agents >= 1 && g.max_agents >= g.agents);
                        prop_assert!(g.discount > 0.0 && g.discount <= 1.0 && (0.0..=1.0).contains(&g.gae_lambda));
                        prop_assert!(g.critic.learning_rate > 0.0 && g.critic.learning_rate.is_finite() && (0.0..1.0).contains(&g.critic.dropout));
                        prop_assert!(g.trpo.max_kl > 0.0 && g.trpo.max_kl.is_finite() && g.value.learning_rate.is_finite() && g.reward_clip.is_finite());
                        if let SceneConfig::Ngsim { prime, .. } = &g.scenes {
                            prop_assert!(prime.is_finite() && *prime >= 0.0);
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    let (accepted, refused) = (accepted.get(), refused.get());
    println!("training configs: {accepted} accepted, {refused} refused");
    assert!(accepted > 0 && refused > 0, "{accepted} accepted, {refused} refused");
}

/// A valid sweep plan of the test network: `points` random points of two parameters.
fn valid_plan(points: usize) -> String {
    let cfg = common::repo().join("sumo_nets/highway_cases/merge_end.sumocfg");
    format!(
        "name = \"fuzz\"\nseed = 5\nseeds = 2\ncell_timeout = 60\n[[models]]\nname = \"idm\"\ndriver = \"idm-mobil\"\n[[models]]\nname = \"cv\"\ndriver = \"constant-velocity\"\n[[scenarios]]\nname = \"merge\"\nsumocfg = \"{}\"\nsteps = 100\ncontrol_fraction = 0.3\n[ego]\nvtype = \"truck\"\n[parameters.tau]\nrange = [0.5, 1.5]\nsteps = 3\n[parameters.demand_scale]\nvalues = [1.0, 1.5]\n[sampler]\nkind = \"random\"\npoints = {points}\n[failure]\nttc_below = 1.5\n",
        cfg.display()
    )
}

#[test]
fn damaged_sweep_plans_never_panic_and_accepted_ones_are_bounded_and_counted() {
    use sumo_gail::sweep::plan::{Plan, Sampler, MAX_CELLS};
    let dir = scratch().join("plans");
    std::fs::create_dir_all(&dir).unwrap();
    let base = valid_plan(4);
    let value = proptest::sample::select(&["0", "-1", "1000000000000", "18446744073709551615", "1e12", "nan", "inf", "\"x\"", "[]", "[1.5, 0.5]", "true", "3", "\"grid\"", "\"halton\"", "\"cross-entropy\""][..]);
    let strategy = proptest::collection::vec((0usize..40, value, 0u8..12), 1..4);
    let (accepted, refused) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner()
        .run(&strategy, |edits| {
            let mut lines: Vec<String> = base.lines().map(String::from).collect();
            let mut bytes_damage = false;
            for (at, v, how) in &edits {
                match how {
                    2 => bytes_damage = true,
                    _ => edit_toml(&mut lines, *at, v, *how),
                }
            }
            let mut bytes = lines.join("\n").into_bytes();
            if bytes_damage {
                bytes.insert(bytes.len() / 2, 0xff);
            }
            let path = dir.join("p.toml");
            std::fs::write(&path, &bytes).unwrap();
            match Plan::load(&path) {
                Err(e) => {
                    prop_assert!(e.to_string().contains("p.toml"), "{e}");
                    refused.set(refused.get() + 1);
                }
                Ok(plan) => {
                    prop_assert!(!bytes_damage, "a plan that is not UTF-8 was accepted");
                    prop_assert!(plan.cells() <= MAX_CELLS);
                    if !matches!(plan.sampler, Sampler::CrossEntropy { .. }) {
                        prop_assert_eq!(sumo_gail::sweep::sampler::fixed_cells(&plan).len(), plan.cells());
                    }
                    accepted.set(accepted.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    let (accepted, refused) = (accepted.get(), refused.get());
    println!("plans: {accepted} accepted, {refused} refused");
    assert!(accepted > 0 && refused > 0, "{accepted} accepted, {refused} refused");
}

/// The results lines of a plan's cells split into `shards` shard files, as the sweeps write them.
fn shard_lines(shards: usize) -> (usize, Vec<Vec<String>>) {
    use sumo_gail::sweep::results::{CellRecord, Provenance, Status};
    let plan = sumo_gail::sweep::plan::Plan::parse(&valid_plan(3), Path::new("plan.toml")).unwrap();
    let cells = sumo_gail::sweep::sampler::fixed_cells(&plan);
    let mut files = vec![Vec::new(); shards];
    for c in &cells {
        let shard = c.index % shards;
        let provenance = Provenance { plan: plan.hash.clone(), plan_name: plan.name.clone(), model_file: None, scenario_files: "s".into(), sumo_gail: "t".into(), plan_cells: plan.cells() };
        let record = CellRecord { job: sumo_gail::sweep::CellJob::new(&plan, c), status: Status::Failed, error: Some("e".into()), outcome: None, provenance };
        files[shard].push(serde_json::to_string(&record).unwrap());
    }
    (cells.len(), files)
}

#[test]
fn shard_sets_merge_whole_or_say_what_is_missing() {
    use sumo_gail::sweep::results::{merge, Coverage};
    let dir = scratch().join("shards");
    std::fs::create_dir_all(&dir).unwrap();
    let sets: Vec<(usize, Vec<Vec<String>>)> = (1..=3).map(shard_lines).collect();
    // per shard file: kept whole, dropped, emptied, cut to its first k lines, torn mid-line, or given twice
    let strategy = (0usize..3, proptest::collection::vec((0u8..6, 0usize..20), 3), any::<bool>());
    let (whole, refused) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner()
        .run(&strategy, |(set, damages, partial)| {
            let (cells, files) = &sets[set];
            let mut paths = Vec::new();
            for (i, lines) in files.iter().enumerate() {
                let (how, k) = damages[i % damages.len()];
                let path = dir.join(format!("s{i}.jsonl"));
                let text = match how {
                    1 => continue,
                    2 => String::new(),
                    3 => lines[..k.min(lines.len())].iter().map(|l| format!("{l}\n")).collect(),
                    4 => lines.iter().map(|l| format!("{l}\n")).collect::<String>() + &lines[0][..k.min(lines[0].len())],
                    _ => lines.iter().map(|l| format!("{l}\n")).collect(),
                };
                std::fs::write(&path, text).unwrap();
                paths.push(path.clone());
                if how == 5 {
                    paths.push(path);
                }
            }
            match merge(&paths, partial) {
                Ok(merged) => {
                    let coverage = Coverage::of(&merged);
                    prop_assert!(partial || (coverage.is_whole() && merged.len() == *cells), "an incomplete set merged without --partial: {}", coverage.describe());
                    prop_assert_eq!(coverage.held + coverage.missing.len(), *cells);
                    whole.set(whole.get() + coverage.is_whole() as usize);
                }
                Err(e) => {
                    prop_assert!(!e.to_string().is_empty());
                    refused.set(refused.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(whole.get() > 0 && refused.get() > 0, "{} whole, {} refused", whole.get(), refused.get());
}

/// An output path of one kind, made in `dir`; whether writing there must succeed.
fn output_path(dir: &Path, kind: u8) -> (PathBuf, bool) {
    match kind {
        0 => {
            std::fs::write(dir.join("old.csv"), "old").unwrap();
            (dir.join("old.csv"), true)
        }
        1 => (dir.join("new.csv"), true),
        2 => (dir.join("no/such/folder/x.csv"), false),
        3 => {
            std::fs::write(dir.join("target.csv"), "old").unwrap();
            std::os::unix::fs::symlink("target.csv", dir.join("link.csv")).unwrap();
            (dir.join("link.csv"), true)
        }
        4 => {
            std::os::unix::fs::symlink("made.csv", dir.join("dangling.csv")).unwrap();
            (dir.join("dangling.csv"), true)
        }
        5 => (PathBuf::from("/dev/null"), true),
        6 => (PathBuf::from("/dev/full"), false),
        7 => (dir.to_path_buf(), false),
        _ => {
            assert!(std::process::Command::new("mkfifo").arg(dir.join("pipe")).status().unwrap().success());
            (dir.join("pipe"), true)
        }
    }
}

#[test]
fn outputs_of_every_kind_are_written_whole_or_refused_and_never_touch_an_input() {
    use sumo_gail::output::{clashes, is_stream, write};
    let root = scratch().join("outputs");
    let strategy = (0u8..9, proptest::collection::vec(any::<u8>(), 0..70_000), any::<bool>());
    let case = std::cell::Cell::new(0usize);
    let config = Config { cases: 120, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha));
    runner
        .run(&strategy, |(kind, bytes, as_input)| {
            case.set(case.get() + 1);
            let dir = root.join(case.get().to_string());
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            let (path, writable) = output_path(&dir, kind);
            // the same file named as an input (through its link, or by another spelling): refused, untouched
            if as_input && kind != 2 && kind != 7 {
                let other = match kind {
                    3 => dir.join("target.csv"),
                    5 | 6 => path.clone(),
                    _ => dir.join(".").join(path.file_name().unwrap()),
                };
                let said = clashes(&[("--out", &path)], &[("the input", &other)]);
                prop_assert!(said.is_some_and(|s| s.contains("the input")), "{} as {} not caught", path.display(), other.display());
                return Ok(());
            }
            let reader = (kind == 8).then(|| {
                let pipe = path.clone();
                std::thread::spawn(move || std::fs::read(pipe).unwrap())
            });
            let written = write(&path, &bytes);
            let got = reader.map(|r| r.join().unwrap());
            prop_assert_eq!(written.is_ok(), writable || (kind == 6 && bytes.is_empty()), "{:?} to {}", written, path.display());
            match kind {
                0 | 1 => prop_assert!(std::fs::read(&path).unwrap() == bytes),
                3 => prop_assert!(std::fs::read(dir.join("target.csv")).unwrap() == bytes && std::fs::symlink_metadata(&path).unwrap().file_type().is_symlink()),
                4 => prop_assert!(std::fs::read(dir.join("made.csv")).unwrap() == bytes),
                8 => prop_assert!(got.unwrap() == bytes && is_stream(&path)),
                _ => {}
            }
            let left: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
            prop_assert!(left.iter().all(|n| !n.ends_with(".tmp")), "{:?}", left);
            Ok(())
        })
        .unwrap();
    assert!(Path::new("/dev/null").exists() && is_stream(Path::new("/dev/null")) && is_stream(Path::new("/dev/full")));
}
