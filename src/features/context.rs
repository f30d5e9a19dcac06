//! What a rule-based driver sees beyond the 66 features: its own and the
//! neighbouring lanes (leader and follower on each, how far each lane carries
//! the vehicle along its route, where a lane ends), and the curvature of the
//! road ahead along its route. Pure: computed from the scene, the road and the
//! vehicle's route lanes (SUMO's best lanes, read by the environment).

use crate::math;
use crate::road::{LaneIndex, RoadNetwork};
use crate::scene::Scene;

/// How far ahead (and behind) neighbours are searched, m.
pub const NEIGHBOUR_RANGE: f64 = 150.0;
/// How far ahead the curvature of the route is sampled, m, at the least
/// (`curvature_range`).
pub const CURVATURE_RANGE: f64 = 400.0;
/// Spacing of the curvature samples, m: within `CURVATURE_RANGE`, and beyond.
pub const CURVATURE_STEP: f64 = 5.0;
const CURVATURE_STEP_FAR: f64 = 10.0;
/// m/s²: the gentlest braking a driver plans for a curve (IDM's default
/// `curve_decel`), and how far over its limit a car may drive (the safe-speed
/// envelope's factor): together, how far ahead a curve must be seen.
const CURVE_PLAN_DECEL: f64 = 1.0;
const OVER_LIMIT: f64 = 1.2;

/// How far ahead the route's curves are sampled for a car at `speed` on a
/// lane limited to `limit`: far enough to brake to a standstill at
/// `CURVE_PLAN_DECEL` from its speed or a fifth over the limit, whichever is
/// higher (from 33 m/s that is 800 m; a fixed 400 m saw a loop ramp too late).
pub fn curvature_range(speed: f64, limit: f64) -> f64 {
    let v = speed.max(if limit.is_finite() { OVER_LIMIT * limit } else { 0.0 });
    (v * v / (2.0 * CURVE_PLAN_DECEL)).max(CURVATURE_RANGE)
}

/// One lane of a vehicle's edge as its route sees it (from SUMO's best lanes).
#[derive(Debug, Clone, PartialEq)]
pub struct RouteLane {
    pub lane: LaneIndex,
    /// How far the lane carries the vehicle along its route without a lane
    /// change, from the lane's start (m).
    pub length: f64,
    /// Lane changes to the best lane: positive to the left.
    pub offset: i32,
    /// The normal lanes after this one along the route.
    pub next: Vec<LaneIndex>,
}

/// Another vehicle relative to the ego on some lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    pub key: crate::scene::VehicleKey,
    /// Bumper-to-bumper gap, m.
    pub gap: f64,
    pub speed: f64,
}

/// A lane the vehicle is on or could change to.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneView {
    pub lane: LaneIndex,
    pub leader: Option<Neighbour>,
    pub follower: Option<Neighbour>,
    /// How far this lane carries the vehicle along its route from its
    /// position, m (infinite when the route does not say).
    pub route_remaining: f64,
    /// Lane changes from this lane to the best one (positive: left).
    pub route_offset: i32,
    /// Distance from the ego's centre to where this lane (or the lanes it
    /// leads into) ends within `NEIGHBOUR_RANGE` while others of its edge go
    /// on: a dropped lane, an acceleration lane. The network's own end is none.
    pub lane_end: Option<f64>,
    pub speed_limit: f64,
    pub width: f64,
    /// For a neighbouring lane: a vehicle in the lane beyond it that is
    /// alongside the ego (less than `ALONGSIDE` m apart), which could be
    /// changing into the same lane now.
    pub beyond_alongside: Option<Neighbour>,
    /// Whether that vehicle may change into this lane within a step: it is
    /// changing toward it (`changing_toward`), or SUMO drives it (SUMO's
    /// drivers change lanes within one step).
    pub beyond_may_change: bool,
    /// Whether a SUMO-driven vehicle on this lane is alongside the ego
    /// (less than `ALONGSIDE` m apart).
    pub sumo_alongside: bool,
}

#[cfg(test)]
impl LaneView {
    /// Lane 0 with nobody on it, limited to 30 m/s, 3.6 m wide, carrying the
    /// route on (the base of hand-built views in tests).
    pub(crate) fn free() -> LaneView {
        LaneView {
            lane: 0,
            leader: None,
            follower: None,
            route_remaining: f64::INFINITY,
            route_offset: 0,
            lane_end: None,
            speed_limit: 30.0,
            width: 3.6,
            beyond_alongside: None,
            beyond_may_change: false,
            sumo_alongside: false,
        }
    }
}

/// Vehicles closer than this along the road count as alongside, m.
pub const ALONGSIDE: f64 = 8.0;

/// A pose relative to a lane centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steering {
    /// Lateral offset, positive to the left, m.
    pub offset: f64,
    /// Heading minus the lane's, rad.
    pub heading: f64,
    /// The lane's curvature there, 1/m.
    pub curvature: f64,
    /// Relative to another lane than the one the car is located on (where
    /// lanes overlap at a diverge, the one its route takes).
    pub route_lane: bool,
}

/// Everything a rule-based driver decides from, besides its own state.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivingContext {
    /// The ego's pose relative to the lane its route takes where it is: its
    /// own lane, except on a junction where the lane it is located on leads
    /// elsewhere than the route (a diverge): then the route's.
    pub steer: Steering,
    pub own: LaneView,
    pub left: Option<LaneView>,
    pub right: Option<LaneView>,
    /// (distance ahead of the ego's centre, curvature) along the lanes the
    /// route takes, every `CURVATURE_STEP` m up to `CURVATURE_RANGE`.
    pub curvature_ahead: Vec<(f64, f64)>,
    /// The nearest car ahead on a neighbouring lane that is about to change
    /// into the ego's (`cutting_in`), the gap measured along that lane.
    pub cut_in: Option<Neighbour>,
    /// The ego's length, m (where it stops before a lane's end).
    pub length: f64,
}

/// How far ahead a neighbour's coming lane change is looked for, m.
pub const CUT_IN_RANGE: f64 = 60.0;
/// m/s: a neighbour moving toward the ego's lane faster than this, and
/// `CUT_IN_OFFSET` m off its lane's centre toward it, is changing lanes
/// without a blinker (a learned driver's wobble stays under both).
const CUT_IN_DRIFT: f64 = 0.6;
const CUT_IN_OFFSET: f64 = 0.5;

/// Whether scene vehicle `v` is about to change toward `direction` (+1:
/// left): its blinker says so (SUMO's drivers signal a change they want,
/// and then change within one step), or it is already moving over.
pub fn changing_toward(v: &crate::scene::SceneVehicle, direction: i32) -> bool {
    if i32::from(v.state.blinker) == direction {
        return true;
    }
    v.position.is_some_and(|p| {
        let drift = v.state.speed * math::sin(p.frenet.heading) * direction as f64;
        drift > CUT_IN_DRIFT && p.frenet.offset * direction as f64 > CUT_IN_OFFSET
    })
}

/// The context of scene vehicle `ego` (None when it is on no lane).
/// `route`: its edge's route lanes (empty when unknown: every lane counts as
/// continuing, and the path ahead follows the straightest successor).
pub fn driving_context(scene: &Scene, road: &RoadNetwork, ego: usize, route: &[RouteLane]) -> Option<DrivingContext> {
    let me = scene.vehicles().get(ego)?;
    let pos = me.position?;
    let lane = road.lane(pos.lane);
    let view = |l: LaneIndex| -> LaneView {
        let s = if l == pos.lane { pos.frenet.s } else { road.project_on(l, me.state.x, me.state.y, me.state.heading).frenet.s };
        let neighbour = |n: crate::scene::Leader| Neighbour { key: scene.vehicles()[n.index].state.key, gap: n.gap, speed: scene.vehicles()[n.index].state.speed };
        let r = route.iter().find(|r| r.lane == l);
        let (leader, follower) = (scene.leader_at(road, l, s, ego, NEIGHBOUR_RANGE), scene.follower_at(road, l, s, ego, NEIGHBOUR_RANGE));
        LaneView {
            lane: l,
            leader: leader.map(neighbour),
            follower: follower.map(neighbour),
            route_remaining: r.map_or(f64::INFINITY, |r| r.length - s),
            route_offset: r.map_or(0, |r| r.offset),
            lane_end: lane_end(road, l, s, route),
            speed_limit: road.lane(l).max_speed,
            width: road.lane(l).width,
            beyond_alongside: None,
            beyond_may_change: false,
            sumo_alongside: [leader, follower].iter().flatten().any(|n| n.gap < ALONGSIDE && scene.vehicles()[n.index].state.sumo_driven),
        }
    };
    // the lane beyond a neighbour, on the far side
    // (and whether it may change into `l`: see `LaneView::beyond_may_change`)
    let beyond = |l: LaneIndex, left: bool| -> Option<(Neighbour, bool)> {
        let far = if left { road.lane(l).left } else { road.lane(l).right }?;
        let s = road.project_on(far, me.state.x, me.state.y, me.state.heading).frenet.s;
        let near = |n: crate::scene::Leader| {
            let v = &scene.vehicles()[n.index];
            (n.gap < ALONGSIDE).then(|| (Neighbour { key: v.state.key, gap: n.gap, speed: v.state.speed }, v.state.sumo_driven || changing_toward(v, if left { -1 } else { 1 })))
        };
        scene.leader_at(road, far, s, ego, ALONGSIDE + 20.0).and_then(near).or_else(|| scene.follower_at(road, far, s, ego, ALONGSIDE + 20.0).and_then(near))
    };
    let side_view = |l: LaneIndex, left: bool| {
        let b = beyond(l, left);
        LaneView { beyond_alongside: b.map(|b| b.0), beyond_may_change: b.is_some_and(|b| b.1), ..view(l) }
    };
    Some(DrivingContext {
        steer: steering(road, pos, me.state.x, me.state.y, me.state.heading, route),
        own: view(pos.lane),
        left: lane.left.map(|l| side_view(l, true)),
        right: lane.right.map(|l| side_view(l, false)),
        curvature_ahead: curvature_ahead(road, pos.lane, pos.frenet.s, route, curvature_range(me.state.speed, lane.max_speed)),
        cut_in: cutting_in(scene, road, ego),
        length: me.state.length,
    })
}

/// The nearest car ahead of `ego` (its centre ahead, within `CUT_IN_RANGE`)
/// on the lane to its left or right that is changing into the ego's lane.
fn cutting_in(scene: &Scene, road: &RoadNetwork, ego: usize) -> Option<Neighbour> {
    let me = &scene.vehicles()[ego];
    let lane = road.lane(me.position?.lane);
    [(lane.left, -1), (lane.right, 1)]
        .into_iter()
        .filter_map(|(beside, toward)| {
            let beside = beside?;
            let s = road.project_on(beside, me.state.x, me.state.y, me.state.heading).frenet.s;
            let l = scene.leader_at(road, beside, s, ego, CUT_IN_RANGE)?;
            let v = &scene.vehicles()[l.index];
            changing_toward(v, toward).then_some(Neighbour { key: v.state.key, gap: l.gap, speed: v.state.speed })
        })
        .min_by(|a, b| a.gap.total_cmp(&b.gap))
}

/// How far ahead the route's path is followed for steering, m.
const STEER_PATH: f64 = 80.0;

/// The pose relative to the path the route takes from here: the located
/// lane (or, on a junction, the junction lane that leads where the route
/// goes) and the lanes after it, joined into one centre line. Following it
/// takes a car through a diverge onto its exit.
fn steering(road: &RoadNetwork, pos: crate::road::LanePosition, x: f64, y: f64, heading: f64, route: &[RouteLane]) -> Steering {
    let of = |p: crate::road::FrenetPose, route_lane: bool| Steering { offset: p.offset, heading: p.heading, curvature: p.curvature, route_lane };
    let wanted: Vec<LaneIndex> = route.iter().flat_map(|r| std::iter::once(r.lane).chain(r.next.iter().copied())).collect();
    let on_route = |l: LaneIndex| wanted.contains(&l) || (road.lane(l).internal && road.lane(l).successors.iter().any(|n| wanted.contains(n)));
    // where lanes overlap (a diverge), the one the route takes, if the car is on it too
    let mut start = pos.lane;
    if !route.is_empty() && !on_route(pos.lane) {
        if let Some(p) = road.lanes_at(x, y, heading, 1.5).into_iter().find(|p| on_route(p.lane)) {
            start = p.lane;
        }
    }
    let here = if start == pos.lane { pos.frenet } else { road.project_on(start, x, y, heading).frenet };
    let centre = &road.lane(start).centre;
    let mut points = centre.slice((here.s - 5.0).max(0.0), centre.length());
    let mut ahead = centre.length() - here.s;
    let mut lane = start;
    let continuation = best_continuation(route, pos.lane);
    for _ in 0..16 {
        if ahead >= STEER_PATH {
            break;
        }
        let Some(next) = next_on_route(road, lane, if continuation.is_empty() { &wanted } else { &continuation }) else { break };
        lane = next;
        let c = &road.lane(lane).centre;
        points.extend(c.points().iter().skip(1).map(|p| [p.x, p.y]));
        ahead += c.length();
    }
    points.dedup_by(|a, b| math::hypot(a[0] - b[0], a[1] - b[1]) < 0.05);
    match crate::road::Polyline::new(&points) {
        Ok(path) if points.len() >= 2 => of(path.project(x, y, heading), start != pos.lane),
        _ => of(here, start != pos.lane),
    }
}

/// Distance from arc length `s` on `lane` to the end of a dropped lane along
/// the path the route takes, within `NEIGHBOUR_RANGE`.
fn lane_end(road: &RoadNetwork, mut lane: LaneIndex, s: f64, route: &[RouteLane]) -> Option<f64> {
    let wanted = best_continuation(route, lane);
    let mut ahead = road.lane(lane).centre.length() - s;
    for _ in 0..32 {
        if ahead > NEIGHBOUR_RANGE {
            return None;
        }
        if road.is_dropped(lane) {
            return Some(ahead.max(0.0));
        }
        lane = next_on_route(road, lane, &wanted)?;
        ahead += road.lane(lane).centre.length();
    }
    None
}

/// The lanes the route continues on after the vehicle's edge.
fn best_continuation(route: &[RouteLane], lane: LaneIndex) -> Vec<LaneIndex> {
    let best = route.iter().find(|r| r.offset == 0).or_else(|| route.iter().find(|r| r.lane == lane));
    best.map(|b| b.next.clone()).unwrap_or_default()
}

/// The lane after `lane` along the route: the successor (or, through a
/// junction lane, the one it leads to) that the route names; without a route,
/// the straightest one.
fn next_on_route(road: &RoadNetwork, lane: LaneIndex, wanted: &[LaneIndex]) -> Option<LaneIndex> {
    let successors = &road.lane(lane).successors;
    let leads_to = |l: LaneIndex| -> Vec<LaneIndex> {
        let lr = road.lane(l);
        if lr.internal {
            lr.successors.clone()
        } else {
            vec![l]
        }
    };
    if let Some(&n) = successors.iter().find(|&&n| leads_to(n).iter().any(|t| wanted.contains(t))) {
        return Some(n);
    }
    successors.iter().copied().min_by(|&a, &b| road.lane(a).centre.curvature_at(0.0).abs().total_cmp(&road.lane(b).centre.curvature_at(0.0).abs()))
}

/// The curvature every `CURVATURE_STEP` m (beyond `CURVATURE_RANGE`, every
/// `CURVATURE_STEP_FAR` m) up to `range` m ahead of arc length `s` on `lane`,
/// following the route's lanes. The route's lanes for the next edges are the
/// best lane's continuation.
fn curvature_ahead(road: &RoadNetwork, mut lane: LaneIndex, mut s: f64, route: &[RouteLane], range: f64) -> Vec<(f64, f64)> {
    let wanted = best_continuation(route, lane);
    let mut out = Vec::new();
    let mut ahead = 0.0;
    let mut hops = 0;
    while ahead <= range {
        let centre = &road.lane(lane).centre;
        if s <= centre.length() {
            out.push((ahead, centre.curvature_at(s)));
            let step = if ahead < CURVATURE_RANGE { CURVATURE_STEP } else { CURVATURE_STEP_FAR };
            s += step;
            ahead += step;
            continue;
        }
        let over = s - centre.length();
        match next_on_route(road, lane, &wanted).filter(|_| hops < 32) {
            Some(next) => {
                lane = next;
                s = over;
                hops += 1;
            }
            None => break,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::tests::straight;
    use crate::road::LaneSpec;
    use crate::scene::tests::car;

    /// A 2-lane edge (a_0 right, a_1 left), 200 m; a_0 goes on to a 100 m arc
    /// of radius 50 turning right, a_1 to a straight; a_1's lane ends.
    fn fork() -> RoadNetwork {
        let arc: Vec<[f64; 2]> = (0..=20)
            .map(|i| {
                let a = std::f64::consts::FRAC_PI_2 - (i as f64 / 20.0) * 2.0;
                [200.0 + 50.0 * math::cos(a), -50.0 + 50.0 * math::sin(a)]
            })
            .collect();
        let ramp = LaneSpec { id: "ramp_0".into(), edge: "ramp".into(), index_in_edge: 0, width: 3.5, length: 100.0, max_speed: 20.0, internal: false, urban: false, shape: arc, successors: vec![] };
        RoadNetwork::new(&[straight("a_0", "a", 0, 0.0, 0.0, 200.0, vec![2]), straight("a_1", "a", 1, 3.5, 0.0, 200.0, vec![3]), ramp, straight("b_1", "b", 0, 3.5, 200.0, 300.0, vec![])]).unwrap()
    }

    #[test]
    fn curves_are_seen_far_enough_ahead_to_brake_for_them_from_over_the_limit() {
        // slow on a slow lane: the least range
        assert_eq!(curvature_range(10.0, 15.0), CURVATURE_RANGE);
        // a 33.3 m/s limit: 1.2 x 33.3 = 40 m/s, 1600 / 2 = 800 m
        assert!((curvature_range(20.0, 100.0 / 3.0) - 800.0).abs() < 1e-9);
        // faster still than that: its own speed
        assert!((curvature_range(45.0, 100.0 / 3.0) - 45.0 * 45.0 / 2.0).abs() < 1e-9);
        assert_eq!(curvature_range(10.0, f64::INFINITY), CURVATURE_RANGE);
        // the samples reach that far along the route, 5 m apart
        let road = fork();
        let route = [RouteLane { lane: 0, length: 300.0, offset: 0, next: vec![] }];
        let ahead = curvature_ahead(&road, 0, 0.0, &route, 290.0);
        assert_eq!((ahead[0].0, ahead[1].0), (0.0, CURVATURE_STEP));
        assert!(ahead.last().unwrap().0 >= 280.0, "{:?}", ahead.last());
    }

    #[test]
    fn lanes_neighbours_and_route_are_seen_from_the_ego() {
        let road = fork();
        let scene = Scene::new(0.0, vec![car(0, 100.0, 0.0, 0.0, 20.0), car(1, 130.0, 3.5, 0.0, 15.0), car(2, 80.0, 3.5, 0.0, 25.0), car(3, 150.0, 0.0, 0.0, 10.0)], &road);
        let (a0, a1) = (road.lane_index("a_0").unwrap(), road.lane_index("a_1").unwrap());
        // the route takes the ramp: a_0 is the best lane, a_1 one change away
        let route = vec![
            RouteLane { lane: a0, length: 300.0, offset: 0, next: vec![road.lane_index("ramp_0").unwrap()] },
            RouteLane { lane: a1, length: 200.0, offset: -1, next: vec![] },
        ];
        let c = driving_context(&scene, &road, 0, &route).unwrap();
        assert_eq!(c.own.lane, a0);
        assert_eq!(c.own.leader, Some(Neighbour { key: crate::scene::VehicleKey(3), gap: 46.0, speed: 10.0 }));
        assert_eq!(c.own.follower, None);
        assert_eq!(c.own.route_remaining, 200.0);
        let left = c.left.as_ref().unwrap();
        assert_eq!((left.leader.unwrap().gap, left.follower.unwrap().gap), (26.0, 16.0));
        assert_eq!((left.route_remaining, left.route_offset), (100.0, -1));
        assert!(c.right.is_none());
        // the path ahead turns onto the ramp's curve (1/50) 100 m ahead
        let at = |d: f64| c.curvature_ahead.iter().find(|(x, _)| (*x - d).abs() < 1e-9).map(|p| p.1).unwrap();
        assert!(at(50.0).abs() < 1e-9);
        assert!((at(150.0) + 0.02).abs() < 1e-3, "{}", at(150.0));
        // without a route the straightest successor is taken: a_1 goes on straight
        let c = driving_context(&scene, &road, 1, &[]).unwrap();
        assert!(c.curvature_ahead.iter().all(|(_, k)| k.abs() < 1e-9));
        assert_eq!(c.own.route_remaining, f64::INFINITY);
    }

    #[test]
    fn a_neighbour_ahead_signalling_or_moving_over_is_cutting_in() {
        // a_0 (right) and a_1 (left), the ego on a_0 at x = 40
        let road = crate::scene::tests::road();
        let with = |other: crate::scene::VehicleState| {
            let scene = Scene::new(0.0, vec![car(0, 40.0, 0.0, 0.0, 20.0), other], &road);
            driving_context(&scene, &road, 0, &[]).unwrap().cut_in
        };
        let blinking = |x: f64, y: f64, blinker: i8| crate::scene::VehicleState { blinker, ..car(1, x, y, 0.0, 15.0) };
        // ahead on the left, signalling right: cutting in, the gap along its lane
        let n = with(blinking(70.0, 3.5, -1)).unwrap();
        assert_eq!((n.key, n.gap, n.speed), (crate::scene::VehicleKey(1), 26.0, 15.0));
        // signalling left (away), or nothing, or behind the ego: not
        assert_eq!(with(blinking(70.0, 3.5, 1)), None);
        assert_eq!(with(blinking(70.0, 3.5, 0)), None);
        assert_eq!(with(blinking(20.0, 3.5, -1)), None);
        // beyond the range: not yet
        assert_eq!(with(blinking(40.0 + CUT_IN_RANGE + 10.0, 3.5, -1)), None);
        // no blinker but moving over: 0.8 m toward the ego's lane, heading
        // 0.1 rad toward it at 15 m/s (1.5 m/s across)
        assert!(with(crate::scene::VehicleState { heading: -0.1, ..blinking(70.0, 2.7, 0) }).is_some());
        // a wobble about its centre is not a change
        assert_eq!(with(crate::scene::VehicleState { heading: -0.02, ..blinking(70.0, 3.2, 0) }), None);
        assert_eq!(with(crate::scene::VehicleState { heading: 0.1, ..blinking(70.0, 2.7, 0) }), None);
    }

    #[test]
    fn a_dropped_lane_ahead_is_seen_and_the_networks_end_is_not() {
        // a_0 -> b_0; a_1 ends at x = 100 while a_0 goes on
        let road = crate::scene::tests::road();
        let scene = Scene::new(0.0, vec![car(0, 80.0, 3.5, 0.0, 20.0), car(1, 80.0, 0.0, 0.0, 20.0)], &road);
        let c = driving_context(&scene, &road, 0, &[]).unwrap();
        assert!((c.own.lane_end.unwrap() - 20.0).abs() < 1e-9, "{:?}", c.own);
        assert!(c.right.as_ref().unwrap().lane_end.is_none(), "a_0 goes on into b_0");
        // b_0 is the network's end: arriving there is no obstacle
        let c = driving_context(&scene, &road, 1, &[]).unwrap();
        assert_eq!(c.own.lane_end, None);
        assert!((c.left.unwrap().lane_end.unwrap() - 20.0).abs() < 1e-9);
    }
}
