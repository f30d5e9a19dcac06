//! Expert demonstrations: replay an expert-trajectory store in SUMO (every
//! vehicle follows its log) and extract, with the environment's own feature
//! code, the 66 features and the expert action of every car at every step.
//!
//! Dataset format: `<name>.bin` holds fixed-size little-endian records
//! (u32 vehicle index, f32 time in seconds, 66 f32 features, f32 accel, f32
//! turn rate: 280 bytes); `<name>.json` beside it holds the metadata: the
//! feature layout version and names, the action names, the vehicle ids the
//! index refers to, the record count and the source store.
use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dynamics::{Action, ActionBox};
use crate::env::{EnvConfig, EnvError, Environment, Placement, Selection};
use crate::features::{FEATURE_COUNT, FEATURE_LAYOUT_VERSION, FEATURE_NAMES};
use crate::ngsim::expert::StoreReader;
use crate::ngsim::NgsimError;
use crate::output::AtomicFile;
use crate::scenario::placement;

/// A vehicle needs this many earlier frames before its features are complete
/// (acceleration, jerk and angular rates are differences over past frames).
pub const HISTORY_FRAMES: usize = 3;
const RECORD_BYTES: usize = 4 + 4 + 4 * FEATURE_COUNT + 8;

#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Ngsim(#[from] NgsimError),
    #[error("{file}: {message}")]
    Io { file: PathBuf, message: String },
}

fn io(file: &Path) -> impl Fn(std::io::Error) -> DemoError + '_ {
    move |e| DemoError::Io { file: file.to_path_buf(), message: e.to_string() }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct DemoMetadata {
    pub format: String,
    pub feature_layout_version: u32,
    pub features: Vec<String>,
    pub actions: Vec<String>,
    pub vehicles: Vec<String>,
    pub records: usize,
    pub source: PathBuf,
    /// Car samples skipped for lack of history, and samples of vehicles SUMO could not place.
    pub skipped_history: usize,
    pub not_placed: usize,
    pub frames: usize,
    /// Expert actions outside the action box, clipped into it here (and only here).
    #[serde(default)]
    pub actions_clipped: usize,
}

/// One demonstration sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRecord {
    pub vehicle: u32,
    pub time: f32,
    pub features: [f32; FEATURE_COUNT],
    pub action: [f32; 2],
}

/// Writes a dataset: records one by one, the metadata at the end. Both files
/// appear when `finish` is called (see `output`).
pub struct DemoWriter {
    bin: PathBuf,
    json: PathBuf,
    out: AtomicFile,
    pub meta: DemoMetadata,
    index_of: std::collections::HashMap<String, u32>,
}

impl DemoWriter {
    /// `out` without extension: writes `<out>.bin` and `<out>.json`.
    pub fn create(out: &Path, source: &Path) -> Result<DemoWriter, DemoError> {
        let bin = out.with_extension("bin");
        let file = AtomicFile::create(&bin).map_err(io(&bin))?;
        Ok(DemoWriter {
            json: out.with_extension("json"),
            out: file,
            bin,
            meta: DemoMetadata {
                format: "sumo-gail demonstrations v1".into(),
                feature_layout_version: FEATURE_LAYOUT_VERSION,
                features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
                actions: vec!["accel".into(), "turn_rate".into()],
                vehicles: Vec::new(),
                records: 0,
                source: source.to_path_buf(),
                skipped_history: 0,
                not_placed: 0,
                frames: 0,
                actions_clipped: 0,
            },
            index_of: std::collections::HashMap::new(),
        })
    }

    /// Appends one sample of vehicle `vehicle` (a SUMO id). A value that is
    /// not finite is refused, naming the vehicle, the time and the feature.
    pub fn push(&mut self, vehicle: &str, time: f32, features: [f32; FEATURE_COUNT], action: [f32; 2]) -> Result<(), DemoError> {
        let names = FEATURE_NAMES.iter().copied().chain(["accel", "turn_rate"]);
        if let Some((name, v)) = names.zip(features.iter().chain(&action)).find(|(_, v)| !v.is_finite()) {
            return Err(DemoError::Io { file: self.bin.clone(), message: format!("vehicle '{vehicle}' at t = {time:.1} s: {name} is {v}; refusing to write it") });
        }
        let next = self.index_of.len() as u32;
        let index = *self.index_of.entry(vehicle.to_string()).or_insert_with(|| {
            self.meta.vehicles.push(vehicle.to_string());
            next
        });
        write_record(&mut self.out, &DemoRecord { vehicle: index, time, features, action }).map_err(io(&self.bin))?;
        self.meta.records += 1;
        Ok(())
    }

    pub fn finish(self) -> Result<DemoMetadata, DemoError> {
        self.out.commit().map_err(io(&self.bin))?;
        let json = serde_json::to_string_pretty(&self.meta).expect("metadata serialises") + "\n";
        crate::output::write(&self.json, json.as_bytes()).map_err(io(&self.json))?;
        Ok(self.meta)
    }
}

/// Replays `store` on the network of `network_config` (a .sumocfg without
/// demand) and writes `<out>.bin` and `<out>.json`.
pub fn extract(store: &Path, network_config: &Path, out: &Path) -> Result<DemoMetadata, DemoError> {
    let mut config = EnvConfig::new(network_config);
    config.selection = Selection::Ids(Vec::new());
    config.quiet_sumo = true;
    let (mut env, _) = Environment::open(config)?;
    let mut writer = DemoWriter::create(out, store)?;
    let mut frames_seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let action_box = ActionBox::default();
    for frame in StoreReader::open(store)? {
        let (time, rows) = frame?;
        writer.meta.frames += 1;
        let placements: Vec<Placement> = rows.iter().map(|r| placement(env.road(), r, true)).collect();
        let refused = env.place(placements)?;
        writer.meta.not_placed += refused.len();
        env.step(&[])?;
        // the cars (class 2) are the experts
        let mut wanted = Vec::new();
        for r in rows.iter().filter(|r| r.class == 2) {
            let seen = frames_seen.entry(r.vehicle.clone()).or_insert(0);
            *seen += 1;
            if *seen <= HISTORY_FRAMES {
                writer.meta.skipped_history += 1;
                continue;
            }
            if let Some(i) = env.placed_key(&r.vehicle).and_then(|k| env.scene_index(k)) {
                wanted.push((i, r));
            }
        }
        let observed = env.observe(&wanted.iter().map(|w| w.0).collect::<Vec<_>>());
        for ((_, r), o) in wanted.iter().zip(observed) {
            let expert = Action { accel: r.accel, turn_rate: r.turn_rate };
            let action = action_box.clip(expert);
            writer.meta.actions_clipped += (action != expert) as usize;
            writer.push(&r.vehicle, time as f32, o.features.map(|f| f as f32), [action.accel as f32, action.turn_rate as f32])?;
        }
    }
    writer.finish()
}

fn write_record(w: &mut impl Write, r: &DemoRecord) -> std::io::Result<()> {
    w.write_all(&r.vehicle.to_le_bytes())?;
    w.write_all(&r.time.to_le_bytes())?;
    for f in r.features {
        w.write_all(&f.to_le_bytes())?;
    }
    for a in r.action {
        w.write_all(&a.to_le_bytes())?;
    }
    Ok(())
}

/// Reads a dataset written by `extract`: its metadata and a stream of records.
pub fn open(path: &Path) -> Result<(DemoMetadata, impl Iterator<Item = Result<DemoRecord, DemoError>>), DemoError> {
    let json = path.with_extension("json");
    let text = std::fs::read_to_string(&json).map_err(io(&json))?;
    let meta: DemoMetadata = serde_json::from_str(&text).map_err(|e| DemoError::Io { file: json.clone(), message: e.to_string() })?;
    if meta.feature_layout_version != FEATURE_LAYOUT_VERSION {
        return Err(DemoError::Io {
            file: json,
            message: format!("made for feature layout {}, this build uses layout {FEATURE_LAYOUT_VERSION}", meta.feature_layout_version),
        });
    }
    let bin = path.with_extension("bin");
    let file = File::open(&bin).map_err(io(&bin))?;
    let count = meta.records;
    // a cut file is named as such before any record is read
    let bytes = file.metadata().map_err(io(&bin))?.len();
    if bytes != (count * RECORD_BYTES) as u64 {
        let (whole, rest) = (bytes / RECORD_BYTES as u64, bytes % RECORD_BYTES as u64);
        let cut = if whole < count as u64 { "truncated" } else { "longer than declared" };
        return Err(DemoError::Io { file: bin, message: format!("holds {whole} whole records (and {rest} bytes) of the {count} its metadata '{}' declares: the file is {cut}", json.display()) });
    }
    let mut reader = BufReader::new(file);
    let mut read = 0usize;
    let records = std::iter::from_fn(move || {
        if read == count {
            return None;
        }
        read += 1;
        let mut buf = [0u8; RECORD_BYTES];
        if let Err(e) = reader.read_exact(&mut buf) {
            return Some(Err(DemoError::Io { file: bin.clone(), message: format!("record {read}: {e}") }));
        }
        let f32_at = |i: usize| f32::from_le_bytes(buf[i..i + 4].try_into().expect("4 bytes"));
        let r = DemoRecord {
            vehicle: u32::from_le_bytes(buf[0..4].try_into().expect("4 bytes")),
            time: f32_at(4),
            features: std::array::from_fn(|k| f32_at(8 + 4 * k)),
            action: [f32_at(8 + 4 * FEATURE_COUNT), f32_at(12 + 4 * FEATURE_COUNT)],
        };
        if r.features.iter().chain(&r.action).chain([&r.time]).any(|v| !v.is_finite()) {
            return Some(Err(DemoError::Io { file: bin.clone(), message: format!("record {read} holds a value that is not finite: the file is damaged") }));
        }
        Some(Ok(r))
    });
    Ok((meta, records))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cut_dataset_says_how_many_of_its_declared_records_it_holds() {
        let dir = std::env::temp_dir().join(format!("sg-demos-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("d");
        let mut w = DemoWriter::create(&out, Path::new("store.csv")).unwrap();
        for i in 0..5 {
            w.push("car", i as f32 * 0.1, [0.5; FEATURE_COUNT], [0.1, 0.0]).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(open(&out).unwrap().1.filter(Result::is_ok).count(), 5);
        let bin = out.with_extension("bin");
        let bytes = std::fs::read(&bin).unwrap();
        std::fs::write(&bin, &bytes[..3 * RECORD_BYTES + 7]).unwrap();
        let err = open(&out).err().expect("a cut file").to_string();
        assert!(err.contains("3 whole records (and 7 bytes) of the 5") && err.contains("truncated") && err.contains("d.bin"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
