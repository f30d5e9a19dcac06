//! A snapshot of every vehicle at one instant, located on the road, with the
//! indices feature extraction needs: a uniform grid for "who is near" and the
//! vehicles of each lane sorted along it for "who is ahead". Pure data: built
//! from plain vehicle states, no SUMO calls.

use rayon::prelude::*;

use crate::math;
use crate::road::{LaneIndex, LanePosition, RoadNetwork};

/// A vehicle's identity within one simulation (the SUMO handle's number).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VehicleKey(pub i32);

/// A vehicle's state as the scene receives it (centre pose, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    pub key: VehicleKey,
    pub x: f64,
    pub y: f64,
    /// Radians counter-clockwise from +x.
    pub heading: f64,
    pub speed: f64,
    pub accel: f64,
    pub length: f64,
    pub width: f64,
    /// The lane the simulator puts the vehicle on, a hint for locating it.
    pub lane_hint: Option<LaneIndex>,
    /// The lane change its turn signal shows: +1 left, -1 right, 0 none.
    pub blinker: i8,
    /// Driven by SUMO's own models (not controlled, not placed): a driver
    /// that changes lanes within one step.
    pub sumo_driven: bool,
}

impl VehicleState {
    /// Half the diagonal of the bounding box: the radius of its bounding circle.
    pub fn radius(&self) -> f64 {
        0.5 * math::hypot(self.length, self.width)
    }
}

/// A vehicle's oriented bounding box and velocity with the trigonometry done
/// once per scene (lidar and collision tests read it many times).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    pub x: f64,
    pub y: f64,
    pub cos: f64,
    pub sin: f64,
    pub half_length: f64,
    pub half_width: f64,
    /// Radius of the bounding circle.
    pub radius: f64,
    pub vx: f64,
    pub vy: f64,
    /// Located on a normal (not a junction's internal) lane: see `on_one_level`.
    pub on_normal_lane: bool,
}

/// cos 45 degrees: two normal lanes crossing at a wider angle are on two
/// levels (a motorway crosses another road only on a bridge; an at-grade
/// crossing is a junction, whose lanes are internal ones).
const CROSSING_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl Footprint {
    pub fn of(s: &VehicleState) -> Footprint {
        let (sin, cos) = math::sin_cos(s.heading);
        Footprint {
            x: s.x,
            y: s.y,
            cos,
            sin,
            half_length: 0.5 * s.length,
            half_width: 0.5 * s.width,
            radius: s.radius(),
            vx: s.speed * cos,
            vy: s.speed * sin,
            on_normal_lane: false,
        }
    }

    /// Whether this vehicle and `other` can touch: not when both are on
    /// normal lanes crossing at more than 45 degrees, as a ramp's lead on its
    /// bridge over the motorway (the network is drawn flat; their boxes
    /// overlap on the map, not on the road). Neither sees the other then.
    pub fn on_one_level(&self, other: &Footprint) -> bool {
        !(self.on_normal_lane && other.on_normal_lane && self.cos * other.cos + self.sin * other.sin < CROSSING_COS)
    }
}

/// One vehicle in the scene: its state and where it is on the road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneVehicle {
    pub state: VehicleState,
    pub position: Option<LanePosition>,
}

/// The vehicle ahead of another along its lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leader {
    pub index: usize,
    /// Centre-to-centre distance along the lanes.
    pub distance: f64,
    /// Bumper-to-bumper gap (distance minus the two half lengths).
    pub gap: f64,
}

#[derive(Debug, Clone)]
pub struct Scene {
    pub time: f64,
    vehicles: Vec<SceneVehicle>,
    footprints: Vec<Footprint>,
    grid: VehicleGrid,
    /// (lane, s, vehicle index) for every located vehicle, sorted by lane then s.
    along_lane: Vec<(LaneIndex, f64, usize)>,
    max_radius: f64,
}

/// m: how far a box must reach over its lane's marking to be on the lane
/// beyond too (a car keeping its lane wobbles less).
const STRADDLE: f64 = 0.3;

/// The lanes beside a vehicle's own that its box reaches into by more than
/// `STRADDLE`: a car changing lanes is on both for the cars behind and ahead
/// on either (as SUMO's lane-changing cars are), not on the one its centre
/// is on alone: a car standing across two lanes in a queue was run into by
/// cars on the lane it reached into, which saw no leader.
fn straddled(road: &RoadNetwork, v: &SceneVehicle) -> impl Iterator<Item = LaneIndex> {
    let beside = v.position.map(|p| {
        let lane = road.lane(p.lane);
        let psi = p.frenet.heading;
        let reach = 0.5 * v.state.width * math::cos(psi).abs() + 0.5 * v.state.length * math::sin(psi).abs();
        let edge = 0.5 * lane.width + STRADDLE;
        [lane.left.filter(|_| p.frenet.offset + reach > edge), lane.right.filter(|_| reach - p.frenet.offset > edge)]
    });
    beside.into_iter().flatten().flatten()
}

impl Scene {
    /// Locates every vehicle on the road and builds the indices (a vehicle
    /// across two lanes is on both: `straddled`).
    pub fn new(time: f64, states: Vec<VehicleState>, road: &RoadNetwork) -> Scene {
        let vehicles: Vec<SceneVehicle> = states
            .into_par_iter()
            .map(|s| SceneVehicle { position: road.locate(s.x, s.y, s.heading, s.lane_hint), state: s })
            .collect();
        let mut along_lane: Vec<(LaneIndex, f64, usize)> =
            vehicles.iter().enumerate().filter_map(|(i, v)| v.position.map(|p| (p.lane, p.frenet.s, i))).collect();
        for (i, v) in vehicles.iter().enumerate() {
            for lane in straddled(road, v) {
                along_lane.push((lane, road.project_on(lane, v.state.x, v.state.y, v.state.heading).frenet.s, i));
            }
        }
        along_lane.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        let footprints: Vec<Footprint> = vehicles.iter().map(|v| Footprint { on_normal_lane: v.position.is_some_and(|p| !road.lane(p.lane).internal), ..Footprint::of(&v.state) }).collect();
        let max_radius = footprints.iter().map(|f| f.radius).fold(0.0, f64::max);
        let grid = VehicleGrid::new(&vehicles);
        Scene { time, vehicles, footprints, grid, along_lane, max_radius }
    }

    /// A scene without vehicles.
    pub fn empty(time: f64) -> Scene {
        Scene { time, vehicles: Vec::new(), footprints: Vec::new(), grid: VehicleGrid::default(), along_lane: Vec::new(), max_radius: 0.0 }
    }

    pub fn vehicles(&self) -> &[SceneVehicle] {
        &self.vehicles
    }

    /// Bounding boxes, in vehicle order.
    pub fn footprints(&self) -> &[Footprint] {
        &self.footprints
    }

    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// The largest bounding-circle radius of any vehicle in the scene.
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// Indices of the vehicles whose centre lies within `radius` of (x, y)
    /// (a superset is fine for callers: they test exactly). Cost depends on
    /// the local density, not on the size of the network.
    pub fn near(&self, x: f64, y: f64, radius: f64, out: &mut Vec<usize>) {
        out.clear();
        self.grid.query(x, y, radius, &self.vehicles, out);
    }

    /// The first vehicle ahead of `ego` along its lane and the lanes that follow
    /// it (every branch at a fork; the nearest wins), up to `max_distance`.
    pub fn leader(&self, road: &RoadNetwork, ego: usize, max_distance: f64) -> Option<Leader> {
        let pos = self.vehicles[ego].position?;
        let found = self.first_ahead(road, pos.lane, pos.frenet.s, pos.frenet.s, ego, 0.0, max_distance, 0)?;
        let (index, distance) = found;
        let gap = distance - 0.5 * (self.vehicles[ego].state.length + self.vehicles[index].state.length);
        Some(Leader { index, distance, gap })
    }

    /// The first vehicle other than `ego` ahead of arc length `s` on `lane`
    /// (for a lane the ego is not on: a neighbour's lane, at the ego's
    /// projection), along the lanes that follow, up to `max_distance`. The
    /// distance is measured from `s`; the gap uses the ego's length.
    pub fn leader_at(&self, road: &RoadNetwork, lane: LaneIndex, s: f64, ego: usize, max_distance: f64) -> Option<Leader> {
        let (index, distance) = self.first_ahead(road, lane, s, s, ego, 0.0, max_distance, 0)?;
        let gap = distance - 0.5 * (self.vehicles[ego].state.length + self.vehicles[index].state.length);
        Some(Leader { index, distance, gap })
    }

    /// The first vehicle other than `ego` behind arc length `s` on `lane`,
    /// along the lanes that lead into it, up to `max_distance` (`Leader`'s
    /// distance and gap, measured backwards).
    pub fn follower_at(&self, road: &RoadNetwork, lane: LaneIndex, s: f64, ego: usize, max_distance: f64) -> Option<Leader> {
        let (index, distance) = self.first_behind(road, lane, s, ego, 0.0, max_distance, 0)?;
        let gap = distance - 0.5 * (self.vehicles[ego].state.length + self.vehicles[index].state.length);
        Some(Leader { index, distance, gap })
    }

    /// Search backwards along `lane` for the first vehicle other than `ego`
    /// before arc length `from` (`travelled`: the distance already covered on
    /// later lanes); then along every predecessor, the nearest winning.
    #[allow(clippy::too_many_arguments)]
    fn first_behind(&self, road: &RoadNetwork, lane: LaneIndex, from: f64, ego: usize, travelled: f64, max_distance: f64, depth: usize) -> Option<(usize, f64)> {
        let end = self.along_lane.partition_point(|e| e.0 < lane || (e.0 == lane && e.1 < from));
        let start = self.along_lane.partition_point(|e| e.0 < lane);
        for &(_, sv, i) in self.along_lane[start..end].iter().rev() {
            if i == ego {
                continue;
            }
            let d = travelled + from - sv;
            return (d <= max_distance).then_some((i, d));
        }
        let next_travelled = travelled + from.max(0.0);
        if next_travelled > max_distance || depth > 16 {
            return None;
        }
        road.lane(lane)
            .predecessors
            .iter()
            .filter_map(|&p| self.first_behind(road, p, road.lane(p).centre.length(), ego, next_travelled, max_distance, depth + 1))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Search along `lane` for the first vehicle other than `ego` past arc
    /// length `from`; `base` is the lane arc length that counts as distance
    /// `travelled` (the distance already covered on earlier lanes).
    #[allow(clippy::too_many_arguments)]
    fn first_ahead(
        &self,
        road: &RoadNetwork,
        lane: LaneIndex,
        from: f64,
        base: f64,
        ego: usize,
        travelled: f64,
        max_distance: f64,
        depth: usize,
    ) -> Option<(usize, f64)> {
        let start = self.along_lane.partition_point(|e| e.0 < lane || (e.0 == lane && e.1 < from));
        for &(l, sv, i) in &self.along_lane[start..] {
            if l != lane {
                break;
            }
            if i == ego {
                continue;
            }
            let d = travelled + sv - base;
            return (d <= max_distance).then_some((i, d));
        }
        let lane_ref = road.lane(lane);
        let next_travelled = travelled + (lane_ref.centre.length() - base).max(0.0);
        // Depth bound: junction lanes can form cycles in odd networks.
        if next_travelled > max_distance || depth > 16 {
            return None;
        }
        let merging = self.merging_ahead(road, lane, ego, next_travelled, max_distance);
        lane_ref
            .successors
            .iter()
            .filter_map(|&n| self.first_ahead(road, n, f64::NEG_INFINITY, 0.0, ego, next_travelled, max_distance, depth + 1))
            .chain(merging)
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Vehicles on the lanes that merge with `lane` into a common successor,
    /// nearer to the merge point than the ego (whose distance to it is
    /// `to_merge`): they go first, so they are leaders; the nearest of them
    /// to the ego is the one it follows. A queue at the end of a merging lane
    /// is ahead of the cars behind it on the other lane. The other lanes are
    /// followed back through the lanes that lead into them (an on-ramp's cars
    /// are on the ramp, not yet on the junction's short internal lane: seen
    /// only there, a car at 20 m/s came into a queue with under a second's
    /// warning).
    fn merging_ahead(&self, road: &RoadNetwork, lane: LaneIndex, ego: usize, to_merge: f64, max_distance: f64) -> Option<(usize, f64)> {
        let lane_ref = road.lane(lane);
        let mut best: Option<(usize, f64)> = None;
        for &next in &lane_ref.successors {
            for &other in road.lane(next).predecessors.iter().filter(|&&o| o != lane) {
                self.merging_on(road, other, 0.0, ego, to_merge, max_distance, &mut best, 0);
            }
        }
        best
    }

    /// `merging_ahead`'s walk back along `lane`, whose end is `beyond` m from
    /// the merge point, and the lanes that lead into it.
    #[allow(clippy::too_many_arguments)]
    fn merging_on(&self, road: &RoadNetwork, lane: LaneIndex, beyond: f64, ego: usize, to_merge: f64, max_distance: f64, best: &mut Option<(usize, f64)>, depth: usize) {
        // vehicles farther from the merge point than the ego are behind it
        if beyond >= to_merge || depth > 8 {
            return;
        }
        let length = road.lane(lane).centre.length();
        let start = self.along_lane.partition_point(|e| e.0 < lane);
        for &(_, sv, i) in self.along_lane[start..].iter().take_while(|e| e.0 == lane).filter(|e| e.2 != ego) {
            let d = to_merge - (beyond + length - sv);
            if d > 0.0 && d <= max_distance && best.map_or(true, |b| d < b.1) {
                *best = Some((i, d));
            }
        }
        for &p in &road.lane(lane).predecessors {
            self.merging_on(road, p, beyond + length, ego, to_merge, max_distance, best, depth + 1);
        }
    }
}

/// Uniform grid over vehicle centres, rebuilt for every scene (counting sort).
#[derive(Debug, Clone, Default)]
struct VehicleGrid {
    origin: (f64, f64),
    cols: usize,
    rows: usize,
    /// cell_start[c]..cell_start[c + 1] indexes `items` for cell c.
    cell_start: Vec<usize>,
    items: Vec<usize>,
}

impl VehicleGrid {
    const CELL: f64 = 20.0;

    fn new(vehicles: &[SceneVehicle]) -> VehicleGrid {
        if vehicles.is_empty() {
            return VehicleGrid::default();
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for v in vehicles {
            x0 = x0.min(v.state.x);
            y0 = y0.min(v.state.y);
            x1 = x1.max(v.state.x);
            y1 = y1.max(v.state.y);
        }
        let cols = ((x1 - x0) / Self::CELL).floor() as usize + 1;
        let rows = ((y1 - y0) / Self::CELL).floor() as usize + 1;
        let mut grid = VehicleGrid { origin: (x0, y0), cols, rows, cell_start: vec![0; cols * rows + 1], items: vec![0; vehicles.len()] };
        let cells: Vec<usize> = vehicles.iter().map(|v| grid.cell(v.state.x, v.state.y)).collect();
        for &c in &cells {
            grid.cell_start[c + 1] += 1;
        }
        for c in 0..cols * rows {
            grid.cell_start[c + 1] += grid.cell_start[c];
        }
        let mut fill = grid.cell_start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c]] = i;
            fill[c] += 1;
        }
        grid
    }

    fn cell(&self, x: f64, y: f64) -> usize {
        let cx = (((x - self.origin.0) / Self::CELL).floor().max(0.0) as usize).min(self.cols - 1);
        let cy = (((y - self.origin.1) / Self::CELL).floor().max(0.0) as usize).min(self.rows - 1);
        cy * self.cols + cx
    }

    fn query(&self, x: f64, y: f64, radius: f64, vehicles: &[SceneVehicle], out: &mut Vec<usize>) {
        if self.cols == 0 {
            return;
        }
        let span = |v: f64, o: f64, n: usize| -> Option<(usize, usize)> {
            let lo = ((v - radius - o) / Self::CELL).floor();
            let hi = ((v + radius - o) / Self::CELL).floor();
            if hi < 0.0 || lo > (n - 1) as f64 {
                return None;
            }
            Some((lo.max(0.0) as usize, (hi as usize).min(n - 1)))
        };
        let (Some((cx0, cx1)), Some((cy0, cy1))) = (span(x, self.origin.0, self.cols), span(y, self.origin.1, self.rows)) else {
            return;
        };
        let r2 = radius * radius;
        for cy in cy0..=cy1 {
            for cx in cx0..=cx1 {
                let c = cy * self.cols + cx;
                for &i in &self.items[self.cell_start[c]..self.cell_start[c + 1]] {
                    let s = &vehicles[i].state;
                    if (s.x - x).powi(2) + (s.y - y).powi(2) <= r2 {
                        out.push(i);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub fn car(key: i32, x: f64, y: f64, heading: f64, speed: f64) -> VehicleState {
        VehicleState {
            key: VehicleKey(key),
            x,
            y,
            heading,
            speed,
            accel: 0.0,
            length: 4.0,
            width: 2.0,
            lane_hint: None,
            blinker: 0,
            sumo_driven: false,
        }
    }

    /// One straight 3.5 m lane from x = 0 to 100 followed by one from 100 to 200,
    /// and a parallel lane to the left of the first.
    pub fn road() -> RoadNetwork {
        let lane = crate::road::tests::straight;
        RoadNetwork::new(&[
            lane("a_0", "a", 0, 0.0, 0.0, 100.0, vec![2]),
            lane("a_1", "a", 1, 3.5, 0.0, 100.0, vec![]),
            lane("b_0", "b", 0, 0.0, 100.0, 200.0, vec![]),
        ])
        .unwrap()
    }

    #[test]
    fn leader_is_found_on_the_same_lane_and_across_lane_ends() {
        let road = road();
        let scene = Scene::new(
            0.0,
            vec![car(0, 10.0, 0.0, 0.0, 10.0), car(1, 30.0, 0.2, 0.0, 8.0), car(2, 20.0, 3.5, 0.0, 9.0), car(3, 130.0, 0.0, 0.0, 5.0)],
            &road,
        );
        let l = scene.leader(&road, 0, 100.0).unwrap();
        assert_eq!(l.index, 1);
        assert!((l.distance - 20.0).abs() < 1e-9);
        assert!((l.gap - 16.0).abs() < 1e-9);
        // car 1's leader is on the next lane, 100 m further
        let l = scene.leader(&road, 1, 150.0).unwrap();
        assert_eq!(l.index, 3);
        assert!((l.distance - 100.0).abs() < 1e-9);
        // beyond the search distance: none
        assert!(scene.leader(&road, 1, 50.0).is_none());
        // the left lane has nobody ahead and no successor
        assert!(scene.leader(&road, 2, 100.0).is_none());
    }

    #[test]
    fn neighbours_ahead_and_behind_on_any_lane() {
        let road = road();
        // the ego on a_0 at x = 50; on a_1 one car behind it, one ahead; on a_0 one behind
        let scene = Scene::new(
            0.0,
            vec![car(0, 50.0, 0.0, 0.0, 10.0), car(1, 40.0, 3.5, 0.0, 8.0), car(2, 70.0, 3.5, 0.0, 9.0), car(3, 20.0, 0.0, 0.0, 12.0), car(4, 120.0, 0.0, 0.0, 5.0)],
            &road,
        );
        let a1 = road.lane_index("a_1").unwrap();
        let ahead = scene.leader_at(&road, a1, 50.0, 0, 100.0).unwrap();
        assert_eq!((ahead.index, ahead.distance, ahead.gap), (2, 20.0, 16.0));
        let behind = scene.follower_at(&road, a1, 50.0, 0, 100.0).unwrap();
        assert_eq!((behind.index, behind.distance), (1, 10.0));
        let a0 = road.lane_index("a_0").unwrap();
        assert_eq!(scene.follower_at(&road, a0, 50.0, 0, 100.0).unwrap().index, 3);
        // from b_0 backwards into a_0: car 0 is 70 m behind x = 120
        let b0 = road.lane_index("b_0").unwrap();
        let f = scene.follower_at(&road, b0, 20.0, 4, 100.0).unwrap();
        assert_eq!(f.index, 0);
        assert!((f.distance - 70.0).abs() < 1e-9);
        assert!(scene.follower_at(&road, a1, 30.0, 0, 100.0).is_none(), "nobody behind x = 30 on a_1");
    }

    #[test]
    fn a_queue_at_the_end_of_a_merging_lane_leads_the_other_lane() {
        // m_0 (the mainline) and r_0 (a ramp beside it) both lead into c_0
        let lane = crate::road::tests::straight;
        let road = RoadNetwork::new(&[lane("m_0", "m", 0, 0.0, 0.0, 100.0, vec![2]), lane("r_0", "r", 0, -3.5, 0.0, 100.0, vec![2]), lane("c_0", "c", 0, 0.0, 100.0, 200.0, vec![])]).unwrap();
        // the ego on m_0 at x = 40; a car queued on r_0 at x = 95, 5 m from the merge
        let scene = Scene::new(0.0, vec![car(0, 40.0, 0.0, 0.0, 10.0), car(1, 95.0, -3.5, 0.0, 0.0)], &road);
        let l = scene.leader(&road, 0, 100.0).expect("the queued car goes first");
        assert_eq!(l.index, 1);
        assert!((l.distance - 55.0).abs() < 1e-9, "{l:?}");
        // a car on the ramp farther from the merge than the ego is not its leader
        let scene = Scene::new(0.0, vec![car(0, 90.0, 0.0, 0.0, 10.0), car(1, 50.0, -3.5, 0.0, 10.0)], &road);
        assert!(scene.leader(&road, 0, 100.0).is_none());
    }

    #[test]
    fn a_car_across_two_lanes_leads_and_follows_on_both() {
        let road = road();
        // a_0 at y = 0, a_1 at y = 3.5 (3.5 m wide lanes): car 1, a 4 x 2 box
        // centred 1.5 m left on a_0 and heading 0.2 rad toward a_1, reaches
        // 1.5 + 1 cos 0.2 + 2 sin 0.2 = 2.88 m left, 1.1 m over the marking
        let scene = Scene::new(0.0, vec![car(0, 10.0, 3.5, 0.0, 20.0), car(1, 40.0, 1.5, 0.2, 5.0), car(2, 70.0, 3.5, 0.0, 20.0)], &road);
        assert_eq!(scene.vehicles()[1].position.map(|p| p.lane), Some(0));
        let l = scene.leader(&road, 0, 100.0).expect("the car reaching into a_1 leads there");
        assert_eq!(l.index, 1);
        assert_eq!(scene.leader(&road, 1, 100.0).map(|l| l.index), None, "on its own lane nobody is ahead");
        // car 2 on a_1 has it behind it
        assert_eq!(scene.follower_at(&road, 1, 70.0, 2, 100.0).map(|f| f.index), Some(1));
        // keeping its lane 0.3 m off centre it is on its own lane alone
        let scene = Scene::new(0.0, vec![car(0, 10.0, 3.5, 0.0, 20.0), car(1, 40.0, 0.3, 0.0, 5.0), car(2, 70.0, 3.5, 0.0, 20.0)], &road);
        assert_eq!(scene.leader(&road, 0, 100.0).map(|l| l.index), Some(2));
    }

    #[test]
    fn a_car_on_a_ramp_before_its_junction_lane_merges_ahead_and_the_nearest_leads() {
        // the ramp r_0 reaches the merge through a 10 m junction lane; the mainline m_0 joins c_0 directly
        let lane = crate::road::tests::straight;
        let junction = crate::road::LaneSpec { internal: true, ..lane(":j_0", ":j", 0, -3.5, 90.0, 100.0, vec![3]) };
        let road = RoadNetwork::new(&[lane("m_0", "m", 0, 0.0, 0.0, 100.0, vec![3]), lane("r_0", "r", 0, -3.5, 0.0, 90.0, vec![2]), junction, lane("c_0", "c", 0, 0.0, 100.0, 200.0, vec![])]).unwrap();
        // the ego on m_0 at x = 40 (60 m from the merge); ramp cars 20 m (x = 80) and 45 m (x = 55) from it
        let scene = Scene::new(0.0, vec![car(0, 40.0, 0.0, 0.0, 10.0), car(1, 80.0, -3.5, 0.0, 20.0), car(2, 55.0, -3.5, 0.0, 20.0)], &road);
        let l = scene.leader(&road, 0, 100.0).expect("the ramp's cars go first");
        assert_eq!(l.index, 2, "the nearer of the two in the merge's order");
        assert!((l.distance - 15.0).abs() < 1e-9, "{l:?}");
    }

    #[test]
    fn near_returns_exactly_the_vehicles_within_the_radius() {
        let road = road();
        let states: Vec<VehicleState> = (0..50).map(|i| car(i, 4.0 * i as f64, if i % 2 == 0 { 0.0 } else { 3.5 }, 0.0, 10.0)).collect();
        let scene = Scene::new(0.0, states.clone(), &road);
        let mut out = Vec::new();
        scene.near(100.0, 0.0, 30.0, &mut out);
        out.sort();
        let brute: Vec<usize> =
            states.iter().enumerate().filter(|(_, s)| math::hypot(s.x - 100.0, s.y) <= 30.0).map(|(i, _)| i).collect();
        assert_eq!(out, brute);
        assert!(!out.is_empty());
    }
}
