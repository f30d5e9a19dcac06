//! A layout as SUMO's plain XML: nodes, edges (with their shapes, per-lane
//! limits and truck bans), the lane-to-lane connections at every mainline
//! node, and the ramps. What netconvert reads (`write`).
use std::fmt::Write as _;

use super::layout::{arc, Element, Layout, Point, RampShape, LANE_WIDTH};
use crate::math;

/// Where a ramp meets the mainline, in which direction, and its edge.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramp {
    pub edge: String,
    /// The mainline section the ramp joins (an on-ramp) or leaves after (an off-ramp).
    pub section: usize,
    pub entry: bool,
    pub element: &'static str,
}

/// The plain XML of a layout, and its ramps.
pub struct Plain {
    pub nodes: String,
    pub edges: String,
    pub connections: String,
    pub ramps: Vec<Ramp>,
}

/// The mainline edge of section `i`.
pub fn mainline(i: usize) -> String {
    format!("m{i}")
}

fn shape_text(points: &[Point]) -> String {
    points.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect::<Vec<_>>().join(" ")
}

/// `p` moved `right` m to the right of `heading`.
fn to_right(p: Point, heading: f64, right: f64) -> Point {
    (p.0 + right * math::sin(heading), p.1 - right * math::cos(heading))
}

/// The lanes of section `a` that go on past its end, and the lanes of the
/// next section `b` they go on in (lane for lane, right to left).
fn through(layout: &Layout, a: usize) -> (Vec<usize>, Vec<usize>) {
    let t = layout.through_lanes(a);
    let from: Vec<usize> = match layout.sections[a].element {
        Element::OnRamp { .. } | Element::OffRamp { .. } | Element::Weave { .. } | Element::LaneDrop => (1..=t).collect(),
        _ => (0..t).collect(),
    };
    let to: Vec<usize> = match layout.sections[a + 1].element {
        Element::OnRamp { .. } | Element::OffRamp { .. } | Element::Weave { .. } | Element::LaneGain => (1..=t).collect(),
        _ => (0..t).collect(),
    };
    (from, to)
}

/// A ramp's lane-centre line, from the mainline outwards: `right` is which
/// side it leaves on, `reverse` that it is walked backwards (an on-ramp).
fn ramp_line(at: Point, heading: f64, shape: RampShape, right: bool, reverse: bool) -> Vec<Point> {
    let walk = if reverse { heading + std::f64::consts::PI } else { heading };
    // turning away from the mainline: to the right going forwards, to the left walking back
    let sign = match (right, reverse) {
        (true, false) | (false, true) => -1.0,
        _ => 1.0,
    };
    let (mut points, end) = arc(at, walk, sign / shape.radius, shape.radius * shape.angle, 5.0);
    let (lead, _) = arc(*points.last().expect("an arc has points"), end, 0.0, shape.lead, 25.0);
    points.extend(lead.into_iter().skip(1));
    if reverse {
        points.reverse();
    }
    points
}

/// The plain XML of `layout`.
pub fn plain(layout: &Layout) -> Plain {
    let (mut nodes, mut edges, mut connections, mut ramps) = (String::new(), String::new(), String::new(), Vec::new());
    let w = LANE_WIDTH;
    let (mut p, mut heading) = ((0.0, 0.0), 0.0);
    let n = layout.sections.len();
    let _ = writeln!(nodes, "    <node id=\"n0\" x=\"0.00\" y=\"0.00\" type=\"priority\"/>");
    for (i, s) in layout.sections.iter().enumerate() {
        let start = (p, heading);
        let (line, end) = arc(p, heading, s.curvature, s.length, 10.0);
        p = *line.last().expect("an arc has points");
        heading = end;
        let _ = writeln!(nodes, "    <node id=\"n{}\" x=\"{:.2}\" y=\"{:.2}\" type=\"priority\"/>", i + 1, p.0, p.1);
        // a lane added on the left moves the edge's left border out by a lane
        let shape = if s.curvature == 0.0 && s.left_shift == 0 { String::new() } else { format!(" shape=\"{}\"", shape_text(&shifted(&line, start.1, s.curvature, s.length, s.left_shift))) };
        let _ = writeln!(edges, "    <edge id=\"{}\" from=\"n{i}\" to=\"n{}\" numLanes=\"{}\" speed=\"{:.2}\" width=\"{w}\"{shape}>", mainline(i), i + 1, s.lanes, s.speed);
        if let Some(v) = s.right_lane_speed {
            let _ = writeln!(edges, "        <lane index=\"0\" speed=\"{v:.2}\"/>");
        }
        if s.no_trucks_left {
            let _ = writeln!(edges, "        <lane index=\"{}\" disallow=\"truck\"/>", s.lanes - 1);
        }
        let _ = writeln!(edges, "    </edge>");
        // the right-hand lane's centre at a node, for a section of `lanes` shifted by `shift`
        let centre = |q: Point, h: f64, lanes: usize, shift: usize, lane: usize| to_right(q, h, (lanes - lane) as f64 * w - 0.5 * w - shift as f64 * w);
        // an on-ramp joins this section's lane 0 at its start
        if let Element::OnRamp { ramp } | Element::Weave { on: ramp, .. } = s.element {
            let line = ramp_line(centre(start.0, start.1, s.lanes, 0, 0), start.1, ramp, true, true);
            let (first, id) = (line[0], format!("r{i}"));
            let _ = writeln!(nodes, "    <node id=\"{id}_start\" x=\"{:.2}\" y=\"{:.2}\" type=\"priority\"/>", first.0, first.1);
            let _ = writeln!(edges, "    <edge id=\"{id}\" from=\"{id}_start\" to=\"n{i}\" numLanes=\"1\" speed=\"{:.2}\" width=\"{w}\" spreadType=\"center\" shape=\"{}\"/>", ramp.speed(), shape_text(&line));
            let _ = writeln!(connections, "    <connection from=\"{id}\" to=\"{}\" fromLane=\"0\" toLane=\"0\"/>", mainline(i));
            ramps.push(Ramp { edge: id, section: i, entry: true, element: s.element.name() });
        }
        // an off-ramp leaves at this section's end
        let exit = match s.element {
            Element::OffRamp { ramp } | Element::TaperExit { ramp } | Element::Weave { off: ramp, .. } => Some((ramp, 0, true)),
            Element::LeftExit { ramp } => Some((ramp, s.lanes - 1, false)),
            _ => None,
        };
        if let Some((ramp, lane, right)) = exit {
            let line = ramp_line(centre(p, heading, s.lanes, s.left_shift, lane), heading, ramp, right, false);
            let (last, id) = (*line.last().expect("a ramp has points"), format!("x{i}"));
            let _ = writeln!(nodes, "    <node id=\"{id}_end\" x=\"{:.2}\" y=\"{:.2}\" type=\"priority\"/>", last.0, last.1);
            let _ = writeln!(edges, "    <edge id=\"{id}\" from=\"n{}\" to=\"{id}_end\" numLanes=\"1\" speed=\"{:.2}\" width=\"{w}\" spreadType=\"center\" shape=\"{}\"/>", i + 1, ramp.speed(), shape_text(&line));
            let _ = writeln!(connections, "    <connection from=\"{}\" to=\"{id}\" fromLane=\"{lane}\" toLane=\"0\"/>", mainline(i));
            ramps.push(Ramp { edge: id, section: i, entry: false, element: s.element.name() });
        }
        if i + 1 < n {
            let (from, to) = through(layout, i);
            for (a, b) in from.iter().zip(&to) {
                let _ = writeln!(connections, "    <connection from=\"{}\" to=\"{}\" fromLane=\"{a}\" toLane=\"{b}\"/>", mainline(i), mainline(i + 1));
            }
            if matches!(layout.sections[i + 1].element, Element::LaneGain) {
                // the rightmost lane splits in two
                let _ = writeln!(connections, "    <connection from=\"{}\" to=\"{}\" fromLane=\"{}\" toLane=\"0\"/>", mainline(i), mainline(i + 1), from[0]);
            }
        }
    }
    Plain { nodes: wrap("nodes", &nodes), edges: wrap("edges", &edges), connections: wrap("connections", &connections), ramps }
}

/// A section's line moved left by `shift` lanes, each point along the
/// normal of the heading there (a curve's normal turns with it).
fn shifted(line: &[Point], heading: f64, curvature: f64, length: f64, shift: usize) -> Vec<Point> {
    let last = (line.len() - 1).max(1) as f64;
    line.iter().enumerate().map(|(k, &q)| to_right(q, heading + curvature * length * k as f64 / last, -(shift as f64) * LANE_WIDTH)).collect()
}

fn wrap(tag: &str, body: &str) -> String {
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- made by sumo-gail nets random -->\n<{tag}>\n{body}</{tag}>\n")
}
