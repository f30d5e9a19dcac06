//! Road geometry: lanes, their centre lines and links, Frenet projection,
//! distances to lane markers and road edges. Pure Rust, no SUMO calls: the
//! network is built from plain lane descriptions (which the environment reads
//! from SUMO once per network), so all of it is testable on its own.

use std::collections::HashMap;
use std::f64::consts::PI;

mod polyline;
pub use crate::angle::wrap_angle;
pub use polyline::{FrenetPose, Polyline};

use crate::math;

#[derive(Debug, thiserror::Error)]
pub enum RoadError {
    #[error("bad lane shape: {0}")]
    BadShape(String),
    #[error("lane '{lane}': {message}")]
    BadLane { lane: String, message: String },
    #[error("unknown lane id '{0}'")]
    UnknownLane(String),
}

pub type LaneIndex = usize;

/// A lane as described by whoever built the network (SUMO, a test).
#[derive(Debug, Clone, PartialEq)]
pub struct LaneSpec {
    pub id: String,
    pub edge: String,
    /// 0 = rightmost lane of its edge.
    pub index_in_edge: usize,
    pub width: f64,
    /// The simulator's nominal length, which may differ from the shape's
    /// (SUMO gives all lanes of an edge one length, even in a bend, and
    /// measures lane positions in it).
    pub length: f64,
    pub max_speed: f64,
    /// A junction-internal lane.
    pub internal: bool,
    /// Its end is an urban junction (a traffic light, right before left, a
    /// stop), where a highway driver hands over.
    pub urban: bool,
    pub shape: Vec<[f64; 2]>,
    /// Indices (into the spec list) of the lanes this one leads into.
    pub successors: Vec<LaneIndex>,
}

#[derive(Debug, Clone)]
pub struct Lane {
    pub id: String,
    pub edge: usize,
    pub index_in_edge: usize,
    pub width: f64,
    /// The simulator's nominal length (see `LaneSpec::length`).
    pub nominal_length: f64,
    pub max_speed: f64,
    pub internal: bool,
    /// See `LaneSpec::urban`.
    pub urban: bool,
    pub centre: Polyline,
    pub successors: Vec<LaneIndex>,
    pub predecessors: Vec<LaneIndex>,
    /// Neighbours in the same edge.
    pub left: Option<LaneIndex>,
    pub right: Option<LaneIndex>,
    /// Total width of the lanes of the same edge to the left / right of this one:
    /// the road edges are that far beyond this lane's markers.
    pub width_left: f64,
    pub width_right: f64,
}

impl Lane {
    /// SUMO's lane position of arc length `s` along the drawn centre line:
    /// SUMO scales positions to the lane's nominal length.
    pub fn sumo_position(&self, s: f64) -> f64 {
        (s * self.nominal_length / self.centre.length()).clamp(0.0, self.nominal_length)
    }
}

#[derive(Debug, Clone)]
pub struct Edge {
    pub id: String,
    /// Lanes by index in the edge, rightmost first.
    pub lanes: Vec<LaneIndex>,
}

/// A pose located on a lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LanePosition {
    pub lane: LaneIndex,
    pub frenet: FrenetPose,
}

/// Distances from a vehicle centre to the lines around it; negative when the
/// centre is beyond the line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralClearance {
    pub marker_left: f64,
    pub marker_right: f64,
    pub road_left: f64,
    pub road_right: f64,
}

/// The road network: every lane with its geometry and links, plus a grid over
/// lane segments so that a pose can be located without a hint.
#[derive(Debug, Clone)]
pub struct RoadNetwork {
    lanes: Vec<Lane>,
    edges: Vec<Edge>,
    by_id: HashMap<String, LaneIndex>,
    grid: SegmentGrid,
}

/// Poses farther than this from every lane centre are off the network.
const MAX_LOCATE_DISTANCE: f64 = 15.0;

impl RoadNetwork {
    pub fn new(specs: &[LaneSpec]) -> Result<RoadNetwork, RoadError> {
        let mut lanes = Vec::with_capacity(specs.len());
        let mut edge_of: HashMap<&str, usize> = HashMap::new();
        let mut edges: Vec<Edge> = Vec::new();
        for (i, spec) in specs.iter().enumerate() {
            let centre = match Polyline::new(&spec.shape) {
                Ok(c) => c,
                // SUMO gives zero-length junction lanes where edges meet head on.
                Err(_) if spec.internal && !spec.shape.is_empty() => degenerate_lane(specs, i),
                Err(e) => return Err(RoadError::BadLane { lane: spec.id.clone(), message: e.to_string() }),
            };
            if !(spec.width > 0.0) {
                return Err(RoadError::BadLane { lane: spec.id.clone(), message: format!("width {} is not positive", spec.width) });
            }
            if let Some(&bad) = spec.successors.iter().find(|&&s| s >= specs.len()) {
                return Err(RoadError::BadLane { lane: spec.id.clone(), message: format!("successor index {bad} out of range") });
            }
            let edge = *edge_of.entry(spec.edge.as_str()).or_insert_with(|| {
                edges.push(Edge { id: spec.edge.clone(), lanes: Vec::new() });
                edges.len() - 1
            });
            edges[edge].lanes.push(lanes.len());
            lanes.push(Lane {
                id: spec.id.clone(),
                edge,
                index_in_edge: spec.index_in_edge,
                width: spec.width,
                nominal_length: spec.length,
                max_speed: spec.max_speed,
                internal: spec.internal,
                urban: spec.urban,
                centre,
                successors: spec.successors.clone(),
                predecessors: Vec::new(),
                left: None,
                right: None,
                width_left: 0.0,
                width_right: 0.0,
            });
        }
        for i in 0..lanes.len() {
            for s in lanes[i].successors.clone() {
                lanes[s].predecessors.push(i);
            }
        }
        for edge in &mut edges {
            edge.lanes.sort_by_key(|&l| lanes[l].index_in_edge);
            let widths: Vec<f64> = edge.lanes.iter().map(|&l| lanes[l].width).collect();
            for (k, &l) in edge.lanes.iter().enumerate() {
                lanes[l].right = k.checked_sub(1).map(|j| edge.lanes[j]);
                lanes[l].left = edge.lanes.get(k + 1).copied();
                lanes[l].width_right = widths[..k].iter().sum();
                lanes[l].width_left = widths[k + 1..].iter().sum();
            }
        }
        let by_id = lanes.iter().enumerate().map(|(i, l)| (l.id.clone(), i)).collect();
        let grid = SegmentGrid::new(&lanes);
        Ok(RoadNetwork { lanes, edges, by_id, grid })
    }

    pub fn lanes(&self) -> &[Lane] {
        &self.lanes
    }

    pub fn lane(&self, i: LaneIndex) -> &Lane {
        &self.lanes[i]
    }

    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// How many edges at the start of `route` a vehicle can drive in order:
    /// each next edge is reached from a lane of the one before through lane
    /// successors (and junction-internal lanes only). A route from a log of
    /// where a car was seen can break where a car was seen on a wrong edge for
    /// a frame (near a diverge); SUMO refuses such a route whole.
    pub fn drivable_prefix(&self, route: &[String]) -> usize {
        let edge = |id: &str| self.edges.iter().position(|e| e.id == id);
        let Some(mut from) = route.first().and_then(|id| edge(id)) else { return 0 };
        for (k, next) in route.iter().enumerate().skip(1) {
            match edge(next) {
                Some(to) if self.edge_leads_to(from, to) => from = to,
                _ => return k,
            }
        }
        route.len()
    }

    /// A lane of edge `from` leads to a lane of edge `to`, directly or through junction lanes.
    fn edge_leads_to(&self, from: usize, to: usize) -> bool {
        let mut stack: Vec<LaneIndex> = self.edges[from].lanes.iter().flat_map(|&l| self.lanes[l].successors.iter().copied()).collect();
        let mut seen = std::collections::HashSet::new();
        while let Some(l) = stack.pop() {
            if !seen.insert(l) {
                continue;
            }
            let lane = &self.lanes[l];
            if lane.edge == to {
                return true;
            }
            if lane.internal {
                stack.extend(lane.successors.iter().copied());
            }
        }
        false
    }

    pub fn lane_index(&self, id: &str) -> Result<LaneIndex, RoadError> {
        self.by_id.get(id).copied().ok_or_else(|| RoadError::UnknownLane(id.to_string()))
    }

    /// Projects a pose onto one given lane.
    pub fn project_on(&self, lane: LaneIndex, x: f64, y: f64, heading: f64) -> LanePosition {
        LanePosition { lane, frenet: self.lanes[lane].centre.project(x, y, heading) }
    }

    /// Locates a pose on the lane that carries it: the hint (SUMO's lane, say)
    /// and its neighbours and links are tried first, then every lane near the
    /// point. None when no lane centre is within reach (off the network).
    pub fn locate(&self, x: f64, y: f64, heading: f64, hint: Option<LaneIndex>) -> Option<LanePosition> {
        let mut best: Option<(f64, LanePosition)> = None;
        // candidates ranked without their curvature; the winner gets it
        let with_curvature = |mut pos: LanePosition| {
            pos.frenet.curvature = self.lanes[pos.lane].centre.curvature_at(pos.frenet.s);
            pos
        };
        let consider = |lane: LaneIndex, best: &mut Option<(f64, LanePosition)>| {
            let pos = LanePosition { lane, frenet: self.lanes[lane].centre.project_flat(x, y, heading) };
            let score = self.fit_score(&pos);
            if best.as_ref().map_or(true, |(b, _)| score < *b) {
                *best = Some((score, pos));
            }
        };
        if let Some(h) = hint.filter(|&h| h < self.lanes.len()) {
            let l = &self.lanes[h];
            consider(h, &mut best);
            for n in l.left.iter().chain(l.right.iter()).chain(&l.successors).chain(&l.predecessors) {
                consider(*n, &mut best);
            }
            if let Some((score, pos)) = best {
                // Inside one of those lanes: done.
                if score <= 0.5 * self.lanes[pos.lane].width {
                    return Some(with_curvature(pos));
                }
            }
        }
        for lane in self.grid.lanes_near(x, y) {
            consider(lane, &mut best);
        }
        best.filter(|(score, _)| *score <= MAX_LOCATE_DISTANCE).map(|(_, p)| with_curvature(p))
    }

    /// Whether a lane ends while another lane of its edge goes on (a dropped
    /// lane, an acceleration lane): its end is not the network's.
    pub fn is_dropped(&self, lane: LaneIndex) -> bool {
        let l = &self.lanes[lane];
        l.successors.is_empty() && self.edges[l.edge].lanes.iter().any(|&o| !self.lanes[o].successors.is_empty())
    }

    /// Every lane that carries the pose within `within` metres (how well:
    /// `fit_score`), best first: where lanes overlap (a diverge, a merge)
    /// there are several.
    pub fn lanes_at(&self, x: f64, y: f64, heading: f64, within: f64) -> Vec<LanePosition> {
        let mut found: Vec<(f64, LanePosition)> =
            self.grid.lanes_near(x, y).map(|l| self.project_on(l, x, y, heading)).map(|p| (self.fit_score(&p), p)).filter(|(score, _)| *score <= within).collect();
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.lane.cmp(&b.1.lane)));
        found.dedup_by_key(|(_, p)| p.lane);
        found.into_iter().map(|(_, p)| p).collect()
    }

    /// How badly a lane fits a projected pose: the lateral distance plus how
    /// far beyond the lane's ends it lies, and a large penalty for driving
    /// against the lane's direction.
    fn fit_score(&self, pos: &LanePosition) -> f64 {
        let len = self.lanes[pos.lane].centre.length();
        let beyond = (-pos.frenet.s).max(pos.frenet.s - len).max(0.0);
        let against = if pos.frenet.heading.abs() > 0.5 * PI { 100.0 } else { 0.0 };
        pos.frenet.offset.abs() + beyond + against
    }

    /// Distances to the lane markers and to the road edges of the located lane's edge.
    pub fn clearance(&self, pos: &LanePosition) -> LateralClearance {
        let lane = &self.lanes[pos.lane];
        let half = 0.5 * lane.width;
        let marker_left = half - pos.frenet.offset;
        let marker_right = half + pos.frenet.offset;
        LateralClearance {
            marker_left,
            marker_right,
            road_left: marker_left + lane.width_left,
            road_right: marker_right + lane.width_right,
        }
    }
}

/// A 1 cm centre line at the point of a zero-length junction lane, pointing
/// the way its successor (or predecessor) goes, so that links stay intact.
fn degenerate_lane(specs: &[LaneSpec], i: usize) -> Polyline {
    let p = specs[i].shape[0];
    let direction_of = |shape: &[[f64; 2]], at_start: bool| -> Option<f64> {
        let line = Polyline::new(shape).ok()?;
        let (_, heading) = line.point_at(if at_start { 0.0 } else { line.length() });
        Some(heading)
    };
    let heading = specs[i]
        .successors
        .iter()
        .find_map(|&s| direction_of(&specs[s].shape, true))
        .or_else(|| specs.iter().filter(|o| o.successors.contains(&i)).find_map(|o| direction_of(&o.shape, false)))
        .unwrap_or(0.0);
    Polyline::new(&[p, [p[0] + 0.01 * math::cos(heading), p[1] + 0.01 * math::sin(heading)]]).expect("two distinct points")
}

/// A uniform grid over lane segments (each segment is entered in every cell its
/// padded bounding box touches), used to find lanes near a point.
#[derive(Debug, Clone)]
struct SegmentGrid {
    origin: (f64, f64),
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<LaneIndex>>,
}

impl SegmentGrid {
    const CELL: f64 = 25.0;
    const PAD: f64 = MAX_LOCATE_DISTANCE;

    fn new(lanes: &[Lane]) -> SegmentGrid {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for l in lanes {
            for p in l.centre.points() {
                x0 = x0.min(p.x);
                y0 = y0.min(p.y);
                x1 = x1.max(p.x);
                y1 = y1.max(p.y);
            }
        }
        if !x0.is_finite() {
            return SegmentGrid { origin: (0.0, 0.0), cell: Self::CELL, cols: 0, rows: 0, cells: Vec::new() };
        }
        let origin = (x0 - Self::PAD, y0 - Self::PAD);
        let cols = (((x1 - x0) + 2.0 * Self::PAD) / Self::CELL).floor() as usize + 1;
        let rows = (((y1 - y0) + 2.0 * Self::PAD) / Self::CELL).floor() as usize + 1;
        let mut grid = SegmentGrid { origin, cell: Self::CELL, cols, rows, cells: vec![Vec::new(); cols * rows] };
        for (i, l) in lanes.iter().enumerate() {
            for k in 0..l.centre.segment_count() {
                let (a, b) = l.centre.segment(k);
                let (cx0, cy0) = grid.cell_of(a.x.min(b.x) - Self::PAD, a.y.min(b.y) - Self::PAD);
                let (cx1, cy1) = grid.cell_of(a.x.max(b.x) + Self::PAD, a.y.max(b.y) + Self::PAD);
                for cy in cy0..=cy1 {
                    for cx in cx0..=cx1 {
                        let cell = &mut grid.cells[cy * cols + cx];
                        if cell.last() != Some(&i) {
                            cell.push(i);
                        }
                    }
                }
            }
        }
        for c in &mut grid.cells {
            c.sort_unstable();
            c.dedup();
        }
        grid
    }

    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.origin.0) / self.cell).floor().clamp(0.0, (self.cols.max(1) - 1) as f64) as usize;
        let cy = ((y - self.origin.1) / self.cell).floor().clamp(0.0, (self.rows.max(1) - 1) as f64) as usize;
        (cx, cy)
    }

    fn lanes_near(&self, x: f64, y: f64) -> impl Iterator<Item = LaneIndex> + '_ {
        let inside = self.cols > 0
            && x >= self.origin.0
            && y >= self.origin.1
            && x < self.origin.0 + self.cols as f64 * self.cell
            && y < self.origin.1 + self.rows as f64 * self.cell;
        let cell: &[LaneIndex] = if inside {
            let (cx, cy) = self.cell_of(x, y);
            &self.cells[cy * self.cols + cx]
        } else {
            &[]
        };
        cell.iter().copied()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A straight 3.5 m lane along +x at height y, from x0 to x1.
    pub fn straight(id: &str, edge: &str, index: usize, y: f64, x0: f64, x1: f64, successors: Vec<usize>) -> LaneSpec {
        LaneSpec {
            id: id.into(),
            edge: edge.into(),
            index_in_edge: index,
            width: 3.5,
            length: (x1 - x0).abs(),
            max_speed: 30.0,
            internal: false,
            urban: false,
            shape: vec![[x0, y], [x1, y]],
            successors,
        }
    }

    #[test]
    fn a_route_is_drivable_up_to_its_first_missing_connection() {
        // a -> (junction lane j) -> b, and c unconnected
        let mut j = straight(":j_0", ":j", 0, 0.0, 100.0, 101.0, vec![2]);
        j.internal = true;
        let net = RoadNetwork::new(&[straight("a_0", "a", 0, 0.0, 0.0, 100.0, vec![1]), j, straight("b_0", "b", 0, 0.0, 101.0, 200.0, vec![]), straight("c_0", "c", 0, 50.0, 0.0, 100.0, vec![])]).unwrap();
        let route = |r: &[&str]| net.drivable_prefix(&r.iter().map(|e| e.to_string()).collect::<Vec<_>>());
        assert_eq!(route(&["a", "b"]), 2, "through the junction lane");
        assert_eq!(route(&["a", "b", "c"]), 2, "no connection from b to c");
        assert_eq!(route(&["a", "c", "b"]), 1);
        assert_eq!(route(&["b", "a"]), 1, "not backwards");
        assert_eq!(route(&["x"]), 0, "an unknown first edge");
    }

    /// Two edges of two lanes each, end to end: a_0/a_1 then b_0/b_1.
    fn two_edges() -> RoadNetwork {
        RoadNetwork::new(&[
            straight("a_0", "a", 0, 0.0, 0.0, 100.0, vec![2]),
            straight("a_1", "a", 1, 3.5, 0.0, 100.0, vec![3]),
            straight("b_0", "b", 0, 0.0, 100.0, 200.0, vec![]),
            straight("b_1", "b", 1, 3.5, 100.0, 200.0, vec![]),
        ])
        .unwrap()
    }

    #[test]
    fn links_and_neighbours() {
        let net = two_edges();
        assert_eq!(net.lane(0).left, Some(1));
        assert_eq!(net.lane(1).right, Some(0));
        assert_eq!(net.lane(2).predecessors, vec![0]);
        assert_eq!(net.lane_index("b_1").unwrap(), 3);
        assert!(matches!(net.lane_index("nope"), Err(RoadError::UnknownLane(id)) if id == "nope"));
    }

    #[test]
    fn clearance_to_markers_and_road_edges() {
        let net = two_edges();
        // 0.5 m left of the centre of the right lane
        let pos = net.locate(50.0, 0.5, 0.0, None).unwrap();
        assert_eq!(pos.lane, 0);
        let c = net.clearance(&pos);
        assert_abs_diff_eq!(c.marker_left, 1.25, epsilon = 1e-12);
        assert_abs_diff_eq!(c.marker_right, 2.25, epsilon = 1e-12);
        assert_abs_diff_eq!(c.road_left, 1.25 + 3.5, epsilon = 1e-12);
        assert_abs_diff_eq!(c.road_right, 2.25, epsilon = 1e-12);
        // 2.0 m right of the right lane's centre: past the right road edge by 0.25 m
        let pos = net.locate(50.0, -2.0, 0.0, Some(0)).unwrap();
        assert_abs_diff_eq!(net.clearance(&pos).road_right, -0.25, epsilon = 1e-12);
    }

    #[test]
    fn locate_follows_links_and_neighbours() {
        let net = two_edges();
        // hinted on a_0 but already past its end, in the left lane of edge b
        let pos = net.locate(120.0, 3.4, 0.0, Some(0)).unwrap();
        assert_eq!(net.lane(pos.lane).id, "b_1");
        assert_abs_diff_eq!(pos.frenet.s, 20.0, epsilon = 1e-12);
        assert_abs_diff_eq!(pos.frenet.offset, -0.1, epsilon = 1e-12);
        // far from every lane: off the network
        assert!(net.locate(50.0, 60.0, 0.0, None).is_none());
        assert!(net.locate(5000.0, 0.0, 0.0, None).is_none());
    }

    /// Candidates are ranked without their curvature: the winner still gets
    /// the whole projection, on a bend too, hinted or not.
    #[test]
    fn locate_gives_the_whole_projection_of_the_lane_it_picks() {
        let mut bend = straight("a_0", "a", 0, 0.0, 0.0, 100.0, vec![]);
        bend.shape = (0..=20).map(|k| {
            let a = k as f64 * 0.05;
            [50.0 * math::sin(a), 50.0 - 50.0 * math::cos(a)]
        }).collect();
        let mut inner = bend.clone();
        inner.id = "a_1".into();
        inner.index_in_edge = 1;
        inner.shape = (0..=20).map(|k| {
            let a = k as f64 * 0.05;
            [46.5 * math::sin(a), 50.0 - 46.5 * math::cos(a)]
        }).collect();
        let net = RoadNetwork::new(&[bend, inner]).unwrap();
        for (x, y, hint) in [(20.0, 4.5, None), (30.0, 9.0, Some(0)), (30.0, 11.5, Some(0)), (40.0, 16.0, Some(1))] {
            let p = net.locate(x, y, 0.3, hint).unwrap();
            assert_eq!(p, net.project_on(p.lane, x, y, 0.3), "({x}, {y})");
            assert!(p.frenet.curvature > 0.01, "a left-hand bend: {}", p.frenet.curvature);
        }
    }

    #[test]
    fn zero_length_junction_lanes_take_their_successors_direction() {
        let mut junction = straight(":j_0", ":j", 0, 0.0, 100.0, 100.0, vec![1]);
        junction.internal = true;
        let net = RoadNetwork::new(&[junction, straight("b_0", "b", 0, 0.0, 100.0, 200.0, vec![]), straight("c_0", "c", 0, 0.0, 0.0, 100.0, vec![0])]).unwrap();
        let (_, heading) = net.lane(0).centre.point_at(0.0);
        assert_abs_diff_eq!(heading, 0.0, epsilon = 1e-12);
        assert_eq!(net.lane(2).successors, vec![0]);
    }

    #[test]
    fn bad_specs_are_refused_with_the_lane_id() {
        let mut bad = straight("x_0", "x", 0, 0.0, 0.0, 10.0, vec![7]);
        let err = RoadNetwork::new(&[bad.clone()]).unwrap_err().to_string();
        assert!(err.contains("x_0") && err.contains("successor"), "{err}");
        bad.successors.clear();
        bad.width = 0.0;
        assert!(RoadNetwork::new(&[bad]).unwrap_err().to_string().contains("x_0"));
    }
}
