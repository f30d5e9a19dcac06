//! The paper's 66-feature observation and the per-vehicle events, computed
//! from a scene snapshot (never from SUMO). Order and semantics follow the
//! reference extractor of sisl/ngsim_env so that results compare:
//!
//! | # | features |
//! |---|----------|
//! | 1-8 | lane offset, lane-relative heading, speed, length, width, lane curvature, distance to the left / right lane marker |
//! | 9-18 | accel, jerk, global turn rate, global angular rate, Frenet turn rate, Frenet angular rate, time gap, time-gap-missing, TTC, TTC-missing |
//! | 19-23 | is colliding, out of lane (a marker distance below -1 m), negative velocity, distance to the left / right road edge |
//! | 24-43 | lidar range of beams 1..20 (50 m max) |
//! | 44-63 | lidar range rate of beams 1..20 |
//! | 64-66 | distance, relative speed and acceleration of the vehicle two ahead |
//!
//! Two layouts ([`FeatureLayout`]). Layout 2, the current one, computes every
//! feature as the reference really does (AutoRisk.jl v0.7fixes,
//! AutomotiveDrivingModels.jl b85a196): lidar beam k at -pi + 2 pi k / 20 from
//! the heading (beam 10 ahead, 20 behind, 5 right, 15 left), a ray starting
//! inside a box measuring to where it leaves it; leaders searched up to 250 m
//! (front to rear); time gap = gap / speed (0 for a gap at or below 0, 30
//! without a leader or speed) with its flag always 0; TTC = gap / closing
//! speed capped at 30, 30 for a leader that is not closing, 0.1 for
//! overlapping boxes, its flag 1 only without a leader; the vehicle two ahead
//! measured from the ego's front to its front, not capped (100 only when
//! there is none), its acceleration that of v cos(lane heading). Layout 1 is
//! what this project computed before (beams turned half a circle, flags 1
//! when a value is missing, leaders within 100 m, the vehicle two ahead as a
//! bumper gap censored at 100 m); policy files that declare it get it.
use rayon::prelude::*;

pub mod context;
pub mod lidar;
pub mod motion;
pub mod safety;

pub use lidar::{boxes_overlap, LidarReading, BEAMS, MAX_RANGE};
pub use motion::{Kinematics, MotionTracker};

use crate::road::RoadNetwork;
use crate::scene::{Leader, Scene, VehicleState};

pub const FEATURE_COUNT: usize = 66;

/// The layout new datasets and policies are made with. Bumped whenever the
/// order or meaning of any feature changes; policy files and datasets record
/// theirs.
pub const FEATURE_LAYOUT_VERSION: u32 = 2;

/// Which computation of the 66 features (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FeatureLayout {
    /// This project's first computation (the shipped policy's).
    V1,
    /// The reference extractor's, exactly.
    #[default]
    V2,
}

impl FeatureLayout {
    /// The layout of a recorded version number, if this build computes it.
    pub fn from_version(version: u32) -> Option<FeatureLayout> {
        match version {
            1 => Some(FeatureLayout::V1),
            2 => Some(FeatureLayout::V2),
            _ => None,
        }
    }

    pub fn version(self) -> u32 {
        match self {
            FeatureLayout::V1 => 1,
            FeatureLayout::V2 => 2,
        }
    }
}

pub const FEATURE_NAMES: [&str; FEATURE_COUNT] = [
    "relative_offset",
    "relative_heading",
    "velocity",
    "length",
    "width",
    "lane_curvature",
    "markerdist_left",
    "markerdist_right",
    "accel",
    "jerk",
    "turn_rate_global",
    "angular_rate_global",
    "turn_rate_frenet",
    "angular_rate_frenet",
    "timegap",
    "timegap_missing",
    "time_to_collision",
    "time_to_collision_missing",
    "is_colliding",
    "out_of_lane",
    "negative_velocity",
    "distance_road_edge_left",
    "distance_road_edge_right",
    "lidar_1",
    "lidar_2",
    "lidar_3",
    "lidar_4",
    "lidar_5",
    "lidar_6",
    "lidar_7",
    "lidar_8",
    "lidar_9",
    "lidar_10",
    "lidar_11",
    "lidar_12",
    "lidar_13",
    "lidar_14",
    "lidar_15",
    "lidar_16",
    "lidar_17",
    "lidar_18",
    "lidar_19",
    "lidar_20",
    "rangerate_lidar_1",
    "rangerate_lidar_2",
    "rangerate_lidar_3",
    "rangerate_lidar_4",
    "rangerate_lidar_5",
    "rangerate_lidar_6",
    "rangerate_lidar_7",
    "rangerate_lidar_8",
    "rangerate_lidar_9",
    "rangerate_lidar_10",
    "rangerate_lidar_11",
    "rangerate_lidar_12",
    "rangerate_lidar_13",
    "rangerate_lidar_14",
    "rangerate_lidar_15",
    "rangerate_lidar_16",
    "rangerate_lidar_17",
    "rangerate_lidar_18",
    "rangerate_lidar_19",
    "rangerate_lidar_20",
    "fore_fore_dist",
    "fore_fore_relative_vel",
    "fore_fore_accel",
];

/// Index of a feature by name.
pub fn feature_index(name: &str) -> Option<usize> {
    FEATURE_NAMES.iter().position(|n| *n == name)
}

/// Fixed positions of the features that code reads back by meaning.
pub mod index {
    pub const OFFSET: usize = 0;
    pub const HEADING: usize = 1;
    pub const SPEED: usize = 2;
    pub const CURVATURE: usize = 5;
    pub const ACCEL: usize = 8;
    pub const TIMEGAP: usize = 14;
    pub const TIMEGAP_MISSING: usize = 15;
    pub const TTC: usize = 16;
    pub const TTC_MISSING: usize = 17;
    pub const IS_COLLIDING: usize = 18;
    pub const OUT_OF_LANE: usize = 19;
    pub const ROAD_EDGE_LEFT: usize = 21;
    pub const ROAD_EDGE_RIGHT: usize = 22;
    pub const LIDAR_RANGE: usize = 23;
    pub const LIDAR_RANGE_RATE: usize = 43;
    pub const FORE_FORE: usize = 63;
}

/// Censor values of the reference extractor.
pub const TIME_CENSOR: f64 = 30.0;
pub const FORE_FORE_CENSOR: f64 = 100.0;
/// The TTC of a leader whose box overlaps the ego's (layout 2).
pub const OVERLAP_TTC: f64 = 0.1;
/// How far ahead along the lanes the leader is searched: layout 1 centre to
/// centre, layout 2 (the reference) from the ego's front to the leader's rear.
pub const LEADER_RANGE: f64 = 100.0;
pub const REFERENCE_LEADER_RANGE: f64 = 250.0;
/// A lane-marker distance below this is "out of lane" (feature 20).
pub const OUT_OF_LANE_MARKER: f64 = -1.0;
/// Event thresholds (the paper's RAIL definitions).
pub const OFF_ROAD_EDGE: f64 = -0.1;
pub const HARD_BRAKE: f64 = -3.0;
/// Road-edge distances given to a vehicle that no lane carries.
const OFF_NETWORK_EDGE: f64 = -10.0;

/// What happened to a vehicle in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Events {
    /// Its box overlaps another vehicle's.
    pub collision: bool,
    /// In collision, and every box it overlaps is behind it (`LidarReading::
    /// struck_from_behind`): in a replayed background, by a car that cannot react.
    #[serde(default)]
    pub struck_from_behind: bool,
    /// Its centre is more than 0.1 m beyond a road edge (or no lane carries it).
    pub off_road: bool,
    /// Its acceleration is at or below -3 m/s^2.
    pub hard_brake: bool,
    /// It left the network (set by the environment).
    pub left_network: bool,
    /// It braked beyond the action box on its own in the step, where the
    /// box's braking could not have kept it off its leader
    /// (`dynamics::emergency_accel`; set by the environment).
    #[serde(default)]
    pub emergency_brake: bool,
    /// Its box overlaps only cars SUMO inserted onto it (`env::insertion`):
    /// not a collision (set by the environment).
    #[serde(default)]
    pub insertion_overlap: bool,
}

/// The observation of one vehicle plus what controllers and events need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub features: [f64; FEATURE_COUNT],
    pub events: Events,
    /// The vehicle ahead: bumper gap and its speed.
    pub leader: Option<(f64, f64)>,
    /// Speed limit of the lane the vehicle is on.
    pub lane_speed_limit: Option<f64>,
}

/// Observations of the vehicles at `egos` (scene indices), in parallel.
pub fn observe_all(scene: &Scene, road: &RoadNetwork, kinematics: &[Kinematics], egos: &[usize], layout: FeatureLayout) -> Vec<Observation> {
    egos.par_iter()
        .map_init(Vec::new, |scratch, &ego| observe(scene, road, kinematics, ego, scratch, layout))
        .collect()
}

/// The observation of scene vehicle `ego`. `scratch` is reused between calls.
pub fn observe(scene: &Scene, road: &RoadNetwork, kinematics: &[Kinematics], ego: usize, scratch: &mut Vec<usize>, layout: FeatureLayout) -> Observation {
    let me = &scene.vehicles()[ego];
    let s = &me.state;
    let kin = kinematics[ego];
    let mut f = [0.0; FEATURE_COUNT];

    // 1-8 and 20-23: lane-relative pose
    let (clearance, lane_speed_limit) = match me.position {
        Some(pos) => {
            f[index::OFFSET] = pos.frenet.offset;
            f[index::HEADING] = pos.frenet.heading;
            f[index::CURVATURE] = pos.frenet.curvature;
            (Some(road.clearance(&pos)), Some(road.lane(pos.lane).max_speed))
        }
        None => (None, None),
    };
    f[index::SPEED] = s.speed;
    f[3] = s.length;
    f[4] = s.width;
    let (ml, mr, rl, rr) = clearance
        .map(|c| (c.marker_left, c.marker_right, c.road_left, c.road_right))
        .unwrap_or((OFF_NETWORK_EDGE, OFF_NETWORK_EDGE, OFF_NETWORK_EDGE, OFF_NETWORK_EDGE));
    f[6] = ml;
    f[7] = mr;

    // 9-14: motion
    f[index::ACCEL] = kin.accel;
    f[9] = kin.jerk;
    f[10] = kin.turn_rate;
    f[11] = kin.angular_rate;
    f[12] = kin.frenet_turn_rate;
    f[13] = kin.frenet_angular_rate;

    // 15-18: time gap and time to collision with the leader
    let leader = leader_of(scene, road, ego, layout);
    set_times(&mut f, layout, leader.map(|l| (l.gap, time_gap_and_ttc(s, &scene.vehicles()[l.index].state, &l))));

    // 24-63: lidar; the same pass finds overlapping boxes
    let reading = lidar::scan(scene, ego, scratch, layout);
    f[index::LIDAR_RANGE..index::LIDAR_RANGE + BEAMS].copy_from_slice(&reading.range);
    f[index::LIDAR_RANGE_RATE..index::LIDAR_RANGE_RATE + BEAMS].copy_from_slice(&reading.range_rate);

    // 19: collision, by exact box overlap. Not SUMO's lane-based reports: SUMO
    // puts a car between two lanes on one of them, and reports a car beside it
    // on that lane as a collision (2/3 of the logged data's collision steps
    // when SUMO carried it, none of them boxes that touch).
    let collision = reading.overlap;
    f[index::IS_COLLIDING] = flag(collision);
    f[index::OUT_OF_LANE] = flag(ml < OUT_OF_LANE_MARKER || mr < OUT_OF_LANE_MARKER);
    f[20] = flag(s.speed < 0.0);
    f[index::ROAD_EDGE_LEFT] = rl;
    f[index::ROAD_EDGE_RIGHT] = rr;

    // 64-66: the vehicle two ahead
    match (layout, leader.and_then(|l| fore_fore_of(scene, road, &l, layout).map(|ll| (l, ll)))) {
        (FeatureLayout::V1, Some((l, ll))) => {
            let other = &scene.vehicles()[ll.index].state;
            let gap = l.distance + ll.distance - 0.5 * (s.length + other.length);
            f[index::FORE_FORE] = gap.min(FORE_FORE_CENSOR);
            f[index::FORE_FORE + 1] = other.speed - s.speed;
            f[index::FORE_FORE + 2] = kinematics[ll.index].accel;
        }
        (FeatureLayout::V2, Some((l, ll))) => {
            // from the ego's front to the other's front
            let other = &scene.vehicles()[ll.index].state;
            f[index::FORE_FORE] = l.distance + ll.distance - 0.5 * s.length + 0.5 * other.length;
            f[index::FORE_FORE + 1] = other.speed - s.speed;
            f[index::FORE_FORE + 2] = kinematics[ll.index].frenet_accel;
        }
        (_, None) => f[index::FORE_FORE] = FORE_FORE_CENSOR,
    }

    let events = Events {
        collision,
        struck_from_behind: reading.struck_from_behind,
        off_road: rl.min(rr) < OFF_ROAD_EDGE,
        hard_brake: kin.accel <= HARD_BRAKE,
        left_network: false,
        emergency_brake: false,
        insertion_overlap: false,
    };
    let leader = leader.map(|l| (l.gap, scene.vehicles()[l.index].state.speed));
    Observation { features: f, events, leader, lane_speed_limit }
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// Features 15-18 from the leader's (gap, (time gap, TTC)), if there is one.
fn set_times(f: &mut [f64; FEATURE_COUNT], layout: FeatureLayout, leader: Option<(f64, (Option<f64>, Option<f64>))>) {
    match layout {
        FeatureLayout::V1 => {
            set_censored(f, index::TIMEGAP, leader.and_then(|l| l.1 .0), TIME_CENSOR);
            set_censored(f, index::TTC, leader.and_then(|l| l.1 .1), TIME_CENSOR);
        }
        FeatureLayout::V2 => {
            // the reference's flags: the time gap is never "missing" (a censored 30), the
            // TTC only without a leader; a leader not closing in gives 30 with flag 0
            f[index::TIMEGAP] = match leader {
                Some((gap, (Some(_), _))) if gap <= 0.0 => 0.0,
                Some((_, (Some(t), _))) => t.min(TIME_CENSOR),
                _ => TIME_CENSOR,
            };
            f[index::TIMEGAP_MISSING] = 0.0;
            f[index::TTC] = match leader {
                Some((gap, _)) if gap <= 0.0 => OVERLAP_TTC,
                Some((_, (_, Some(t)))) => t.min(TIME_CENSOR),
                _ => TIME_CENSOR,
            };
            f[index::TTC_MISSING] = flag(leader.is_none());
        }
    }
}

/// Writes a censored value and its missing flag (the flag is at `i + 1`).
fn set_censored(f: &mut [f64; FEATURE_COUNT], i: usize, value: Option<f64>, censor: f64) {
    match value {
        Some(v) => {
            f[i] = v.clamp(0.0, censor);
            f[i + 1] = 0.0;
        }
        None => {
            f[i] = censor;
            f[i + 1] = 1.0;
        }
    }
}

/// The leader as the layout searches it: layout 1 within 100 m centre to
/// centre, layout 2 within 250 m from the ego's front to the leader's rear.
fn leader_of(scene: &Scene, road: &RoadNetwork, ego: usize, layout: FeatureLayout) -> Option<Leader> {
    match layout {
        FeatureLayout::V1 => scene.leader(road, ego, LEADER_RANGE),
        FeatureLayout::V2 => {
            let reach = REFERENCE_LEADER_RANGE + 0.5 * scene.vehicles()[ego].state.length + scene.max_radius();
            scene.leader(road, ego, reach).filter(|l| l.gap <= REFERENCE_LEADER_RANGE)
        }
    }
}

/// The vehicle ahead of the leader `l`: layout 1 within what is left of
/// 100 m, layout 2 within 250 m from the leader's rear to the other's front
/// (so that the two searches add up to the ego's front to the other's front).
fn fore_fore_of(scene: &Scene, road: &RoadNetwork, l: &Leader, layout: FeatureLayout) -> Option<Leader> {
    match layout {
        FeatureLayout::V1 => scene.leader(road, l.index, LEADER_RANGE.max(FORE_FORE_CENSOR) - l.distance),
        FeatureLayout::V2 => {
            let half = 0.5 * scene.vehicles()[l.index].state.length;
            scene.leader(road, l.index, REFERENCE_LEADER_RANGE).filter(|ll| ll.distance + half + 0.5 * scene.vehicles()[ll.index].state.length <= REFERENCE_LEADER_RANGE)
        }
    }
}

/// Time gap (gap over own speed) and time to collision (gap over closing
/// speed), each None when undefined.
fn time_gap_and_ttc(ego: &VehicleState, leader: &VehicleState, l: &Leader) -> (Option<f64>, Option<f64>) {
    let gap = l.gap.max(0.0);
    let timegap = (ego.speed > 0.0).then(|| gap / ego.speed);
    let closing = ego.speed - leader.speed;
    let ttc = (closing > 0.0).then(|| gap / closing);
    (timegap, ttc)
}

#[cfg(test)]
mod tests {
    use crate::math;
    use super::*;
    use crate::scene::tests::{car, road};
    use approx::assert_abs_diff_eq;

    #[test]
    fn names_are_unique_and_in_the_reference_order() {
        let mut seen = std::collections::HashSet::new();
        assert!(FEATURE_NAMES.iter().all(|n| seen.insert(*n)));
        assert_eq!(feature_index("lidar_1"), Some(index::LIDAR_RANGE));
        assert_eq!(feature_index("rangerate_lidar_1"), Some(index::LIDAR_RANGE_RATE));
        assert_eq!(feature_index("fore_fore_dist"), Some(index::FORE_FORE));
        assert_eq!(feature_index("timegap"), Some(index::TIMEGAP));
        assert_eq!(feature_index("is_colliding"), Some(index::IS_COLLIDING));
        assert_eq!(feature_index("distance_road_edge_right"), Some(index::ROAD_EDGE_RIGHT));
    }

    #[test]
    fn observation_of_a_hand_placed_scene() {
        let road = road();
        // ego on a_0 at x = 20, 0.3 m left of centre, heading 0.02, 10 m/s;
        // leader 20 m ahead at 6 m/s; the one ahead of it 30 m further at 7 m/s
        let mut ego = car(0, 20.0, 0.3, 0.02, 10.0);
        ego.lane_hint = Some(0);
        let states = vec![ego, car(1, 40.0, 0.0, 0.0, 6.0), car(2, 70.0, 0.0, 0.0, 7.0)];
        let scene = Scene::new(0.0, states, &road);
        let kin = MotionTracker::new(0.1).update(&scene);
        let o = observe(&scene, &road, &kin, 0, &mut Vec::new(), FeatureLayout::V1);
        let f = o.features;
        assert_abs_diff_eq!(f[index::OFFSET], 0.3, epsilon = 1e-12);
        assert_abs_diff_eq!(f[index::HEADING], 0.02, epsilon = 1e-12);
        assert_abs_diff_eq!(f[index::SPEED], 10.0);
        assert_abs_diff_eq!(f[6], 1.75 - 0.3, epsilon = 1e-12);
        assert_abs_diff_eq!(f[7], 1.75 + 0.3, epsilon = 1e-12);
        // road edges: the left lane a_1 adds 3.5 m on the left
        assert_abs_diff_eq!(f[index::ROAD_EDGE_LEFT], 1.45 + 3.5, epsilon = 1e-12);
        assert_abs_diff_eq!(f[index::ROAD_EDGE_RIGHT], 2.05, epsilon = 1e-12);
        // gap 16 m, time gap 1.6 s, closing at 4 m/s: TTC 4 s
        assert_abs_diff_eq!(f[index::TIMEGAP], 1.6, epsilon = 1e-9);
        assert_eq!(f[index::TIMEGAP_MISSING], 0.0);
        assert_abs_diff_eq!(f[index::TTC], 4.0, epsilon = 1e-9);
        assert_eq!(f[index::TTC_MISSING], 0.0);
        // two ahead: 50 m centre to centre, gap 46 m, 3 m/s slower than ego
        assert_abs_diff_eq!(f[index::FORE_FORE], 46.0, epsilon = 1e-9);
        assert_abs_diff_eq!(f[index::FORE_FORE + 1], -3.0, epsilon = 1e-9);
        assert_eq!(f[index::IS_COLLIDING], 0.0);
        assert_eq!(o.events, Events::default());
        assert_eq!(o.leader, Some((16.0, 6.0)));

        // the last car: nobody ahead within 100 m, so both times are missing and censored
        let o = observe(&scene, &road, &kin, 2, &mut Vec::new(), FeatureLayout::V1);
        assert_eq!(o.features[index::TIMEGAP], TIME_CENSOR);
        assert_eq!(o.features[index::TIMEGAP_MISSING], 1.0);
        assert_eq!(o.features[index::TTC_MISSING], 1.0);
        assert_eq!(o.features[index::FORE_FORE], FORE_FORE_CENSOR);
        // the leader drives faster than its follower (car 1 -> car 2): no TTC
        let o = observe(&scene, &road, &kin, 1, &mut Vec::new(), FeatureLayout::V1);
        assert_eq!(o.features[index::TTC_MISSING], 1.0);
        assert_eq!(o.features[index::TIMEGAP_MISSING], 0.0);
    }

    #[test]
    fn events_collision_off_road_hard_brake() {
        let road = road();
        let mut braking = car(0, 20.0, 0.0, 0.0, 10.0);
        braking.accel = -3.5;
        let states = vec![braking, car(1, 23.0, 0.5, 0.0, 10.0), car(2, 60.0, -2.0, 0.0, 10.0)];
        let scene = Scene::new(0.0, states, &road);
        let kin = MotionTracker::new(0.1).update(&scene);
        let all = observe_all(&scene, &road, &kin, &[0, 1, 2], FeatureLayout::V2);
        assert!(all[0].events.collision && all[1].events.collision && !all[2].events.collision);
        assert!(all[0].events.hard_brake && !all[1].events.hard_brake);
        assert_eq!(all[0].features[index::IS_COLLIDING], 1.0);
        // car 2: 2.0 m right of the right lane's centre: 0.25 m beyond the road edge
        assert!(all[2].events.off_road && !all[0].events.off_road);
        assert_abs_diff_eq!(all[2].features[index::ROAD_EDGE_RIGHT], -0.25, epsilon = 1e-12);
        // parallel results equal serial ones
        let serial: Vec<Observation> = (0..3).map(|i| observe(&scene, &road, &kin, i, &mut Vec::new(), FeatureLayout::V2)).collect();
        assert_eq!(all, serial);
    }

    /// One straight lane 600 m long (for the reference's 250 m searches).
    fn long_lane() -> RoadNetwork {
        RoadNetwork::new(&[crate::road::tests::straight("c_0", "c", 0, 0.0, 0.0, 600.0, vec![])]).unwrap()
    }

    fn observe_v2(states: Vec<VehicleState>, road: &RoadNetwork, ego: usize) -> [f64; FEATURE_COUNT] {
        let scene = Scene::new(0.0, states, road);
        let kin = MotionTracker::new(0.1).update(&scene);
        observe(&scene, road, &kin, ego, &mut Vec::new(), FeatureLayout::V2).features
    }

    #[test]
    fn layout_2_time_gap_flag_is_never_set_and_a_touching_leader_gives_zero() {
        let road = long_lane();
        // no leader: a censored 30 with flag 0 (layout 1: flag 1)
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0)], &road, 0);
        assert_eq!((f[index::TIMEGAP], f[index::TIMEGAP_MISSING]), (TIME_CENSOR, 0.0));
        // standing: 30, flag 0
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 0.0), car(1, 40.0, 0.0, 0.0, 0.0)], &road, 0);
        assert_eq!((f[index::TIMEGAP], f[index::TIMEGAP_MISSING]), (TIME_CENSOR, 0.0));
        // boxes touching along the lane (gap 0): time gap 0
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 24.0, 0.0, 0.0, 5.0)], &road, 0);
        assert_eq!(f[index::TIMEGAP], 0.0);
    }

    #[test]
    fn layout_2_ttc_flag_means_no_leader_and_overlap_gives_a_tenth() {
        let road = long_lane();
        // a leader pulling away: 30 with flag 0 (layout 1 said "missing")
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 40.0, 0.0, 0.0, 12.0)], &road, 0);
        assert_eq!((f[index::TTC], f[index::TTC_MISSING]), (TIME_CENSOR, 0.0));
        // no leader: 30 with flag 1
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0)], &road, 0);
        assert_eq!((f[index::TTC], f[index::TTC_MISSING]), (TIME_CENSOR, 1.0));
        // closing in: gap / closing speed, capped at 30
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 40.0, 0.0, 0.0, 6.0)], &road, 0);
        assert_abs_diff_eq!(f[index::TTC], 4.0, epsilon = 1e-9);
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 200.0, 0.0, 0.0, 9.9)], &road, 0);
        assert_eq!(f[index::TTC], TIME_CENSOR);
        // overlapping boxes: 0.1
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 23.0, 0.0, 0.0, 5.0)], &road, 0);
        assert_eq!(f[index::TTC], OVERLAP_TTC);
    }

    #[test]
    fn layout_2_leaders_are_searched_250_m_and_the_one_two_ahead_front_to_front() {
        let road = long_lane();
        // the leader 200 m ahead (gap 196 m): found (layout 1 stopped at 100 m)
        let states = vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 220.0, 0.0, 0.0, 6.0), car(2, 400.0, 0.0, 0.0, 7.0)];
        let f = observe_v2(states.clone(), &road, 0);
        assert_abs_diff_eq!(f[index::TIMEGAP], 19.6, epsilon = 1e-9);
        // two ahead: ego front (22) to its front (402), not capped at 100
        assert_abs_diff_eq!(f[index::FORE_FORE], 380.0, epsilon = 1e-9);
        assert_abs_diff_eq!(f[index::FORE_FORE + 1], -3.0, epsilon = 1e-9);
        let scene = Scene::new(0.0, states, &road);
        let kin = MotionTracker::new(0.1).update(&scene);
        let v1 = observe(&scene, &road, &kin, 0, &mut Vec::new(), FeatureLayout::V1).features;
        assert_eq!((v1[index::TIMEGAP_MISSING], v1[index::FORE_FORE]), (1.0, FORE_FORE_CENSOR));
        // a leader 300 m ahead is beyond the reference's reach: none, two ahead 100
        let f = observe_v2(vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 330.0, 0.0, 0.0, 6.0)], &road, 0);
        assert_eq!((f[index::TTC_MISSING], f[index::FORE_FORE]), (1.0, FORE_FORE_CENSOR));
    }

    #[test]
    fn layout_2_acceleration_two_ahead_is_that_of_its_speed_along_the_lane() {
        let road = long_lane();
        let mut tracker = MotionTracker::new(0.1);
        // the car two ahead keeps 10 m/s but turns 0.3 rad off the lane: along the lane
        // it slows from 10 to 10 cos(0.3) in one step
        let before = vec![car(0, 20.0, 0.0, 0.0, 10.0), car(1, 40.0, 0.0, 0.0, 10.0), car(2, 60.0, 0.0, 0.0, 10.0)];
        tracker.update(&Scene::new(0.0, before, &road));
        let after = vec![car(0, 21.0, 0.0, 0.0, 10.0), car(1, 41.0, 0.0, 0.0, 10.0), car(2, 61.0, 0.0, 0.3, 10.0)];
        let scene = Scene::new(0.1, after, &road);
        let kin = tracker.update(&scene);
        let f = observe(&scene, &road, &kin, 0, &mut Vec::new(), FeatureLayout::V2).features;
        assert_abs_diff_eq!(f[index::FORE_FORE + 2], (10.0 * math::cos(0.3f64) - 10.0) / 0.1, epsilon = 1e-9);
        let f = observe(&scene, &road, &kin, 0, &mut Vec::new(), FeatureLayout::V1).features;
        assert_abs_diff_eq!(f[index::FORE_FORE + 2], 0.0, epsilon = 1e-9);
    }
}
