//! NGSIM trajectory rows in their two published layouts, read and written:
//!
//! * the raw files (`trajectories-0750am-0805am.txt`, ...): 18 whitespace-separated
//!   columns, no header: Vehicle_ID Frame_ID Total_Frames Global_Time Local_X Local_Y
//!   Global_X Global_Y v_Length v_Width v_Class v_Vel v_Acc Lane_ID Preceding Following
//!   Space_Headway Time_Headway;
//! * the data.transportation.gov CSV export: 25 columns with a header, the 18 above
//!   plus O_Zone, D_Zone, Int_ID, Section_ID, Direction, Movement (after Lane_ID) and
//!   Location (last).
//!
//! Units are NGSIM's (feet, ft/s, ft/s^2, ms since 1970); positions are the
//! vehicle's front centre. Conversion to SI happens in the pipeline, once.
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use super::NgsimError;

/// One NGSIM row, in NGSIM units. Fields the CSV may leave empty are options.
#[derive(Debug, Clone, PartialEq)]
pub struct NgsimRow {
    pub vehicle_id: u32,
    pub frame: u32,
    pub total_frames: u32,
    /// ms since 1970-01-01 UTC.
    pub global_time: i64,
    pub local_x: Option<f64>,
    pub local_y: Option<f64>,
    /// CA State Plane feet, front centre.
    pub global_x: Option<f64>,
    pub global_y: Option<f64>,
    pub length: f64,
    pub width: f64,
    /// 1 motorcycle, 2 car, 3 truck.
    pub class: u8,
    pub velocity: Option<f64>,
    pub acceleration: Option<f64>,
    /// 1..5 mainline (1 leftmost), 6 auxiliary, 7 on-ramp, 8 off-ramp.
    pub lane: Option<u8>,
    pub preceding: u32,
    pub following: u32,
    pub space_headway: Option<f64>,
    pub time_headway: Option<f64>,
    /// The CSV export's Location ("us-101", "i-80", ...); None in the raw layout.
    pub location: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// 18 whitespace-separated columns, no header.
    Raw,
    /// 25 comma-separated columns with a header.
    Csv,
}

pub const CSV_HEADER: [&str; 25] = [
    "Vehicle_ID",
    "Frame_ID",
    "Total_Frames",
    "Global_Time",
    "Local_X",
    "Local_Y",
    "Global_X",
    "Global_Y",
    "v_length",
    "v_Width",
    "v_Class",
    "v_Vel",
    "v_Acc",
    "Lane_ID",
    "O_Zone",
    "D_Zone",
    "Int_ID",
    "Section_ID",
    "Direction",
    "Movement",
    "Preceding",
    "Following",
    "Space_Headway",
    "Time_Headway",
    "Location",
];

/// Streams the rows of an NGSIM file, detecting its layout from the first line.
/// Lines must be UTF-8 (NGSIM's files are ASCII); a UTF-8 byte-order mark at
/// the start is skipped and noted.
pub struct NgsimReader {
    path: PathBuf,
    input: BufReader<File>,
    line_no: usize,
    layout: Layout,
    /// For the CSV layout: the position of each of the 25 columns in this file's header.
    columns: [usize; 25],
    pending: Option<String>,
    /// What the reader noticed and repaired (a byte-order mark).
    pub notes: Vec<String>,
}

const BYTE_ORDER_MARK: &str = "\u{feff}";

/// The next line of `input` as text, without its line break; None at the end.
fn read_line(input: &mut BufReader<File>, path: &Path, line_no: usize) -> Option<Result<String, NgsimError>> {
    let mut bytes = Vec::new();
    match input.read_until(b'\n', &mut bytes) {
        Ok(0) => return None,
        Ok(_) => {}
        Err(e) => return Some(Err(NgsimError::io(path, e))),
    }
    while bytes.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
        bytes.pop();
    }
    Some(String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let byte = e.as_bytes()[at];
        NgsimError::Malformed {
            file: path.into(),
            line: line_no,
            message: format!("not UTF-8 text (byte 0x{byte:02x} at column {}): NGSIM files are plain ASCII; is this the right file?", at + 1),
        }
    }))
}

impl NgsimReader {
    pub fn open(path: &Path) -> Result<NgsimReader, NgsimError> {
        let file = File::open(path).map_err(|e| NgsimError::io(path, e))?;
        let mut input = BufReader::new(file);
        let mut line_no = 0;
        let mut notes = Vec::new();
        let first = loop {
            line_no += 1;
            match read_line(&mut input, path, line_no) {
                None => return Err(NgsimError::Invalid { file: path.into(), message: "the file is empty".into() }),
                Some(Err(e)) => return Err(e),
                Some(Ok(mut l)) => {
                    if line_no == 1 && l.starts_with(BYTE_ORDER_MARK) {
                        l = l[BYTE_ORDER_MARK.len()..].to_string();
                        notes.push(format!("{}, line 1: starts with a UTF-8 byte-order mark, skipped", path.display()));
                    }
                    if !l.trim().is_empty() {
                        break l;
                    }
                }
            }
        };
        if first.split(';').count() >= 18 {
            return Err(NgsimError::Malformed {
                file: path.into(),
                line: line_no,
                message: "the fields are separated by ';': NGSIM files separate them by spaces (the raw files) or ',' (the CSV export); re-export it with ','".into(),
            });
        }
        let mut reader = NgsimReader {
            path: path.into(),
            input,
            line_no,
            layout: Layout::Raw,
            columns: std::array::from_fn(|i| i),
            pending: None,
            notes,
        };
        if first.contains("Vehicle_ID") {
            reader.layout = Layout::Csv;
            let header: Vec<String> = first.split(',').map(|h| h.trim().trim_matches('"').to_ascii_lowercase()).collect();
            for (k, name) in CSV_HEADER.iter().enumerate() {
                reader.columns[k] = header.iter().position(|h| h == &name.to_ascii_lowercase()).ok_or_else(|| NgsimError::Malformed {
                    file: path.into(),
                    line: line_no,
                    message: format!("the CSV header has no column '{name}'"),
                })?;
            }
        } else {
            reader.pending = Some(first);
        }
        Ok(reader)
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The 1-based column of this file that holds field `k` of the 25-column
    /// schema (`CSV_HEADER[k]`); None for the fields the raw layout lacks.
    pub fn column(&self, k: usize) -> Option<usize> {
        match self.layout {
            Layout::Csv => Some(self.columns[k] + 1),
            Layout::Raw => match k {
                0..=13 => Some(k + 1),
                14..=19 | 24 => None,
                _ => Some(k - 6 + 1),
            },
        }
    }

    fn malformed(&self, message: String) -> NgsimError {
        NgsimError::Malformed { file: self.path.clone(), line: self.line_no, message }
    }

    fn parse(&self, line: &str) -> Result<NgsimRow, NgsimError> {
        let fields: Vec<&str> = match self.layout {
            Layout::Raw => line.split_whitespace().collect(),
            Layout::Csv => line.split(',').map(|f| f.trim().trim_matches('"')).collect(),
        };
        let expected = match self.layout {
            Layout::Raw => 18,
            Layout::Csv => self.columns.iter().copied().max().unwrap_or(24) + 1,
        };
        if fields.len() < expected || (self.layout == Layout::Raw && fields.len() != 18) {
            return Err(self.malformed(format!("{} columns, expected {expected}", fields.len())));
        }
        // Column k of the 25-column schema; the raw layout lacks the six zone columns and Location.
        let col = |k: usize| -> Option<&str> {
            match self.layout {
                Layout::Csv => Some(fields[self.columns[k]]),
                Layout::Raw => match k {
                    0..=13 => Some(fields[k]),
                    14..=19 | 24 => None,
                    _ => Some(fields[k - 6]),
                },
            }
        };
        let name = |k: usize| match self.column(k) {
            Some(c) => format!("column {c} ({})", CSV_HEADER[k]),
            None => CSV_HEADER[k].to_string(),
        };
        let missing = |v: &str| v.is_empty() || v.eq_ignore_ascii_case("na") || v.eq_ignore_ascii_case("nan");
        let required_f64 = |k: usize| -> Result<f64, NgsimError> {
            let v = col(k).unwrap_or("");
            if missing(v) {
                return Err(self.malformed(format!("{} is missing", name(k))));
            }
            v.parse::<f64>().map_err(|_| self.malformed(format!("{} '{v}' is not a number", name(k))))
        };
        let optional_f64 = |k: usize| -> Result<Option<f64>, NgsimError> {
            match col(k) {
                None => Ok(None),
                Some(v) if missing(v) => Ok(None),
                Some(v) => v.parse::<f64>().map(Some).map_err(|_| self.malformed(format!("{} '{v}' is not a number", name(k)))),
            }
        };
        let integer = |k: usize| -> Result<i64, NgsimError> {
            let v = required_f64(k)?;
            // within +-2^53: every such f64 that is whole is exactly an integer
            if v.fract() != 0.0 || v.abs() > 9.0e15 {
                return Err(self.malformed(format!("{} '{v}' is not a whole number", name(k))));
            }
            Ok(v as i64)
        };
        let id = |k: usize| -> Result<u32, NgsimError> {
            u32::try_from(integer(k)?).map_err(|_| self.malformed(format!("{} is out of range", name(k))))
        };
        let class = integer(10)?;
        if !(1..=3).contains(&class) {
            return Err(self.malformed(format!("{}: v_Class {class} is not 1, 2 or 3", name(10))));
        }
        let lane = match optional_f64(13)? {
            None => None,
            Some(l) if l.fract() == 0.0 && (1.0..=8.0).contains(&l) => Some(l as u8),
            Some(l) => return Err(self.malformed(format!("{}: Lane_ID {l} is not within 1..8", name(13)))),
        };
        Ok(NgsimRow {
            vehicle_id: id(0)?,
            frame: id(1)?,
            total_frames: id(2)?,
            global_time: integer(3)?,
            local_x: optional_f64(4)?,
            local_y: optional_f64(5)?,
            global_x: optional_f64(6)?,
            global_y: optional_f64(7)?,
            length: required_f64(8)?,
            width: required_f64(9)?,
            class: class as u8,
            velocity: optional_f64(11)?,
            acceleration: optional_f64(12)?,
            lane,
            preceding: id(20)?,
            following: id(21)?,
            space_headway: optional_f64(22)?,
            time_headway: optional_f64(23)?,
            location: col(24).map(|s| s.to_ascii_lowercase()),
        })
    }
}

impl Iterator for NgsimReader {
    type Item = Result<(usize, NgsimRow), NgsimError>;

    /// The next row with its line number.
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let line = match self.pending.take() {
                Some(l) => l,
                None => {
                    self.line_no += 1;
                    match read_line(&mut self.input, &self.path, self.line_no)? {
                        Ok(l) => l,
                        Err(e) => return Some(Err(e)),
                    }
                }
            };
            if line.trim().is_empty() {
                continue;
            }
            return Some(self.parse(&line).map(|r| (self.line_no, r)));
        }
    }
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}")).unwrap_or_default()
}

/// Writes rows in one of the two layouts.
pub struct NgsimWriter {
    out: crate::output::AtomicFile,
    layout: Layout,
    path: PathBuf,
}

impl NgsimWriter {
    pub fn create(path: &Path, layout: Layout) -> Result<NgsimWriter, NgsimError> {
        let file = crate::output::AtomicFile::create(path).map_err(|e| NgsimError::io(path, e))?;
        let mut w = NgsimWriter { out: file, layout, path: path.into() };
        if layout == Layout::Csv {
            writeln!(w.out, "{}", CSV_HEADER.join(",")).map_err(|e| NgsimError::io(path, e))?;
        }
        Ok(w)
    }

    pub fn write(&mut self, r: &NgsimRow) -> Result<(), NgsimError> {
        let values = [r.local_x, r.local_y, r.global_x, r.global_y, Some(r.length), Some(r.width), r.velocity, r.acceleration, r.space_headway, r.time_headway];
        if let Some(v) = values.iter().flatten().find(|v| !v.is_finite()) {
            return Err(NgsimError::Invalid { file: self.path.clone(), message: format!("Vehicle_ID {} frame {}: refusing to write the value {v}", r.vehicle_id, r.frame) });
        }
        // A missing value is an empty CSV field; the whitespace layout needs a token: NA.
        let raw = self.layout == Layout::Raw;
        let opt = |v: Option<f64>, decimals: usize| if raw && v.is_none() { "NA".to_string() } else { opt(v, decimals) };
        let lane = r.lane.map(|l| l.to_string()).unwrap_or_else(|| if raw { "NA".into() } else { String::new() });
        let common = [
            r.vehicle_id.to_string(),
            r.frame.to_string(),
            r.total_frames.to_string(),
            r.global_time.to_string(),
            opt(r.local_x, 3),
            opt(r.local_y, 3),
            opt(r.global_x, 3),
            opt(r.global_y, 3),
            format!("{:.1}", r.length),
            format!("{:.1}", r.width),
            r.class.to_string(),
            opt(r.velocity, 2),
            opt(r.acceleration, 2),
            lane,
        ];
        let tail = [r.preceding.to_string(), r.following.to_string(), opt(r.space_headway, 2), opt(r.time_headway, 2)];
        let result = match self.layout {
            Layout::Raw => writeln!(self.out, "{} {}", common.join(" "), tail.join(" ")),
            Layout::Csv => writeln!(
                self.out,
                "{},,,,,,,{},{}",
                common.join(","),
                tail.join(","),
                r.location.as_deref().unwrap_or("us-101")
            ),
        };
        result.map_err(|e| NgsimError::io(&self.path, e))
    }

    /// Completes the file: it appears at its path now.
    pub fn finish(self) -> Result<(), NgsimError> {
        self.out.commit().map_err(|e| NgsimError::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> NgsimRow {
        NgsimRow {
            vehicle_id: 12,
            frame: 345,
            total_frames: 400,
            global_time: 1_118_847_034_500,
            local_x: Some(30.5),
            local_y: Some(812.25),
            global_x: Some(6_451_500.125),
            global_y: Some(1_872_800.5),
            length: 15.5,
            width: 6.0,
            class: 2,
            velocity: Some(25.25),
            acceleration: Some(-1.5),
            lane: Some(3),
            preceding: 11,
            following: 14,
            space_headway: Some(55.5),
            time_headway: Some(2.2),
            location: Some("us-101".into()),
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sg-ngsim-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn both_layouts_round_trip_and_are_detected() {
        for (layout, name) in [(Layout::Raw, "raw.txt"), (Layout::Csv, "export.csv")] {
            let path = scratch(name);
            let mut w = NgsimWriter::create(&path, layout).unwrap();
            w.write(&row()).unwrap();
            w.finish().unwrap();
            let mut reader = NgsimReader::open(&path).unwrap();
            assert_eq!(reader.layout(), layout);
            let (line, got) = reader.next().unwrap().unwrap();
            assert_eq!(line, if layout == Layout::Csv { 2 } else { 1 });
            let mut want = row();
            if layout == Layout::Raw {
                want.location = None;
            }
            assert_eq!(got, want);
            assert!(reader.next().is_none());
        }
    }

    #[test]
    fn missing_values_survive_the_raw_layout() {
        let path = scratch("missing.txt");
        let mut r = row();
        r.lane = None;
        r.global_x = None;
        r.location = None;
        let mut w = NgsimWriter::create(&path, Layout::Raw).unwrap();
        w.write(&r).unwrap();
        w.finish().unwrap();
        let (_, got) = NgsimReader::open(&path).unwrap().next().unwrap().unwrap();
        assert_eq!(got, r);
    }

    #[test]
    fn malformed_rows_name_file_and_line() {
        let path = scratch("bad.txt");
        std::fs::write(&path, "1 2 3 1118847034500 1 2 3 4 15 6 2 20 0 3 0 0 0 0\n1 3 3 1118847034600 1 2 3 4 15 6 2 20 0 3 0 0\n").unwrap();
        let rows: Vec<_> = NgsimReader::open(&path).unwrap().collect();
        assert!(rows[0].is_ok());
        let err = rows[1].as_ref().unwrap_err().to_string();
        assert!(err.contains("bad.txt") && err.contains("line 2") && err.contains("16 columns"), "{err}");

        std::fs::write(&path, "1 2 3 1118847034500 1 2 3 4 15 6 7 20 0 3 0 0 0 0\n").unwrap();
        let err = NgsimReader::open(&path).unwrap().next().unwrap().unwrap_err().to_string();
        assert!(err.contains("v_Class 7"), "{err}");
        std::fs::write(&path, "1 2 3 1118847034500 1 2 x 4 15 6 2 20 0 3 0 0 0 0\n").unwrap();
        let err = NgsimReader::open(&path).unwrap().next().unwrap().unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("column 7 (Global_X) 'x'"), "{err}");
        std::fs::write(&path, "\n\n").unwrap();
        assert!(NgsimReader::open(&path).err().unwrap().to_string().contains("empty"));
    }

    #[test]
    fn csv_missing_values_are_none_and_columns_may_be_reordered() {
        let path = scratch("reordered.csv");
        let mut header: Vec<&str> = CSV_HEADER.to_vec();
        header.swap(0, 24);
        let mut values = vec![""; 25];
        values[0] = "us-101"; // Location (moved to the front)
        values[24] = "7"; // Vehicle_ID
        for (k, v) in [(1, "10"), (2, "50"), (3, "1118847000000"), (8, "14.0"), (9, "6.0"), (10, "2"), (20, "0"), (21, "0")] {
            values[k] = v;
        }
        std::fs::write(&path, format!("{}\n{}\n", header.join(","), values.join(","))).unwrap();
        let (_, r) = NgsimReader::open(&path).unwrap().next().unwrap().unwrap();
        assert_eq!(r.vehicle_id, 7);
        assert_eq!(r.global_x, None);
        assert_eq!(r.lane, None);
        assert_eq!(r.location.as_deref(), Some("us-101"));
    }
}
