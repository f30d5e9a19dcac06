//! The expert-trajectory store: every vehicle's smoothed state and actions at
//! 10 Hz in network coordinates, one CSV per period.
//!
//! Format (a header line, then one row per vehicle and frame, sorted by time,
//! then vehicle, so that a replay reads it front to back):
//!
//! | column | meaning |
//! |---|---|
//! | `time` | seconds since the period's start (0.1 s steps) |
//! | `vehicle` | SUMO id (`p<period>_<NGSIM Vehicle_ID>`, `#<part>` after a split) |
//! | `x`, `y` | box centre, network metres |
//! | `heading` | radians counter-clockwise from +x |
//! | `speed` | m/s |
//! | `accel`, `turn_rate` | the action of this step: m/s^2, rad/s (forward differences) |
//! | `length`, `width` | m |
//! | `class` | NGSIM v_Class: 1 motorcycle, 2 car (expert), 3 truck |
//! | `lane` | SUMO lane id the sample is on (empty off the network) |
//! | `s`, `offset` | Frenet position on that lane, m (offset positive to the left) |
//! | `ngsim_lane` | NGSIM's own Lane_ID (empty when it had none) |
//! | `repaired` | 1 when the position was interpolated over a hole |
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use super::convert::ExpertTrack;
use super::NgsimError;
use crate::road::RoadNetwork;

pub const HEADER: &str = "time,vehicle,x,y,heading,speed,accel,turn_rate,length,width,class,lane,s,offset,ngsim_lane,repaired";

/// One row of the store.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertRow {
    pub time: f64,
    pub vehicle: String,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub accel: f64,
    pub turn_rate: f64,
    pub length: f64,
    pub width: f64,
    pub class: u8,
    pub lane: Option<String>,
    pub s: f64,
    pub offset: f64,
    pub ngsim_lane: Option<u8>,
    pub repaired: bool,
}

/// Writes the tracks of one period, sorted by time then vehicle.
pub fn write_store(path: &Path, tracks: &[&ExpertTrack], road: &RoadNetwork) -> Result<usize, NgsimError> {
    let io = |e| NgsimError::io(path, e);
    let mut rows: Vec<(u64, usize, usize)> = Vec::new();
    for (t, track) in tracks.iter().enumerate() {
        for (k, s) in track.samples.iter().enumerate() {
            rows.push(((s.time * 10.0).round() as u64, t, k));
        }
    }
    let ids: Vec<String> = tracks.iter().map(|t| t.sumo_id()).collect();
    rows.sort_unstable_by(|a, b| a.0.cmp(&b.0).then_with(|| ids[a.1].cmp(&ids[b.1])));
    let mut out = crate::output::AtomicFile::create(path).map_err(io)?;
    writeln!(out, "{HEADER}").map_err(io)?;
    for &(_, t, k) in &rows {
        let track = tracks[t];
        let s = &track.samples[k];
        let values = [s.time, s.x, s.y, s.heading, s.speed, s.accel, s.turn_rate, track.length, track.width, s.s, s.offset];
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(NgsimError::Invalid { file: path.into(), message: format!("vehicle '{}' at t = {:.1} s: refusing to write the value {v}", ids[t], s.time) });
        }
        writeln!(
            out,
            "{:.1},{},{:.3},{:.3},{:.5},{:.3},{:.3},{:.5},{:.2},{:.2},{},{},{:.3},{:.3},{},{}",
            s.time,
            ids[t],
            s.x,
            s.y,
            s.heading,
            s.speed,
            s.accel,
            s.turn_rate,
            track.length,
            track.width,
            track.class,
            s.lane.map(|l| road.lane(l).id.as_str()).unwrap_or(""),
            s.s,
            s.offset,
            s.ngsim_lane.map(|l| l.to_string()).unwrap_or_default(),
            s.repaired as u8
        )
        .map_err(io)?;
    }
    out.commit().map_err(io)?;
    Ok(rows.len())
}

/// Streams a store frame by frame: each item is every row of one time.
pub struct StoreReader {
    path: PathBuf,
    lines: std::io::Lines<BufReader<File>>,
    line_no: usize,
    pending: Option<ExpertRow>,
}

impl StoreReader {
    pub fn open(path: &Path) -> Result<StoreReader, NgsimError> {
        let file = File::open(path).map_err(|e| NgsimError::io(path, e))?;
        let mut lines = BufReader::new(file).lines();
        match lines.next() {
            Some(Ok(h)) if h.trim() == HEADER => {}
            Some(Ok(h)) => {
                return Err(NgsimError::Malformed { file: path.into(), line: 1, message: format!("not an expert-trajectory store (header '{h}')") })
            }
            Some(Err(e)) => return Err(NgsimError::io(path, e)),
            None => return Err(NgsimError::Invalid { file: path.into(), message: "the file is empty".into() }),
        }
        Ok(StoreReader { path: path.into(), lines, line_no: 1, pending: None })
    }

    fn read_row(&mut self) -> Option<Result<ExpertRow, NgsimError>> {
        let line = match self.lines.next()? {
            Ok(l) => l,
            Err(e) => return Some(Err(NgsimError::io(&self.path, e))),
        };
        self.line_no += 1;
        Some(parse_row(&line).map_err(|message| NgsimError::Malformed { file: self.path.clone(), line: self.line_no, message }))
    }
}

fn parse_row(line: &str) -> Result<ExpertRow, String> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != 16 {
        return Err(format!("{} columns, expected 16", f.len()));
    }
    let names: Vec<&str> = HEADER.split(',').collect();
    let num = |i: usize| match f[i].parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("column {} ({}) '{}' is not a finite number", i + 1, names[i], f[i])),
        Err(_) => Err(format!("column {} ({}) '{}' is not a number", i + 1, names[i], f[i])),
    };
    Ok(ExpertRow {
        time: num(0)?,
        vehicle: f[1].to_string(),
        x: num(2)?,
        y: num(3)?,
        heading: num(4)?,
        speed: num(5)?,
        accel: num(6)?,
        turn_rate: num(7)?,
        length: num(8)?,
        width: num(9)?,
        class: f[10].parse().map_err(|_| format!("class '{}' is not a number", f[10]))?,
        lane: (!f[11].is_empty()).then(|| f[11].to_string()),
        s: num(12)?,
        offset: num(13)?,
        ngsim_lane: if f[14].is_empty() { None } else { Some(f[14].parse().map_err(|_| format!("ngsim_lane '{}'", f[14]))?) },
        repaired: match f[15] {
            "1" => true,
            "0" => false,
            other => return Err(format!("column 16 (repaired) '{other}' is neither 0 nor 1")),
        },
    })
}

impl Iterator for StoreReader {
    type Item = Result<(f64, Vec<ExpertRow>), NgsimError>;

    fn next(&mut self) -> Option<Self::Item> {
        let first = match self.pending.take() {
            Some(r) => r,
            None => match self.read_row()? {
                Ok(r) => r,
                Err(e) => return Some(Err(e)),
            },
        };
        let time = first.time;
        let mut frame = vec![first];
        loop {
            match self.read_row() {
                None => break,
                Some(Err(e)) => return Some(Err(e)),
                Some(Ok(r)) if (r.time - time).abs() < 1e-6 => frame.push(r),
                Some(Ok(r)) => {
                    self.pending = Some(r);
                    break;
                }
            }
        }
        Some(Ok((time, frame)))
    }
}

#[cfg(test)]
mod tests {
    use super::parse_row;

    #[test]
    fn a_row_is_read_and_a_bad_repaired_flag_named() {
        let row = |repaired: &str| parse_row(&format!("1.5,v1,10,2,0,12,0.1,0,4.5,1.8,2,e_0,5,0.1,1,{repaired}"));
        assert!(row("1").unwrap().repaired && !row("0").unwrap().repaired);
        for bad in ["", "x", "true"] {
            let err = row(bad).unwrap_err();
            assert!(err.contains("column 16 (repaired)") && err.contains(&format!("'{bad}'")), "{err}");
        }
    }
}
