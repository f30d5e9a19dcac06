//! The results file: one JSON line per finished cell (its whole job, how it
//! ended, what it measured, provenance). A line is appended with one write
//! as its cell finishes, so a sweep killed at any moment (kill -9 too) loses
//! at most the cells under way and can leave at most one torn last line,
//! which reading drops (that cell runs again). When a sweep ends the file is
//! rewritten in cell order (temporary file + rename): an interrupted and
//! resumed sweep ends with the same file as an uninterrupted one.
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::plan::Plan;
use super::{CellJob, CellOutcome, SweepError};

/// How a cell ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran to its end: `outcome` says whether the scenario failed.
    Ok,
    /// It could not run (SUMO aborted, a panic, a hang past the timeout, an
    /// out-of-memory kill, an error): `error` says which. Not a safety
    /// failure of the scenario; `--retry-failed` runs it again.
    Failed,
    /// It ran, but its subjects (the [ego], else the controlled vehicles)
    /// never appeared: no result about them, whatever its outcome says.
    /// Counted apart and kept out of every estimate.
    #[serde(rename = "no_subject")]
    NoSubject,
}

impl Status {
    /// The word the results file and its CSV use.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::NoSubject => "no_subject",
        }
    }
}

/// What the results were made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// SHA-256 of the plan file, and the plan's name.
    pub plan: String,
    pub plan_name: String,
    /// SHA-256 of the model's policy file, if it names one.
    pub model_file: Option<String>,
    /// SHA-256 of the scenario's files (the .sumocfg, then its network,
    /// route and additional files in the order it names them; for a store's
    /// window the store, then its network's).
    pub scenario_files: String,
    pub sumo_gail: String,
    /// The plan's cell count: merge and report know a whole set from a
    /// partial one (0 in files written before it was kept). Not the shard a
    /// line was run in: merged shards are the unsharded file, byte for byte.
    #[serde(default)]
    pub plan_cells: usize,
}

/// One results line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    #[serde(flatten)]
    pub job: CellJob,
    pub status: Status,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<CellOutcome>,
    pub provenance: Provenance,
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn io(file: &Path) -> impl Fn(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io { file: file.to_path_buf(), message: e.to_string() }
}

/// The files a .sumocfg names (net, routes, additionals), resolved against its folder.
pub fn scenario_files(sumocfg: &Path) -> Result<Vec<PathBuf>, SweepError> {
    let text = std::fs::read_to_string(sumocfg).map_err(io(sumocfg))?;
    let dir = sumocfg.parent().unwrap_or(Path::new(""));
    let mut files = vec![sumocfg.to_path_buf()];
    for tag in ["net-file", "route-files", "additional-files"] {
        let Some(at) = text.find(&format!("<{tag}")) else { continue };
        let rest = &text[at..];
        let Some(v) = rest.find("value=\"") else { continue };
        let value = &rest[v + 7..];
        let value = &value[..value.find('"').unwrap_or(value.len())];
        files.extend(value.split(',').map(str::trim).filter(|f| !f.is_empty()).map(|f| dir.join(f)));
    }
    Ok(files)
}

/// Provenance of a cell of `plan` with `job`'s model and scenario.
pub fn provenance(plan: &Plan, job: &CellJob) -> Result<Provenance, SweepError> {
    let model_file = match crate::policy::spec_file(&job.model.driver) {
        Some(f) => Some(sha256_hex(&std::fs::read(f).map_err(io(f))?)),
        None => None,
    };
    let mut hash = Sha256::new();
    let files = match (&job.scenario.sumocfg, &job.scenario.store) {
        (Some(cfg), _) => scenario_files(cfg)?,
        (None, Some(store)) => std::iter::once(store.file.clone()).chain(scenario_files(&store.network)?).collect(),
        (None, None) => Vec::new(),
    };
    for f in files {
        hash.update(f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default().as_bytes());
        hash.update(std::fs::read(&f).map_err(io(&f))?);
    }
    let scenario_files = hex(&hash.finalize());
    Ok(Provenance { plan: plan.hash.clone(), plan_name: plan.name.clone(), model_file, scenario_files, sumo_gail: env!("CARGO_PKG_VERSION").to_string(), plan_cells: plan.cells() })
}

/// The records of a results file (none if it does not exist), the latest
/// per cell; whether a torn last line was dropped.
pub fn read(path: &Path) -> Result<(BTreeMap<usize, CellRecord>, bool), SweepError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((BTreeMap::new(), false)),
        Err(e) => return Err(io(path)(e)),
    };
    let mut records = BTreeMap::new();
    let mut torn = false;
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<CellRecord>(line) {
            Ok(r) => {
                records.insert(r.job.index, r);
            }
            // the last line, cut short by a kill mid-write
            Err(_) if i + 1 == lines.len() && !line.ends_with('\n') => torn = true,
            Err(e) => return Err(SweepError::Results { file: path.to_path_buf(), line: i + 1, message: e.to_string() }),
        }
    }
    Ok((records, torn))
}

/// The records of a results file that must exist (a report's, a replay's).
pub fn read_existing(path: &Path) -> Result<(BTreeMap<usize, CellRecord>, bool), SweepError> {
    if !path.exists() {
        return Err(SweepError::Io { file: path.to_path_buf(), message: "no such results file".into() });
    }
    read(path)
}

/// How much of its plan a set of records is: `missing` of the plan's
/// `plan_cells` are not there (`plan_cells` 0: written before that was kept).
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    pub plan_cells: usize,
    pub held: usize,
    pub missing: Vec<usize>,
}

impl Coverage {
    pub fn of(records: &BTreeMap<usize, CellRecord>) -> Coverage {
        let plan_cells = records.values().map(|r| r.provenance.plan_cells).max().unwrap_or(0);
        let missing = (0..plan_cells).filter(|i| !records.contains_key(i)).collect();
        Coverage { plan_cells, held: records.len(), missing }
    }

    pub fn is_whole(&self) -> bool {
        self.missing.is_empty()
    }

    /// "6 of 12 cells (missing: 1, 3, 5, ...)".
    pub fn describe(&self) -> String {
        let shown: Vec<String> = self.missing.iter().take(8).map(usize::to_string).collect();
        let more = if self.missing.len() > 8 { ", ..." } else { "" };
        format!("{} of the plan's {} cells (missing {}: {}{more})", self.plan_cells - self.missing.len(), self.plan_cells, self.missing.len(), shown.join(", "))
    }
}

/// Appends one record as one whole line.
pub fn append(path: &Path, record: &CellRecord) -> Result<(), SweepError> {
    let mut line = serde_json::to_string(record).expect("records serialise");
    line.push('\n');
    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(io(path))?;
    file.write_all(line.as_bytes()).map_err(io(path))
}

/// Writes `records` in cell order, whole (temporary file + rename).
pub fn write_sorted(path: &Path, records: &BTreeMap<usize, CellRecord>) -> Result<(), SweepError> {
    let mut text = String::new();
    for r in records.values() {
        text.push_str(&serde_json::to_string(r).expect("records serialise"));
        text.push('\n');
    }
    crate::output::write(path, text.as_bytes()).map_err(io(path))
}

/// Every record must come from `plan` (the same plan file's bytes).
pub fn check_plan(path: &Path, records: &BTreeMap<usize, CellRecord>, plan: &str) -> Result<(), SweepError> {
    match records.values().find(|r| r.provenance.plan != plan) {
        Some(r) => Err(SweepError::Mismatch(format!("'{}' holds cell {} of another plan (plan hash {} against {plan}): use another --out", path.display(), r.job.index, r.provenance.plan))),
        None => Ok(()),
    }
}

/// Joins shards' results: the same plan, no cell twice with different lines,
/// and (unless `partial`) every cell of the plan, so that no estimate is made
/// over a set that silently lacks a shard.
pub fn merge(inputs: &[PathBuf], partial: bool) -> Result<BTreeMap<usize, CellRecord>, SweepError> {
    let mut out: BTreeMap<usize, CellRecord> = BTreeMap::new();
    let mut plan: Option<(String, &Path)> = None;
    for path in inputs {
        let (records, torn) = read_existing(path)?;
        if torn {
            return Err(SweepError::Mismatch(format!("'{}' ends in a torn line: that shard did not finish (run it again with --resume)", path.display())));
        }
        for (index, r) in records {
            match &plan {
                None => plan = Some((r.provenance.plan.clone(), path)),
                Some((p, first)) if *p != r.provenance.plan => {
                    return Err(SweepError::Mismatch(format!("'{}' and '{}' come from different plans ({} and {})", first.display(), path.display(), p, r.provenance.plan)));
                }
                Some(_) => {}
            }
            if let Some(old) = out.get(&index) {
                if *old != r {
                    return Err(SweepError::Mismatch(format!("cell {index} differs between the shards ('{}' is one)", path.display())));
                }
            }
            out.insert(index, r);
        }
    }
    let coverage = Coverage::of(&out);
    if out.is_empty() {
        return Err(SweepError::Mismatch(format!("the {} files hold no cells: nothing to merge", inputs.len())));
    }
    if !coverage.is_whole() && !partial {
        return Err(SweepError::Mismatch(format!("the shards hold {}{}: run the missing shards (or --partial to merge what there is; its reports will say so)", coverage.describe(), missing_shards(inputs))));
    }
    Ok(out)
}

/// "; no shard 1/2 among them" when the inputs have the names sweeps give
/// shards (`results-shard-I-of-N.jsonl`) and some I of their N is absent.
fn missing_shards(inputs: &[PathBuf]) -> String {
    let shard = |p: &PathBuf| -> Option<(usize, usize)> {
        let name = p.file_name()?.to_str()?.strip_prefix("results-shard-")?.strip_suffix(".jsonl")?;
        let (i, n) = name.split_once("-of-")?;
        Some((i.parse().ok()?, n.parse().ok()?))
    };
    let seen: std::collections::BTreeSet<(usize, usize)> = inputs.iter().filter_map(shard).collect();
    let counts: std::collections::BTreeSet<usize> = seen.iter().map(|s| s.1).collect();
    let [count] = counts.into_iter().collect::<Vec<_>>()[..] else { return String::new() };
    let absent: Vec<String> = (0..count).filter(|i| !seen.contains(&(*i, count))).map(|i| format!("{i}/{count}")).collect();
    match absent.len() {
        0 => String::new(),
        _ => format!("; no shard {} among them", absent.join(", ")),
    }
}

/// The CSV export: one row per cell, one column per varied parameter.
pub fn write_csv(path: &Path, records: &BTreeMap<usize, CellRecord>) -> Result<(), SweepError> {
    let mut names: Vec<super::plan::Parameter> = records.values().flat_map(|r| r.job.parameters.iter().map(|(p, _)| *p)).collect();
    names.sort();
    names.dedup();
    let mut w = csv::Writer::from_writer(Vec::new());
    {
        let mut header: Vec<String> = ["index", "model", "scenario", "point", "generation", "seed", "weight"].map(String::from).to_vec();
        header.extend(names.iter().map(|p| p.name().to_string()));
        header.extend(["status", "failure", "severity", "collision", "min_ttc", "min_pet", "collision_rate", "off_road_rate", "hard_brake_rate", "controlled_vehicles", "error"].map(String::from));
        let csv_err = |e: csv::Error| SweepError::Io { file: path.to_path_buf(), message: e.to_string() };
        w.write_record(&header).map_err(csv_err)?;
        for r in records.values() {
            let j = &r.job;
            let mut row = vec![j.index.to_string(), j.model.name.clone(), j.scenario.name.clone(), j.point.to_string(), j.generation.to_string(), j.seed.to_string(), j.weight.to_string()];
            row.extend(names.iter().map(|p| j.parameters.iter().find(|(q, _)| q == p).map(|(_, v)| v.to_string()).unwrap_or_default()));
            let o = r.outcome.as_ref();
            let opt = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
            row.push(r.status.name().to_string());
            row.extend([
                o.map(|o| o.failure.to_string()).unwrap_or_default(),
                opt(o.map(|o| o.severity)),
                o.map(|o| o.collision.to_string()).unwrap_or_default(),
                opt(o.and_then(|o| o.min_ttc)),
                opt(o.and_then(|o| o.min_pet)),
                opt(o.map(|o| o.collision_rate)),
                opt(o.map(|o| o.off_road_rate)),
                opt(o.map(|o| o.hard_brake_rate)),
                o.map(|o| o.controlled_vehicles.to_string()).unwrap_or_default(),
                r.error.clone().unwrap_or_default(),
            ]);
            w.write_record(&row).map_err(csv_err)?;
        }
    }
    let bytes = w.into_inner().map_err(|e| SweepError::Io { file: path.to_path_buf(), message: e.to_string() })?;
    crate::output::write(path, &bytes).map_err(io(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_last_line_is_dropped_and_a_bad_line_named() {
        let dir = std::env::temp_dir().join(format!("sweep-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.jsonl");
        std::fs::write(&path, "{\"index\": 1, \"cut").unwrap();
        let (records, torn) = read(&path).unwrap();
        assert!(records.is_empty() && torn);
        std::fs::write(&path, "{\"index\": 1}\n\n").unwrap();
        let err = read(&path).unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("r.jsonl"), "{err}");
        assert!(read(&dir.join("none.jsonl")).unwrap().0.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_sumocfg_names_its_files() {
        let cfg = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sumo_nets/highway_cases/merge_end.sumocfg"));
        let files = scenario_files(cfg).unwrap();
        assert_eq!(files[0], cfg);
        assert!(files.iter().any(|f| f.ends_with("merge_end.net.xml")) && files.iter().all(|f| f.is_file()), "{files:?}");
    }
}
