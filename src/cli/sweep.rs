//! `sumo-gail sweep`: runs a plan's cells, each in a child process of its own
//! (`sumo-gail sweep-cell`), `--jobs` at once, appending each finished cell
//! to the results file; `--resume` skips the finished ones, `--retry-failed`
//! reruns those that could not run, `--shard i/n` (or Slurm's array
//! variables) runs a deterministic share. `sweep merge`, `sweep report` and
//! `sweep replay` work on results files.
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use super::fcd::FcdWriter;
use super::interrupt::Interrupt;
use sumo_gail::episode::Observer;
use sumo_gail::process::ChildProcess;
use sumo_gail::sweep::plan::{Plan, Sampler};
use sumo_gail::sweep::results::{self, CellRecord, Provenance, Status};
use sumo_gail::sweep::sampler::{ce_cells, fixed_cells, PlannedCell};
use sumo_gail::sweep::{report, run_cell, CellJob, CellOptions, CellOutcome};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    #[command(flatten)]
    run: RunPlanArgs,
}

#[derive(Args)]
struct RunPlanArgs {
    /// The plan (TOML: models, scenarios, parameters, sampler, failure; README, "Sweeps").
    plan: Option<PathBuf>,
    /// The sweep's folder: results.jsonl (or results-shard-I-of-N.jsonl), its CSV, each cell's SUMO log [default: out/sweeps/PLAN-NAME]
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cells run at once, each in its own process with one SUMO.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Go on with a sweep whose results file exists: its finished cells are skipped.
    #[arg(long)]
    resume: bool,
    /// Run again the cells that could not run (a SUMO abort, a hang, a crash); implies --resume.
    #[arg(long)]
    retry_failed: bool,
    /// Run only shard I of N (0-based; each shard writes its own results file;
    /// `sweep merge` joins them). Default: SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT when set.
    #[arg(long)]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join shards' results files into one (refusing shards of different plans).
    Merge {
        /// The merged results file to write.
        #[arg(long)]
        out: PathBuf,
        /// Merge even if cells of the plan are missing (a shard not run or cut
        /// short); every report of the merged file then says it is partial.
        #[arg(long)]
        partial: bool,
        shards: Vec<PathBuf>,
    },
    /// Failure probabilities with 95 % intervals, the worst failures, figures.
    Report {
        results: PathBuf,
        /// Where report.md and the figures go [default: the results file's folder]
        #[arg(long)]
        out: Option<PathBuf>,
        /// How many of the worst failures to list.
        #[arg(long, default_value_t = 10)]
        top: usize,
    },
    /// Run one recorded cell again and compare its metrics with the record.
    Replay {
        results: PathBuf,
        cell: usize,
        /// Write every vehicle's trajectory (SUMO's FCD columns, as `run --fcd-out`).
        #[arg(long)]
        fcd_out: Option<PathBuf>,
        /// Run it inside sumo-gui (needs a display).
        #[arg(long)]
        gui: bool,
    },
}

impl SweepArgs {
    /// Whether it runs inside sumo-gui (`replay --gui`), which the process
    /// must leave without closing.
    pub fn uses_gui(&self) -> bool {
        matches!(self.command, Some(SweepCommand::Replay { gui: true, .. }))
    }
}

pub fn sweep(args: SweepArgs) -> Result<u8> {
    match args.command {
        Some(SweepCommand::Merge { out, partial, shards }) => merge(&out, &shards, partial).map(|_| 0),
        Some(SweepCommand::Report { results, out, top }) => report(&results, out, top).map(|_| 0),
        Some(SweepCommand::Replay { results, cell, fcd_out, gui }) => replay(&results, cell, fcd_out.as_deref(), gui),
        None => run_plan(args.run),
    }
}

/// A deterministic share of a plan's cells.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// `--shard I/N`, else Slurm's array variables, else the whole plan.
    fn from(arg: Option<&str>) -> Result<Shard> {
        let parse = |i: &str, n: &str, what: &str| -> Result<Shard> {
            let (index, count): (usize, usize) = (i.trim().parse().with_context(|| format!("{what}: '{i}' is not a shard number"))?, n.trim().parse().with_context(|| format!("{what}: '{n}' is not a shard count"))?);
            anyhow::ensure!(count >= 1 && index < count, "{what}: shard {index} of {count} does not exist (shards are numbered 0 to N-1)");
            Ok(Shard { index, count })
        };
        if let Some(s) = arg {
            let (i, n) = s.split_once('/').with_context(|| format!("--shard '{s}': write it I/N, e.g. 0/4"))?;
            return parse(i, n, "--shard");
        }
        match (std::env::var("SLURM_ARRAY_TASK_ID"), std::env::var("SLURM_ARRAY_TASK_COUNT")) {
            (Ok(i), Ok(n)) => {
                // Slurm numbers array tasks as the script's --array says; the
                // minimum is subtracted so that --array=1-8 works as 0-7 does
                let min: usize = std::env::var("SLURM_ARRAY_TASK_MIN").ok().and_then(|m| m.parse().ok()).unwrap_or(0);
                let i: usize = i.trim().parse().with_context(|| format!("SLURM_ARRAY_TASK_ID '{i}'"))?;
                parse(&(i - min.min(i)).to_string(), &n, "SLURM_ARRAY_TASK_ID/COUNT")
            }
            _ => Ok(Shard { index: 0, count: 1 }),
        }
    }

    fn results_name(self) -> String {
        if self.count == 1 {
            "results.jsonl".into()
        } else {
            format!("results-shard-{}-of-{}.jsonl", self.index, self.count)
        }
    }
}

/// Fault injection for tests: a cell whose index this variable names aborts
/// its process (as SUMO does on a failed assertion) / hangs.
pub const ABORT_CELL_VARIABLE: &str = "SUMO_GAIL_SWEEP_ABORT_CELL";
pub const HANG_CELL_VARIABLE: &str = "SUMO_GAIL_SWEEP_HANG_CELL";

/// What a cell's process answers.
#[derive(Debug, Serialize, Deserialize)]
enum CellAnswer {
    Done(CellOutcome),
    Error(String),
}

/// `sumo-gail sweep-cell --sumo-log F`: runs the `CellJob` on stdin, answers a
/// `CellAnswer` line. Signals are the parent's to handle.
pub fn cell_worker(sumo_log: PathBuf) -> Result<()> {
    Interrupt::ignore()?;
    let mut line = String::new();
    std::io::stdin().read_line(&mut line).context("reading the cell")?;
    let job: CellJob = serde_json::from_str(&line).context("the cell's job")?;
    let named = |var: &str| std::env::var(var).ok().and_then(|v| v.parse::<usize>().ok()) == Some(job.index);
    if named(ABORT_CELL_VARIABLE) {
        std::process::abort();
    }
    if named(HANG_CELL_VARIABLE) {
        loop {
            std::thread::sleep(Duration::from_secs(3600));
        }
    }
    let answer = match run_cell(&job, CellOptions { sumo_log, gui: None }, &mut []) {
        Ok(outcome) => CellAnswer::Done(outcome),
        // the one line that says what is wrong, as `run` shows it
        Err(e) => CellAnswer::Error(super::without_libtorch_frames(&e.to_string())),
    };
    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "{}", serde_json::to_string(&answer)?)?;
    stdout.flush()?;
    Ok(())
}

/// The run's counts, for the bar and the summary.
#[derive(Default)]
struct Tally {
    ran: usize,
    could_not_run: usize,
    scenario_failures: usize,
    no_subject: usize,
}

/// Runs cells and records them.
struct Runner<'a> {
    plan: &'a Plan,
    dir: PathBuf,
    results: PathBuf,
    records: BTreeMap<usize, CellRecord>,
    jobs: usize,
    retry_failed: bool,
    provenance: BTreeMap<(usize, usize), Provenance>,
    bar: ProgressBar,
    tally: Tally,
    interrupt: &'a Interrupt,
    /// The running children's process ids (killed on an interrupt).
    running: Arc<Mutex<Vec<u32>>>,
}

impl Runner<'_> {
    fn todo(&self, cells: Vec<PlannedCell>) -> Vec<PlannedCell> {
        cells.into_iter().filter(|c| self.records.get(&c.index).map_or(true, |r| self.retry_failed && r.status == Status::Failed)).collect()
    }

    /// Runs `cells` (those not finished), `jobs` at once; false if interrupted.
    fn run(&mut self, cells: Vec<PlannedCell>) -> Result<bool> {
        let todo = self.todo(cells);
        self.bar.inc_length(todo.len() as u64);
        let (tx, rx) = mpsc::channel::<CellRecord>();
        let mut queue = todo.into_iter();
        let mut in_flight = 0;
        loop {
            while in_flight < self.jobs && self.interrupt.requested().is_none() {
                let Some(cell) = queue.next() else { break };
                let job = CellJob::new(self.plan, &cell);
                let provenance = self.provenance_of(&cell, &job)?;
                let (tx, dir, running, timeout) = (tx.clone(), self.dir.clone(), Arc::clone(&self.running), Duration::from_secs_f64(self.plan.cell_timeout));
                std::thread::spawn(move || {
                    let record = run_in_child(job, provenance, &dir, timeout, &running);
                    let _ = tx.send(record);
                });
                in_flight += 1;
            }
            if in_flight == 0 {
                break;
            }
            match rx.recv_timeout(Duration::from_millis(200)) {
                Ok(record) => {
                    in_flight -= 1;
                    if self.interrupt.requested().is_none() {
                        self.record(record)?;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => unreachable!("the runner holds a sender"),
            }
            if self.interrupt.requested().is_some() {
                // the cells under way are not recorded: a resume runs them again
                for &pid in self.running.lock().expect("no panics while holding it").iter() {
                    // SAFETY: kill(2) on a child's pid with SIGKILL; a pid already reaped is at worst ESRCH.
                    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
                }
            }
        }
        Ok(self.interrupt.requested().is_none())
    }

    fn provenance_of(&mut self, cell: &PlannedCell, job: &CellJob) -> Result<Provenance> {
        let key = (cell.model, cell.scenario);
        if let Some(p) = self.provenance.get(&key) {
            return Ok(p.clone());
        }
        let p = results::provenance(self.plan, job)?;
        self.provenance.insert(key, p.clone());
        Ok(p)
    }

    fn record(&mut self, record: CellRecord) -> Result<()> {
        results::append(&self.results, &record)?;
        self.tally.ran += 1;
        match (&record.status, &record.outcome) {
            (Status::Failed, _) => {
                self.tally.could_not_run += 1;
                self.bar.suspend(|| say_err!("cell {} could not run: {}", record.job.index, record.error.as_deref().unwrap_or("?")));
            }
            (Status::NoSubject, _) => self.tally.no_subject += 1,
            (Status::Ok, Some(o)) if o.failure => self.tally.scenario_failures += 1,
            _ => {}
        }
        self.records.insert(record.job.index, record);
        self.bar.inc(1);
        self.bar.set_message(format!("{} scenario failures, {} could not run, {} without subject", self.tally.scenario_failures, self.tally.could_not_run, self.tally.no_subject));
        Ok(())
    }
}

/// Runs one cell in a child process; a crash, a hang or an error is a
/// Failed record saying which.
fn run_in_child(job: CellJob, provenance: Provenance, dir: &Path, timeout: Duration, running: &Mutex<Vec<u32>>) -> CellRecord {
    let stderr_path = dir.join("cells").join(format!("{}.stderr", job.index));
    let answer = (|| -> std::result::Result<CellOutcome, String> {
        let exe = std::env::current_exe().map_err(|e| format!("finding this program: {e}"))?;
        let stderr = std::fs::File::create(&stderr_path).map_err(|e| format!("'{}': {e}", stderr_path.display()))?;
        let mut command = Command::new(exe);
        command.arg("sweep-cell").arg("--sumo-log").arg(dir.join("cells").join(format!("{}.sumo.log", job.index))).env("OPENBLAS_NUM_THREADS", "1").stderr(Stdio::from(stderr));
        let mut child = ChildProcess::spawn(command).map_err(|e| format!("starting the cell's process: {e}"))?;
        running.lock().expect("no panics while holding it").push(child.id());
        let answer = child.send(&serde_json::to_string(&job).expect("jobs serialise")).and_then(|_| {
            child.close_stdin();
            child.receive(timeout)
        });
        running.lock().expect("no panics while holding it").retain(|&p| p != child.id());
        if answer.is_err() {
            child.kill();
        }
        match answer {
            Ok(line) => match serde_json::from_str::<CellAnswer>(&line) {
                Ok(CellAnswer::Done(o)) => Ok(o),
                Ok(CellAnswer::Error(e)) => Err(format!("error: {e}")),
                Err(e) => Err(format!("its process answered something unreadable ({e})")),
            },
            Err(why) => Err(format!("its process {why}{}", last_words(&stderr_path))),
        }
    })();
    let (status, error, outcome) = match answer {
        // its subject never appeared: what it measured is about no one
        Ok(o) if o.subjects == 0 => (Status::NoSubject, None, Some(o)),
        Ok(o) => (Status::Ok, None, Some(o)),
        Err(e) => (Status::Failed, Some(e), None),
    };
    CellRecord { job, status, error, outcome, provenance }
}

/// The last lines a dead cell's process wrote on stderr.
fn last_words(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    match lines.len() {
        0 => String::new(),
        n => format!("; it said: {}", lines[n.saturating_sub(3)..].join(" | ")),
    }
}

fn run_plan(a: RunPlanArgs) -> Result<u8> {
    let plan_path = a.plan.context("name a plan file (`sumo-gail sweep plan.toml`) or a subcommand: merge, report, replay")?;
    let plan = Plan::load(&plan_path)?;
    sumo_gail::sweep::check_plan_inputs(&plan, &plan_path)?;
    anyhow::ensure!(a.jobs >= 1, "--jobs must be 1 or more");
    let shard = Shard::from(a.shard.as_deref())?;
    let dir = a.out.unwrap_or_else(|| PathBuf::from("out/sweeps").join(&plan.name));
    std::fs::create_dir_all(dir.join("cells")).with_context(|| format!("creating '{}'", dir.display()))?;
    let results_path = dir.join(shard.results_name());
    // one sweep per results file: the shards of one plan share a folder
    let _lock = sumo_gail::output::lock_folder(&dir, &format!(".{}.lock", shard.results_name()))?;
    let (records, torn) = results::read(&results_path)?;
    results::check_plan(&results_path, &records, &plan.hash)?;
    let resume = a.resume || a.retry_failed;
    if !records.is_empty() && !resume {
        bail!("'{}' already holds {} cells: --resume to go on with it, --retry-failed to run its failed cells again, or another --out", results_path.display(), records.len());
    }
    if torn {
        say_err!("note: '{}' ended in a line cut short (a kill mid-write); that cell runs again", results_path.display());
        results::write_sorted(&results_path, &records)?;
    }
    let interrupt = Interrupt::install()?;
    let bar = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new(0) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} cells  {per_sec}  eta {eta}  {msg}").expect("valid template"));
    let already = records.len();
    let mut runner = Runner { plan: &plan, dir: dir.clone(), results: results_path.clone(), records, jobs: a.jobs, retry_failed: a.retry_failed, provenance: BTreeMap::new(), bar, tally: Tally::default(), interrupt: &interrupt, running: Arc::default() };
    let started = Instant::now();
    let finished = match plan.sampler {
        Sampler::CrossEntropy { generations, .. } => {
            let mut finished = true;
            for g in 0..generations {
                // a cell that could not run or lacked its subject is left out of the fit
                let severity = |i: usize| runner.records.get(&i).map(|r| r.outcome.as_ref().filter(|_| r.status == Status::Ok).map(|o| o.severity));
                let cells = ce_cells(&plan, g, &|s| s % shard.count == shard.index, &severity).map_err(|i| anyhow::anyhow!("cross-entropy generation {g} needs cell {i} of the generation before, which is not in '{}'", results_path.display()))?;
                finished = runner.run(cells)?;
                if !finished {
                    break;
                }
            }
            finished
        }
        _ => runner.run(fixed_cells(&plan).into_iter().filter(|c| c.index % shard.count == shard.index).collect())?,
    };
    runner.bar.finish_and_clear();
    results::write_sorted(&results_path, &runner.records)?;
    results::write_csv(&results_path.with_extension("csv"), &runner.records)?;
    let wall = started.elapsed().as_secs_f64();
    let t = &runner.tally;
    if let Some(signal) = interrupt.requested() {
        say_err!("{}: stopped; the cells under way were not recorded (`--resume` runs them)", signal.name());
    }
    say!("sweep '{}'{}: {} cells run now ({} already there), {} scenario failures, {} could not run, {} without their subject", plan.name, if shard.count > 1 { format!(" shard {}/{}", shard.index, shard.count) } else { String::new() }, t.ran, already, t.scenario_failures, t.could_not_run, t.no_subject);
    say!("  {:.1} s, {:.3} cells/s with --jobs {}", wall, t.ran as f64 / wall.max(1e-9), a.jobs);
    say!("  results  {} (and .csv)", results_path.display());
    if sampler_is_adaptive(&plan) && !finished {
        say!("  the search stopped before its last generation: --resume goes on");
    }
    if !runner.records.is_empty() && runner.records.values().all(|r| r.status == Status::NoSubject) {
        bail!("no cell saw its subject ({}): the plan validates nothing; is the [ego] a vType or vehicle of its scenarios?", subject_of(&plan));
    }
    Ok(match interrupt.requested() {
        Some(signal) => signal.exit_code(),
        None => 0,
    })
}

fn sampler_is_adaptive(plan: &Plan) -> bool {
    matches!(plan.sampler, Sampler::CrossEntropy { .. })
}

/// What decides a plan's cells, for messages.
fn subject_of(plan: &Plan) -> String {
    match &plan.ego {
        Some(ego) => match (&ego.vtype, &ego.id) {
            (Some(t), _) => format!("[ego] vtype '{t}'"),
            (None, id) => format!("[ego] id '{}'", id.as_deref().unwrap_or("")),
        },
        None => "the controlled vehicles: none was chosen".into(),
    }
}

fn merge(out: &Path, shards: &[PathBuf], partial: bool) -> Result<()> {
    anyhow::ensure!(!shards.is_empty(), "name the shards' results files to merge");
    let csv = out.with_extension("csv");
    let inputs: Vec<(&str, &Path)> = shards.iter().map(|s| ("a shard to merge", s.as_path())).collect();
    if let Some(refused) = sumo_gail::output::clashes(&[("--out", out), ("--out's CSV", &csv)], &inputs) {
        anyhow::bail!(refused);
    }
    let merged = results::merge(shards, partial)?;
    results::write_sorted(out, &merged)?;
    results::write_csv(&out.with_extension("csv"), &merged)?;
    say!("merged {} cells of {} shards into {}", merged.len(), shards.len(), out.display());
    let coverage = results::Coverage::of(&merged);
    if !coverage.is_whole() {
        say!("  partial (--partial): {}; its reports say so", coverage.describe());
    }
    Ok(())
}

fn report(path: &Path, out: Option<PathBuf>, top: usize) -> Result<()> {
    let (records, torn) = results::read_existing(path)?;
    anyhow::ensure!(!records.is_empty(), "'{}' holds no cells", path.display());
    if torn {
        say_err!("note: '{}' ends in a torn line (a sweep killed mid-write), left out", path.display());
    }
    let adaptive = records.values().any(|r| r.job.generation > 0 || r.job.weight != 1.0);
    let name = records.values().next().map_or(String::new(), |r| r.provenance.plan_name.clone());
    let dir = out.unwrap_or_else(|| path.parent().unwrap_or(Path::new(".")).to_path_buf());
    let report_path = dir.join("report.md");
    if let Some(refused) = sumo_gail::output::clashes(&[("the report", &report_path)], &[("the results file", path)]) {
        bail!(refused);
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating '{}'", dir.display()))?;
    let mut text = report::markdown(&name, &records, adaptive, top);
    let figures = report::figures(&records, &dir).with_context(|| format!("drawing the figures in '{}'", dir.display()))?;
    if !figures.is_empty() {
        text.push_str("\nFigures:\n\n");
        for f in &figures {
            let file = f.file_name().expect("a file").to_string_lossy();
            text.push_str(&format!("![{file}]({})\n", file.replace(".svg", ".png")));
        }
    }
    sumo_gail::output::write(&report_path, text.as_bytes()).with_context(|| format!("writing '{}'", report_path.display()))?;
    say_part!("{text}");
    say!("\nwritten: {}", report_path.display());
    Ok(())
}

fn replay(path: &Path, cell: usize, fcd_out: Option<&Path>, gui: bool) -> Result<u8> {
    let (records, _) = results::read_existing(path)?;
    let record = records.get(&cell).with_context(|| format!("'{}' has no cell {cell} ({} cells: {}..{})", path.display(), records.len(), records.keys().next().unwrap_or(&0), records.keys().last().unwrap_or(&0)))?;
    if let Some(fcd) = fcd_out {
        let mut inputs: Vec<(&str, PathBuf)> = vec![("the results file", path.to_path_buf())];
        inputs.extend(sumo_gail::policy::spec_file(&record.job.model.driver).map(|f| ("the model's file", f.to_path_buf())));
        let scenario = record.job.scenario.sumocfg.iter().chain(record.job.scenario.store.iter().flat_map(|s| [&s.file, &s.network]));
        for cfg in scenario {
            let files = if cfg.extension().is_some_and(|e| e == "sumocfg") { results::scenario_files(cfg).unwrap_or_else(|_| vec![cfg.clone()]) } else { vec![cfg.clone()] };
            inputs.extend(files.into_iter().map(|f| ("a file of the cell's scenario", f)));
        }
        let inputs: Vec<(&str, &Path)> = inputs.iter().map(|(w, p)| (*w, p.as_path())).collect();
        if let Some(refused) = sumo_gail::output::clashes(&[("--fcd-out", fcd)], &inputs) {
            bail!(refused);
        }
    }
    let gui = if gui { Some(sumo_gail::sumo::gui::launch((1280, 800))?) } else { None };
    let mut fcd = fcd_out.map(FcdWriter::create).transpose()?;
    let sumo_log = std::env::temp_dir().join(format!("sumo-gail-replay-{cell}.sumo.log"));
    let outcome = {
        let mut extra: Vec<&mut dyn Observer> = Vec::new();
        if let Some(f) = fcd.as_mut() {
            extra.push(f);
        }
        run_cell(&record.job, CellOptions { sumo_log: sumo_log.clone(), gui }, &mut extra)?
    };
    if let Some(f) = fcd {
        f.finish()?;
    }
    say!("cell {cell}: model '{}', scenario '{}', seed {}", record.job.model.name, record.job.scenario.name, record.job.seed);
    let seconds = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:.2} s"));
    say!("  failure {}  severity {:.3}  collision {}  min TTC {}  min PET {}  events {}", outcome.failure, outcome.severity, outcome.collision, seconds(outcome.min_ttc), seconds(outcome.min_pet), outcome.events.len());
    for e in outcome.events.iter().take(5) {
        say!("  {:>7.1} s  {} {} {}", e.time, e.kind, e.vehicle, e.other.as_deref().unwrap_or(""));
    }
    if let Some(f) = fcd_out {
        say!("  FCD      {}", f.display());
    }
    say!("  SUMO log {}", sumo_log.display());
    match &record.outcome {
        Some(recorded) if *recorded == outcome => {
            say!("reproduced: every metric equals the record, bit for bit");
            Ok(0)
        }
        Some(recorded) => {
            say!("NOT reproduced: the record says {}", serde_json::to_string(recorded)?);
            Ok(1)
        }
        None => {
            say!("the record has no metrics to compare (it could not run then: {})", record.error.as_deref().unwrap_or("?"));
            Ok(0)
        }
    }
}
