//! The NGSIM US-101 CAD geometry (lane centre lines and road boundaries, CA
//! State Plane feet) and the one transform from its frame, which is also the
//! frame of NGSIM's Global_X / Global_Y, to network metres.
use std::path::Path;

use super::NgsimError;

/// Feet to metres.
pub const FOOT: f64 = 0.3048;

/// The State Plane point (feet) that becomes the network origin. Network
/// coordinates are `((X - 6451000) * 0.3048, (Y - 1871700) * 0.3048)` metres:
/// a pure shift and scale, no rotation, so a real NGSIM row lands on its lane.
pub const ORIGIN_FT: (f64, f64) = (6_451_000.0, 1_871_700.0);

/// NGSIM Global_X / Global_Y (feet) -> network metres.
pub fn to_network(x_ft: f64, y_ft: f64) -> (f64, f64) {
    ((x_ft - ORIGIN_FT.0) * FOOT, (y_ft - ORIGIN_FT.1) * FOOT)
}

/// Network metres -> NGSIM Global_X / Global_Y (feet).
pub fn from_network(x: f64, y: f64) -> (f64, f64) {
    (x / FOOT + ORIGIN_FT.0, y / FOOT + ORIGIN_FT.1)
}

/// A named polyline of the drawing, in feet.
#[derive(Debug, Clone, PartialEq)]
pub struct CadLine {
    pub name: String,
    pub points_ft: Vec<[f64; 2]>,
}

impl CadLine {
    /// The points in network metres.
    pub fn points(&self) -> Vec<[f64; 2]> {
        self.points_ft.iter().map(|p| {
            let (x, y) = to_network(p[0], p[1]);
            [x, y]
        }).collect()
    }
}

/// Reads `centerlines101.txt`: `CENTERLINES`, a count, then per line
/// `CENTERLINE`, an optional name, the point count and `x y` rows.
pub fn read_centerlines(path: &Path) -> Result<Vec<CadLine>, NgsimError> {
    read_lines(path, "CENTERLINES", |tag| tag == "CENTERLINE")
}

/// Reads `boundaries101.txt`: `BOUNDARIES`, a count, then `BOUNDARY k`, the point count and `x y` rows.
pub fn read_boundaries(path: &Path) -> Result<Vec<CadLine>, NgsimError> {
    read_lines(path, "BOUNDARIES", |tag| tag.starts_with("BOUNDARY"))
}

fn read_lines(path: &Path, header: &str, is_entry: impl Fn(&str) -> bool) -> Result<Vec<CadLine>, NgsimError> {
    let text = std::fs::read_to_string(path).map_err(|e| NgsimError::io(path, e))?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    let bad = |line: usize, message: String| NgsimError::Malformed { file: path.to_path_buf(), line, message };
    let mut next = |what: &str| lines.next().ok_or_else(|| bad(0, format!("file ends where {what} was expected")));
    let (n, first) = next("the header")?;
    if first != header {
        return Err(bad(n, format!("expected '{header}', found '{first}'")));
    }
    let (n, count) = next("the line count")?;
    let count: usize = count.parse().map_err(|_| bad(n, format!("'{count}' is not a count")))?;
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let (n, tag) = next("an entry")?;
        if !is_entry(tag) {
            return Err(bad(n, format!("expected an entry, found '{tag}'")));
        }
        // A centre line may carry a name before its point count (one does not);
        // a boundary is named by its tag line ("BOUNDARY 3").
        let unnamed = if tag.contains(' ') { tag.to_string() } else { format!("unnamed{k}") };
        let (_, t) = next("a point count")?;
        let (name, points) = match t.parse::<usize>() {
            Ok(c) => (unnamed, c),
            Err(_) => {
                let (n2, c) = next("a point count")?;
                (t.to_string(), c.parse().map_err(|_| bad(n2, format!("'{c}' is not a point count")))?)
            }
        };
        let mut pts = Vec::with_capacity(points);
        for _ in 0..points {
            let (n, row) = next("a point")?;
            let xy: Vec<f64> = row.split_whitespace().map(|v| v.parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad(n, format!("'{row}' is not an x y pair")))?;
            if xy.len() != 2 {
                return Err(bad(n, format!("'{row}' is not an x y pair")));
            }
            pts.push([xy[0], xy[1]]);
        }
        out.push(CadLine { name, points_ft: pts });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_round_trips_and_scales() {
        let (x, y) = to_network(6_451_100.0, 1_871_800.0);
        assert!((x - 30.48).abs() < 1e-9 && (y - 30.48).abs() < 1e-9);
        let (a, b) = from_network(x, y);
        assert!((a - 6_451_100.0).abs() < 1e-6 && (b - 1_871_800.0).abs() < 1e-6);
    }

    #[test]
    fn reads_the_committed_geometry() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/us101/geometry");
        let lines = read_centerlines(&dir.join("centerlines101.txt")).unwrap();
        let names: Vec<&str> = lines.iter().map(|l| l.name.as_str()).collect();
        for n in ["centerline1", "centerline2", "centerline3", "centerline4", "centerline5", "auxilliary"] {
            assert!(names.contains(&n), "{names:?}");
        }
        assert!(lines.iter().all(|l| l.points_ft.len() > 200));
        let boundaries = read_boundaries(&dir.join("boundaries101.txt")).unwrap();
        assert_eq!(boundaries.len(), 12);
    }

    #[test]
    fn malformed_geometry_names_file_and_line() {
        let dir = std::env::temp_dir().join(format!("sg-cad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.txt");
        std::fs::write(&path, "CENTERLINES\n1\nCENTERLINE\nx\n2\n1.0 2.0\n1.0 oops\n").unwrap();
        let err = read_centerlines(&path).unwrap_err().to_string();
        assert!(err.contains("bad.txt") && err.contains("line 7"), "{err}");
    }
}
