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
    assert!(!replay.contains("Some(") && replay.contains("min TTC "), "values, not Rust's debug text: {replay}");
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

/// `plan`'s text with a small grid: `cells` cells of 60 steps.
fn small_plan(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(plan(dir)).unwrap().replace("steps = 250", "steps = 60").replace("values = [1.0, 1.25, 1.5]", "values = [1.0]").replace("steps = 4", "steps = 2");
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn failed_with(out: Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{}\n{stderr}", String::from_utf8_lossy(&out.stdout));
    stderr
}

#[test]
fn a_subject_that_never_appears_is_no_result_and_a_plan_of_such_cells_an_error() {
    let dir = scratch_dir("sweep_no_subject");
    // a vType no file of the scenario defines: refused as the plan is read
    let typo = small_plan(&dir, "typo.toml", |t| t.replace("vtype = \"truck\"", "vtype = \"trucks\""));
    let said = failed_with(sweep(&typo, &dir.join("typo"), &[]));
    assert!(said.contains("typo.toml") && said.contains("vtype 'trucks' is defined by no file of scenario 'merge'"), "{said}");
    assert!(!dir.join("typo/results.jsonl").exists(), "no cell ran");
    // a vehicle that never appears: every cell ran, none is a result
    let nobody = small_plan(&dir, "nobody.toml", |t| t.replace("vtype = \"truck\"", "id = \"nobody\""));
    let out = dir.join("nobody");
    let said = failed_with(sweep(&nobody, &out, &[]));
    assert!(said.contains("no cell saw its subject ([ego] id 'nobody')"), "{said}");
    let records = lines(&out.join("results.jsonl"));
    assert!(records.len() == 2 && records.iter().all(|l| l.contains("\"status\":\"no_subject\"")), "{records:?}");
    assert!(std::fs::read_to_string(out.join("results.csv")).unwrap().contains(",no_subject,"));
    let report = ok(sumo_gail().args(["sweep", "report"]).arg(out.join("results.jsonl")).output().unwrap());
    assert!(report.contains("| idm | merge | 0 | 0 | 0 | 2 | - | - |") && !report.contains("0.0000"), "no estimate over no result: {report}");
    assert!(report.contains("2 cells without their subject (the [ego] (id 'nobody') never appeared"), "{report}");
}

#[test]
fn merge_refuses_an_incomplete_set_unless_partial_and_its_reports_say_so() {
    let dir = scratch_dir("sweep_partial");
    let plan = small_plan(&dir, "plan.toml", |t| t);
    let out = dir.join("run");
    for shard in ["0/2", "1/2"] {
        ok(sweep(&plan, &out, &["--shard", shard]));
    }
    let (a, b) = (out.join("results-shard-0-of-2.jsonl"), out.join("results-shard-1-of-2.jsonl"));
    let merge = |shards: &[&Path], extra: &[&str]| sumo_gail().args(["sweep", "merge"]).args(extra).arg("--out").arg(dir.join("merged.jsonl")).args(shards).output().unwrap();
    ok(merge(&[&a, &b], &[]));
    // one shard of two
    let said = failed_with(merge(&[&a], &[]));
    assert!(said.contains("1 of the plan's 2 cells (missing 1: 1)") && said.contains("no shard 1/2 among them"), "{said}");
    // an empty shard, and a shard cut at a line boundary
    let empty = dir.join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    assert!(failed_with(merge(&[&a, &empty], &[])).contains("missing 1"));
    let cut = dir.join("cut.jsonl");
    std::fs::write(&cut, "").unwrap();
    assert!(failed_with(merge(&[&cut], &[])).contains("hold no cells"));
    assert!(failed_with(merge(&[&a, &dir.join("absent.jsonl")], &[])).contains("absent.jsonl"), "a shard that does not exist is named");
    // --partial merges what there is, and every report of it says so
    let merged = ok(merge(&[&a], &["--partial"]));
    assert!(merged.contains("partial (--partial): 1 of the plan's 2 cells"), "{merged}");
    let report = ok(sumo_gail().args(["sweep", "report"]).arg(dir.join("merged.jsonl")).output().unwrap());
    assert!(report.contains("**Partial results: 1 of the plan's 2 cells"), "{report}");
    let shard_report = ok(sumo_gail().args(["sweep", "report"]).arg(&b).arg("--out").arg(dir.join("rb")).output().unwrap());
    assert!(shard_report.contains("Partial results"), "a shard alone is partial too: {shard_report}");
    // a replay's FCD onto its own results file, a report onto its results: refused, the file kept
    let kept = std::fs::read(&a).unwrap();
    let said = failed_with(sumo_gail().args(["sweep", "replay"]).arg(&a).arg("0").arg("--fcd-out").arg(&a).output().unwrap());
    assert!(said.contains("--fcd-out") && said.contains("is the results file"), "{said}");
    let report_md = dir.join("report.md");
    std::fs::copy(&a, &report_md).unwrap();
    assert!(failed_with(sumo_gail().args(["sweep", "report"]).arg(&report_md).output().unwrap()).contains("is the results file"));
    assert_eq!(std::fs::read(&a).unwrap(), kept);
    let missing = failed_with(sumo_gail().args(["sweep", "report"]).arg(dir.join("none.jsonl")).output().unwrap());
    assert!(missing.contains("none.jsonl': no such results file"), "{missing}");
}

#[test]
fn a_second_sweep_on_a_held_folder_is_refused_naming_the_holder() {
    let dir = scratch_dir("sweep_lock");
    let plan = small_plan(&dir, "plan.toml", |t| t.replace("seed = 5\n", "seed = 5\ncell_timeout = 30\n"));
    let out = dir.join("run");
    // the first holds the folder while its cell 0 hangs
    let mut first = sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&out).args(["--quiet"]).env("SUMO_GAIL_SWEEP_HANG_CELL", "0").spawn().unwrap();
    let lock = out.join(".results.jsonl.lock");
    let started = std::time::Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|t| t.contains("pid")) {
        assert!(started.elapsed() < Duration::from_secs(30), "the first sweep never took its lock");
        std::thread::sleep(Duration::from_millis(50));
    }
    let said = failed_with(sweep(&plan, &out, &["--resume"]));
    assert!(said.contains(&format!("pid {}", first.id())) && said.contains("use another --out"), "{said}");
    // another shard of the plan may share the folder
    ok(sweep(&plan, &out, &["--shard", "1/2"]));
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(first.id() as i32, libc::SIGTERM) };
    first.wait().unwrap();
    ok(sweep(&plan, &out, &["--resume"]));
    assert_eq!(lines(&out.join("results.jsonl")).len(), 2);
}

#[test]
fn closed_terminal_streams_stop_the_printing_never_the_sweep() {
    let dir = scratch_dir("sweep_pipe");
    let plan = small_plan(&dir, "plan.toml", |t| t);
    let out = dir.join("run");
    // both streams are pipes whose readers are gone; cell 1 aborts, so there is an error line to print
    let mut child = sumo_gail().arg("sweep").arg(&plan).arg("--out").arg(&out).env("SUMO_GAIL_SWEEP_ABORT_CELL", "1").stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    assert_eq!(lines(&out.join("results.jsonl")).len(), 2);
    assert!(out.join("results.csv").is_file(), "the final rewrite happened");
    let mut report = sumo_gail().args(["sweep", "report"]).arg(out.join("results.jsonl")).stdout(std::process::Stdio::piped()).spawn().unwrap();
    drop(report.stdout.take());
    assert!(report.wait().unwrap().success());
    assert!(out.join("report.md").is_file());
}

#[test]
fn plans_too_large_not_utf8_or_with_a_missing_model_are_refused_at_once() {
    let dir = scratch_dir("sweep_refused");
    let huge = small_plan(&dir, "huge.toml", |t| t.replace("seed = 5\n", "seed = 5\nseeds = 1000000000000\n"));
    let started = std::time::Instant::now();
    let said = failed_with(sweep(&huge, &dir.join("huge"), &[]));
    assert!(said.contains("the plan has 2000000000000 cells, more than the 1000000"), "{said}");
    assert!(started.elapsed() < Duration::from_secs(20), "refused before anything is drawn");
    let latin1 = dir.join("latin1.toml");
    let mut bytes = std::fs::read(&plan(&dir)).unwrap();
    let at = bytes.windows(11).position(|w| w == b"test-sweep\"").unwrap();
    bytes[at + 4] = 0xe9;
    std::fs::write(&latin1, bytes).unwrap();
    let said = failed_with(sumo_gail().arg("sweep").arg(&latin1).output().unwrap());
    assert!(said.contains("latin1.toml") && said.contains("line 1: not UTF-8"), "{said}");
    let missing = small_plan(&dir, "missing.toml", |t| t.replace("driver = \"idm-mobil\"", "driver = \"safe:models/absent.pt\""));
    let said = failed_with(sweep(&missing, &dir.join("missing"), &[]));
    assert!(said.contains("model 'idm': the policy file 'models/absent.pt' does not exist") && !said.contains("frame #"), "{said}");
    assert!(!dir.join("missing/results.jsonl").exists());
}
