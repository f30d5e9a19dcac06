//! `sumo-gail sweep` as a user runs it, on a test network (every cell a real
//! SUMO run in a child process): a killed sweep resumed, shards merged, a
//! cell made to abort, a replay, each against an uninterrupted run.
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use common::{repo, scratch_dir};

fn sumo_gail() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
}

/// 12 cells on the merge network: IDM + MOBIL drives 30 % of the cars
/// around SUMO's trucks (the ego), demand and the background's tau varied.
fn plan(dir: &Path) -> PathBuf {
    let cfg = repo().join("sumo_nets/highway_cases/merge_end.sumocfg");
    let text = format!(
        r#"name = "test-sweep"
seed = 5
[[models]]
name = "idm"
driver = "idm-mobil"
[[scenarios]]
name = "merge"
sumocfg = "{}"
steps = 250
control_fraction = 0.3
[ego]
vtype = "truck"
[parameters.demand_scale]
values = [1.0, 1.25, 1.5]
[parameters.tau]
range = [0.5, 1.5]
steps = 4
[sampler]
kind = "grid"
[failure]
ttc_below = 1.5
"#,
        cfg.display()
    );
    let path = dir.join("plan.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn ok(out: Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

fn sweep(plan: &Path, out: &Path, extra: &[&str]) -> Output {
    sumo_gail().arg("sweep").arg(plan).arg("--out").arg(out).args(["--quiet", "--jobs", "2"]).args(extra).output().unwrap()
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path).unwrap().lines().map(String::from).collect()
}

#[test]
fn a_killed_sweep_resumed_equals_an_uninterrupted_one_and_so_do_merged_shards() {
    let dir = scratch_dir("sweep_resume");
    let plan = plan(&dir);
    let whole = dir.join("whole");
    let stdout = ok(sweep(&plan, &whole, &[]));
    assert!(stdout.contains("12 cells run now"), "{stdout}");
    let reference = lines(&whole.join("results.jsonl"));
    assert_eq!(reference.len(), 12);
    // the cells differ (the parameters reach SUMO): not every outcome is the same
    let outcomes: std::collections::HashSet<String> = reference.iter().map(|l| l[l.find("\"outcome\"").unwrap()..].to_string()).collect();
    assert!(outcomes.len() > 6, "{outcomes:?}");

    // kill -9 once some cells are in, then resume
    let killed = dir.join("killed");
    let mut child = sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&killed).args(["--quiet", "--jobs", "2"]).spawn().unwrap();
    let results = killed.join("results.jsonl");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&results).map_or(0, |t| t.lines().count()) < 3 && started.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = lines(&results).len();
    assert!((3..12).contains(&partial), "killed after {partial} cells");
    // a line cut short by the kill is dropped on resume: simulate the worst case
    std::fs::OpenOptions::new().append(true).open(&results).and_then(|mut f| std::io::Write::write_all(&mut f, b"{\"index\": 11, \"poi")).unwrap();
    let refused = sweep(&plan, &killed, &[]);
    assert!(!refused.status.success() && String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    let stdout = ok(sweep(&plan, &killed, &["--resume"]));
    assert!(stdout.contains(&format!("({partial} already there)")), "{stdout}");
    assert_eq!(lines(&results), reference, "resumed != uninterrupted");

    // two shards merged
    let sharded = dir.join("sharded");
    for shard in ["0/2", "1/2"] {
        ok(sweep(&plan, &sharded, &["--shard", shard]));
    }
    let (a, b) = (sharded.join("results-shard-0-of-2.jsonl"), sharded.join("results-shard-1-of-2.jsonl"));
    assert_eq!((lines(&a).len(), lines(&b).len()), (6, 6));
    let merged = sharded.join("merged.jsonl");
    ok(sumo_gail().args(["sweep", "merge", "--out"]).arg(&merged).arg(&a).arg(&b).output().unwrap());
    assert_eq!(lines(&merged), reference, "merged shards != unsharded");
    // a shard of another plan is refused
    let other = dir.join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(&plan).unwrap().replace("seed = 5", "seed = 6")).unwrap();
    ok(sweep(&other, &dir.join("other"), &["--shard", "0/2"]));
    let out = sumo_gail().args(["sweep", "merge", "--out"]).arg(dir.join("bad.jsonl")).arg(&a).arg(dir.join("other/results-shard-0-of-2.jsonl")).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("different plans"), "{}", String::from_utf8_lossy(&out.stderr));

    // Slurm's array variables choose the shard when --shard is not given
    let slurm = dir.join("slurm");
    let out = sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&slurm).arg("--quiet").env("SLURM_ARRAY_TASK_ID", "1").env("SLURM_ARRAY_TASK_COUNT", "2").output().unwrap();
    ok(out);
    assert_eq!(lines(&slurm.join("results-shard-1-of-2.jsonl")), lines(&b));
}

#[test]
fn an_aborting_cell_is_recorded_as_failed_and_the_others_finish_and_a_replay_reproduces_a_cell() {
    let dir = scratch_dir("sweep_abort");
    let plan = plan(&dir);
    let out = dir.join("run");
    let run = sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&out).args(["--quiet", "--jobs", "2"]).env("SUMO_GAIL_SWEEP_ABORT_CELL", "4").output().unwrap();
    let stdout = ok(run);
    assert!(stdout.contains("12 cells run now") && stdout.contains("1 could not run"), "{stdout}");
    let results = out.join("results.jsonl");
    let records = lines(&results);
    assert_eq!(records.len(), 12);
    let failed: Vec<&String> = records.iter().filter(|l| l.contains("\"status\":\"failed\"")).collect();
    assert_eq!(failed.len(), 1);
    assert!(failed[0].starts_with("{\"index\":4,") && failed[0].contains("SIGABRT"), "{}", failed[0]);
    // the failure to run is not a scenario failure, and the report says so
    let report = ok(sumo_gail().args(["sweep", "report"]).arg(&results).output().unwrap());
    assert!(report.contains("| idm | merge | 11 |") && report.contains("cell 4: its process died"), "{report}");
    assert!(out.join("failure-rate-tau.png").is_file() && out.join("report.md").is_file());
    // --retry-failed runs it again, and the file is then the uninterrupted one
    ok(sweep(&plan, &out, &["--retry-failed"]));
    let clean = dir.join("clean");
    ok(sweep(&plan, &clean, &[]));
    assert_eq!(lines(&results), lines(&clean.join("results.jsonl")));

    // a replay runs the cell again: the same metrics, bit for bit, and its FCD
    let fcd = dir.join("cell7.csv");
    let replay = ok(sumo_gail().args(["sweep", "replay"]).arg(&results).arg("7").arg("--fcd-out").arg(&fcd).output().unwrap());
    assert!(replay.contains("reproduced: every metric equals the record, bit for bit"), "{replay}");
    assert!(std::fs::read_to_string(&fcd).unwrap().lines().count() > 100);
    // a record edited by hand is told apart
    let edited = dir.join("edited.jsonl");
    let tampered: Vec<String> = lines(&results).into_iter().map(|l| if l.starts_with("{\"index\":7,") { l.replacen("\"steps\":250,\"events\"", "\"steps\":249,\"events\"", 1) } else { l }).collect();
    std::fs::write(&edited, tampered.join("\n") + "\n").unwrap();
    let out = sumo_gail().args(["sweep", "replay"]).arg(&edited).arg("7").output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stdout).contains("NOT reproduced"));
    let out = sumo_gail().args(["sweep", "replay"]).arg(&results).arg("99").output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no cell 99"));
}

#[test]
fn a_bad_plan_is_refused_naming_the_file_and_the_problem() {
    let dir = scratch_dir("sweep_bad_plan");
    let plan = plan(&dir);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, std::fs::read_to_string(&plan).unwrap().replace("[parameters.tau]", "[parameters.taus]")).unwrap();
    let out = sumo_gail().arg("sweep").arg(&bad).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.toml") && err.contains("unknown parameter 'taus'"), "{err}");
}

#[test]
fn a_cell_that_hangs_past_the_timeout_is_stopped_and_recorded_as_failed() {
    let dir = scratch_dir("sweep_hang");
    let plan = plan(&dir);
    let short = dir.join("short.toml");
    std::fs::write(&short, std::fs::read_to_string(&plan).unwrap().replace("seed = 5\n", "seed = 5\ncell_timeout = 3\n").replace("values = [1.0, 1.25, 1.5]", "values = [1.0]")).unwrap();
    let out = dir.join("run");
    let started = std::time::Instant::now();
    let run = sumo_gail().arg("sweep").arg(&short).arg("--out").arg(&out).args(["--quiet", "--jobs", "2"]).env("SUMO_GAIL_SWEEP_HANG_CELL", "1").output().unwrap();
    let stdout = ok(run);
    assert!(stdout.contains("4 cells run now") && stdout.contains("1 could not run"), "{stdout}");
    let hung: Vec<String> = lines(&out.join("results.jsonl")).into_iter().filter(|l| l.contains("\"status\":\"failed\"")).collect();
    assert!(hung.len() == 1 && hung[0].starts_with("{\"index\":1,") && hung[0].contains("gave no answer in 3 s"), "{hung:?}");
    assert!(started.elapsed() < Duration::from_secs(60), "the hung cell held the sweep");
}

#[test]
fn a_merge_whose_output_is_one_of_its_shards_is_refused() {
    let dir = scratch_dir("sweep_merge_inputs");
    let shard = dir.join("results-shard-1-of-2.jsonl");
    std::fs::write(&shard, "not merged\n").unwrap();
    let out = sumo_gail().args(["sweep", "merge", "--out"]).arg(&shard).arg(&shard).output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("a shard to merge"), "{said}");
    assert_eq!(std::fs::read_to_string(&shard).unwrap(), "not merged\n");
}
