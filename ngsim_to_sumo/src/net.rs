//! Builds the SUMO network of the US-101 study area from the NGSIM CAD centre
//! lines: plain-XML nodes, edges with the real lane shapes and widths, and
//! connections, then netconvert.
//!
//! Topology (southbound; SUMO lane 0 is the rightmost):
//! `main_in` (5 lanes) -> `weave` (6 lanes: the auxiliary lane, then NGSIM lanes 5..1)
//! -> `main_out` (5 lanes); `on_ramp` (Ventura) -> `weave` lane 0 -> `off_ramp` (Cahuenga).
//! The weaving section is where the auxiliary centre line runs beside lane 5.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use sumo_gail::math;
use sumo_gail::ngsim::cad::{read_centerlines, CadLine};
use sumo_gail::road::Polyline;

/// Where the auxiliary centre line is within this distance of lane 5's, it is
/// the auxiliary lane of the weaving section (the lines run 3.7 m apart there;
/// the ramps diverge from it).
const WEAVE_SPACING: f64 = 4.0;
const MAINLINE_SPEED: f64 = 29.06; // 65 mph
const RAMP_SPEED: f64 = 20.0;

/// NGSIM lane number of each centre line of the drawing.
fn ngsim_lane(name: &str) -> Option<usize> {
    match name {
        "centerline1" => Some(1),
        "centerline2" => Some(2),
        "centerline3" => Some(3),
        "centerline4" => Some(4),
        "centerline5" => Some(5),
        "auxilliary" => Some(6),
        _ => None,
    }
}

struct Lanes {
    /// NGSIM lanes 1..=5, then the auxiliary line, in network metres.
    lines: Vec<Polyline>,
    widths: [f64; 6],
}

fn load(geometry: &Path) -> Result<Lanes> {
    let cad: Vec<CadLine> = read_centerlines(&geometry.join("centerlines101.txt"))?;
    let mut lines: Vec<Option<Polyline>> = vec![None; 6];
    for line in &cad {
        if let Some(k) = ngsim_lane(&line.name) {
            lines[k - 1] = Some(Polyline::new(&line.points()).with_context(|| format!("centre line {}", line.name))?);
        }
    }
    let lines: Vec<Polyline> = lines
        .into_iter()
        .enumerate()
        .map(|(k, l)| l.with_context(|| format!("centerlines101.txt has no centre line for NGSIM lane {}", k + 1)))
        .collect::<Result<_>>()?;
    // Lane widths from the spacing of neighbouring centre lines (median over the line).
    let spacing = |a: &Polyline, b: &Polyline| -> f64 {
        let mut d: Vec<f64> = a.points().iter().map(|p| b.project(p.x, p.y, 0.0).offset.abs()).filter(|d| *d < 5.0).collect();
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let d: Vec<f64> = (0..5).map(|k| spacing(&lines[k], &lines[k + 1])).collect();
    let widths = [d[0], 0.5 * (d[0] + d[1]), 0.5 * (d[1] + d[2]), 0.5 * (d[2] + d[3]), 0.5 * (d[3] + d[4]), d[4]];
    Ok(Lanes { lines, widths })
}

/// Lane shapes keep the CAD points within this distance (Douglas-Peucker):
/// SUMO's moveToXY measures the distance to every shape point of nearby lanes,
/// so the dense CAD sampling (1.5 m) would make every placement slow.
const SIMPLIFY_TOLERANCE: f64 = 0.05;

/// Douglas-Peucker: the fewest points whose polyline stays within `tolerance` of every input point.
fn simplify(points: &[[f64; 2]], tolerance: f64) -> Vec<[f64; 2]> {
    if points.len() < 3 {
        return points.to_vec();
    }
    let (a, b) = (points[0], points[points.len() - 1]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = math::hypot(dx, dy).max(1e-12);
    let (mut worst, mut at) = (0.0, 0);
    for (i, p) in points.iter().enumerate().skip(1).take(points.len() - 2) {
        let d = ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx).abs() / len;
        if d > worst {
            worst = d;
            at = i;
        }
    }
    if worst <= tolerance {
        return vec![a, b];
    }
    let mut left = simplify(&points[..=at], tolerance);
    left.pop();
    left.extend(simplify(&points[at..], tolerance));
    left
}

fn shape(points: &[[f64; 2]]) -> String {
    simplify(points, SIMPLIFY_TOLERANCE)
        .iter().map(|p| format!("{:.3},{:.3}", p[0], p[1])).collect::<Vec<_>>().join(" ")
}

fn mean(points: &[[f64; 2]]) -> [f64; 2] {
    let n = points.len() as f64;
    [points.iter().map(|p| p[0]).sum::<f64>() / n, points.iter().map(|p| p[1]).sum::<f64>() / n]
}

/// A point 1 m beyond the farthest of `ends`, seen from `inner` points of the
/// same lanes, on the mean lateral position.
fn beyond(ends: &[[f64; 2]], inner: &[nalgebra::Vector2<f64>]) -> [f64; 2] {
    let e = mean(ends);
    let i = mean(&inner.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>());
    let (dx, dy) = (e[0] - i[0], e[1] - i[1]);
    let n = math::hypot(dx, dy);
    let (ux, uy) = (dx / n, dy / n);
    let reach = ends.iter().map(|p| (p[0] - e[0]) * ux + (p[1] - e[1]) * uy).fold(f64::NEG_INFINITY, f64::max) + 1.0;
    [e[0] + reach * ux, e[1] + reach * uy]
}

/// Writes us101.nod.xml, us101.edg.xml, us101.con.xml and us101.netccfg into `out`.
pub fn write_plain_xml(geometry: &Path, out: &Path) -> Result<()> {
    let Lanes { lines, widths } = load(geometry)?;
    let aux = &lines[5];
    let lane5 = &lines[4];
    // The weaving section along the auxiliary line.
    let beside: Vec<f64> = aux
        .points()
        .iter()
        .zip(0..)
        .filter(|(p, _)| lane5.project(p.x, p.y, 0.0).offset.abs() <= WEAVE_SPACING)
        .map(|(_, i)| i as f64)
        .collect();
    if beside.len() < 10 {
        bail!("the auxiliary centre line never runs beside lane 5: is this the US-101 drawing?");
    }
    let s_of_vertex = |i: f64| -> f64 {
        let pts = aux.points();
        (0..i as usize).map(|k| (pts[k + 1] - pts[k]).norm()).sum()
    };
    let (aux_merge, aux_diverge) = (s_of_vertex(beside[0]), s_of_vertex(*beside.last().unwrap()));
    // Cross-sections: where each mainline lane passes the auxiliary line's cut points.
    let (merge_pt, _) = aux.point_at(aux_merge);
    let (diverge_pt, _) = aux.point_at(aux_diverge);
    let cut = |l: &Polyline, p: &nalgebra::Vector2<f64>| l.project(p.x, p.y, 0.0).s;

    let mut edges = String::new();
    let mut nodes: Vec<(String, [f64; 2])> = Vec::new();
    let main: Vec<&Polyline> = lines[..5].iter().collect();
    let starts: Vec<[f64; 2]> = main.iter().map(|l| l.slice(0.0, 0.0)[0]).collect();
    let ends: Vec<[f64; 2]> = main.iter().map(|l| *l.slice(l.length(), l.length()).last().unwrap()).collect();
    let merges: Vec<f64> = main.iter().map(|l| cut(l, &merge_pt)).collect();
    let diverges: Vec<f64> = main.iter().map(|l| cut(l, &diverge_pt)).collect();
    let merge_node = mean(&main.iter().zip(&merges).map(|(l, &s)| l.slice(s, s)[0]).chain([[merge_pt.x, merge_pt.y]]).collect::<Vec<_>>());
    let diverge_node =
        mean(&main.iter().zip(&diverges).map(|(l, &s)| l.slice(s, s)[0]).chain([[diverge_pt.x, diverge_pt.y]]).collect::<Vec<_>>());
    // netconvert squares lane ends off on a line across the end node; the CAD
    // lines start and end staggered, so the end nodes sit just beyond every
    // lane's end (lanes get extended straight to them, none is cut short).
    nodes.push(("start".into(), beyond(&starts, &main.iter().map(|l| l.point_at(20.0).0).collect::<Vec<_>>())));
    nodes.push(("merge".into(), merge_node));
    nodes.push(("diverge".into(), diverge_node));
    nodes.push(("end".into(), beyond(&ends, &main.iter().map(|l| l.point_at(l.length() - 20.0).0).collect::<Vec<_>>())));
    nodes.push(("ramp_start".into(), beyond(&[aux.slice(0.0, 0.0)[0]], &[aux.point_at(5.0).0])));
    nodes.push(("ramp_end".into(), beyond(&[*aux.slice(aux.length(), aux.length()).last().unwrap()], &[aux.point_at(aux.length() - 5.0).0])));

    // NGSIM lane k (1 = leftmost) is SUMO index 5 - k on 5-lane edges and 6 - k on the weave.
    let mut edge = |id: &str, from: &str, to: &str, speed: f64, lanes: Vec<(usize, Vec<[f64; 2]>, f64)>| {
        let _ = writeln!(edges, r#"    <edge id="{id}" from="{from}" to="{to}" numLanes="{}" speed="{speed:.2}" priority="{}">"#, lanes.len(), if speed > 25.0 { 3 } else { 1 });
        for (index, pts, width) in lanes {
            let _ = writeln!(edges, r#"        <lane index="{index}" width="{width:.2}" shape="{}"/>"#, shape(&pts));
        }
        let _ = writeln!(edges, "    </edge>");
    };
    let mainline = |from: &[f64], to: &[f64], offset: usize| -> Vec<(usize, Vec<[f64; 2]>, f64)> {
        (0..5).map(|k| (offset + 4 - k, main[k].slice(from[k], to[k]), widths[k])).collect()
    };
    let zeros = vec![0.0; 5];
    let lengths: Vec<f64> = main.iter().map(|l| l.length()).collect();
    edge("main_in", "start", "merge", MAINLINE_SPEED, mainline(&zeros, &merges, 0));
    let mut weave = mainline(&merges, &diverges, 1);
    weave.push((0, aux.slice(aux_merge, aux_diverge), widths[5]));
    weave.sort_by_key(|l| l.0);
    edge("weave", "merge", "diverge", MAINLINE_SPEED, weave);
    edge("main_out", "diverge", "end", MAINLINE_SPEED, mainline(&diverges, &lengths, 0));
    edge("on_ramp", "ramp_start", "merge", RAMP_SPEED, vec![(0, aux.slice(0.0, aux_merge), widths[5])]);
    edge("off_ramp", "diverge", "ramp_end", RAMP_SPEED, vec![(0, aux.slice(aux_diverge, aux.length()), widths[5])]);

    let header = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- generated by `ngsim_to_sumo net` from the NGSIM US-101 CAD centre lines (sumo_nets/us101/geometry); edit the generator, not this file -->\n";
    let mut nod = format!("{header}<nodes>\n");
    for (id, p) in &nodes {
        let kind = if id.starts_with("ramp") || id == "start" || id == "end" { "dead_end" } else { "priority" };
        let _ = writeln!(nod, r#"    <node id="{id}" x="{:.3}" y="{:.3}" type="{kind}"/>"#, p[0], p[1]);
    }
    nod.push_str("</nodes>\n");
    let edg = format!("{header}<edges>\n{edges}</edges>\n");
    let mut con = format!("{header}<connections>\n");
    for k in 0..5 {
        let _ = writeln!(con, r#"    <connection from="main_in" to="weave" fromLane="{k}" toLane="{}"/>"#, k + 1);
        let _ = writeln!(con, r#"    <connection from="weave" to="main_out" fromLane="{}" toLane="{k}"/>"#, k + 1);
    }
    con.push_str("    <connection from=\"on_ramp\" to=\"weave\" fromLane=\"0\" toLane=\"0\"/>\n");
    con.push_str("    <connection from=\"weave\" to=\"off_ramp\" fromLane=\"0\" toLane=\"0\"/>\n");
    con.push_str("</connections>\n");
    let netccfg = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- Regenerate with: make us101-net (ngsim_to_sumo net, then netconvert -c us101.netccfg) -->
<configuration>
    <input>
        <node-files value="us101.nod.xml"/>
        <edge-files value="us101.edg.xml"/>
        <connection-files value="us101.con.xml"/>
    </input>
    <output>
        <output-file value="us101.net.xml"/>
    </output>
    <processing>
        <no-turnarounds value="true"/>
        <offset.disable-normalization value="true"/>
        <geometry.min-radius.fix value="false"/>
        <geometry.remove value="false"/>
    </processing>
    <report>
        <no-warnings value="false"/>
    </report>
</configuration>
"#;
    std::fs::create_dir_all(out)?;
    for (name, text) in [("us101.nod.xml", nod), ("us101.edg.xml", edg), ("us101.con.xml", con), ("us101.netccfg", netccfg.to_string())] {
        std::fs::write(out.join(name), text).with_context(|| format!("writing {}", out.join(name).display()))?;
    }
    Ok(())
}
