//! Surrogate safety measures of one vehicle in a scene, whoever drives it (a
//! sweep's system under test may be one of SUMO's drivers): whether its box
//! overlaps another's, the time to collision with its leader along its
//! lanes, and the post-encroachment time behind that leader.
//!
//! On a highway the encroachment point of a following encounter is where the
//! leader's rear is now: the post-encroachment time is the time until the
//! ego's front reaches it, gap / speed at the speeds of the moment (a cut-in
//! makes it small at once, before any closing speed shows in the TTC).
use crate::road::RoadNetwork;
use crate::scene::Scene;

use super::lidar::boxes_overlap;

/// How far ahead a leader is looked for, m (a TTC or PET beyond it is
/// infinite for every threshold a sweep uses).
pub const LEADER_RANGE: f64 = 200.0;

/// One vehicle's measures at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// The scene index of a vehicle whose box overlaps this one's (the first found).
    pub colliding_with: Option<usize>,
    /// Time to collision with the leader, s: gap / closing speed; infinite
    /// when not closing or without a leader.
    pub ttc: f64,
    /// Post-encroachment time behind the leader, s; infinite when standing
    /// or without a leader.
    pub pet: f64,
    /// The leader's scene index.
    pub leader: Option<usize>,
}

/// The measures of scene vehicle `i`.
pub fn measure(scene: &Scene, road: &RoadNetwork, i: usize) -> Safety {
    let vehicles = scene.vehicles();
    let footprints = scene.footprints();
    let me = &vehicles[i].state;
    let mut near = Vec::new();
    scene.near(me.x, me.y, me.radius() + scene.max_radius(), &mut near);
    let colliding_with = near.iter().copied().filter(|&j| j != i).find(|&j| footprints[i].on_one_level(&footprints[j]) && boxes_overlap(&footprints[i], &footprints[j]));
    let (mut ttc, mut pet, mut leader) = (f64::INFINITY, f64::INFINITY, None);
    if let Some(l) = scene.leader(road, i, LEADER_RANGE) {
        let gap = l.gap.max(0.0);
        let closing = me.speed - vehicles[l.index].state.speed;
        if closing > 1e-9 {
            ttc = gap / closing;
        }
        if me.speed > 1e-9 {
            pet = gap / me.speed;
        }
        leader = Some(l.index);
    }
    Safety { colliding_with, ttc, pet, leader }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::{car, road};

    #[test]
    fn ttc_and_pet_behind_a_slower_leader_and_none_when_opening() {
        let road = road();
        // cars 4 m long: car 0 at x = 10 doing 20 m/s, car 1 at x = 30 doing 15: gap 16 m
        let scene = Scene::new(0.0, vec![car(0, 10.0, 0.0, 0.0, 20.0), car(1, 30.0, 0.0, 0.0, 15.0)], &road);
        let s = measure(&scene, &road, 0);
        assert_eq!((s.colliding_with, s.leader), (None, Some(1)));
        assert!((s.ttc - 16.0 / 5.0).abs() < 1e-9 && (s.pet - 16.0 / 20.0).abs() < 1e-9, "{s:?}");
        // the leader has nobody ahead: infinite both
        let s = measure(&scene, &road, 1);
        assert!(s.ttc.is_infinite() && s.pet.is_infinite() && s.leader.is_none());
        // a faster leader: no TTC, but the PET stands
        let scene = Scene::new(0.0, vec![car(0, 10.0, 0.0, 0.0, 20.0), car(1, 30.0, 0.0, 0.0, 25.0)], &road);
        let s = measure(&scene, &road, 0);
        assert!(s.ttc.is_infinite() && (s.pet - 0.8).abs() < 1e-9);
    }

    #[test]
    fn overlapping_boxes_collide_in_any_lane() {
        let road = road();
        // car 1 half a metre into car 0's side from the next lane
        let scene = Scene::new(0.0, vec![car(0, 50.0, 0.0, 0.0, 20.0), car(1, 51.0, 1.5, 0.0, 20.0), car(2, 80.0, 3.5, 0.0, 20.0)], &road);
        assert_eq!(measure(&scene, &road, 0).colliding_with, Some(1));
        assert_eq!(measure(&scene, &road, 1).colliding_with, Some(0));
        assert_eq!(measure(&scene, &road, 2).colliding_with, None);
    }

    #[test]
    fn cars_on_a_bridge_over_the_road_neither_collide_nor_see_each_other() {
        use crate::road::tests::straight;
        use crate::road::LaneSpec;
        // a ramp's lead crossing the motorway lane at 90 degrees, and a junction lane crossing it too
        let across = |id: &str, internal: bool| LaneSpec { id: id.into(), edge: id.into(), internal, shape: vec![[50.0, -50.0], [50.0, 50.0]], length: 100.0, ..straight(id, id, 0, 0.0, 0.0, 100.0, vec![]) };
        let road = RoadNetwork::new(&[straight("m_0", "m", 0, 0.0, 0.0, 100.0, vec![]), across("r_0", false), across(":j_0", true)]).unwrap();
        let north = std::f64::consts::FRAC_PI_2;
        let mut on_ramp = car(1, 50.0, 0.5, north, 10.0);
        on_ramp.lane_hint = Some(1);
        let scene = Scene::new(0.0, vec![car(0, 50.0, 0.0, 0.0, 20.0), on_ramp], &road);
        assert!(scene.vehicles().iter().all(|v| v.position.is_some()), "both located");
        assert_eq!(measure(&scene, &road, 0).colliding_with, None);
        let reading = crate::features::lidar::scan(&scene, 0, &mut Vec::new(), crate::features::FeatureLayout::V2);
        assert!(!reading.overlap && reading.range.iter().all(|&r| r >= crate::features::MAX_RANGE), "{reading:?}");
        // the same crossing inside a junction is on one level
        let mut in_junction = car(1, 50.0, 0.5, north, 10.0);
        in_junction.lane_hint = Some(2);
        let scene = Scene::new(0.0, vec![car(0, 50.0, 0.0, 0.0, 20.0), in_junction], &road);
        assert_eq!(measure(&scene, &road, 0).colliding_with, Some(1));
        // and two cars on one lane, one slewed across it (not a bridge: under 45 degrees), touch
        let scene = Scene::new(0.0, vec![car(0, 50.0, 0.0, 0.0, 20.0), car(1, 52.0, 0.5, 0.5, 20.0)], &road);
        assert_eq!(measure(&scene, &road, 0).colliding_with, Some(1));
    }
}
