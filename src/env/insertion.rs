//! Overlaps that SUMO's insertion made, not a driver. SUMO puts a car it
//! inserts on one lane and checks only that lane's cars; a controlled car
//! changing lanes has its box across two, and SUMO sees it on one of them.
//! A car inserted (`departPos="random"`, a flow's next car) beside or just
//! behind it overlaps its box at once or within a few steps, too soon for
//! either to do anything: on the generated highways half of IDM + MOBIL's
//! collisions at full control were these. An overlap that begins within
//! `GRACE` of one car's insertion is an insertion overlap, for both cars, for
//! as long as the two boxes keep overlapping; any other is a collision.
use std::collections::{HashMap, HashSet};

use crate::features::boxes_overlap;
use crate::scene::{Scene, VehicleKey};

/// s: how long after its insertion an overlap is still the insertion's (the
/// time a driver takes to react).
pub const GRACE: f64 = 1.0;

/// When each car was first seen, and the pairs of cars whose overlap began
/// within `GRACE` of one of them being inserted.
#[derive(Debug, Clone, Default)]
pub struct InsertionOverlaps {
    first_seen: HashMap<VehicleKey, f64>,
    pairs: HashSet<(VehicleKey, VehicleKey)>,
}

impl InsertionOverlaps {
    /// Notes the cars of a scene (the first scene's cars count as there
    /// before it: none of them was inserted onto anybody).
    pub fn note(&mut self, scene: &Scene) {
        let start = if self.first_seen.is_empty() { f64::NEG_INFINITY } else { scene.time };
        for v in scene.vehicles() {
            self.first_seen.entry(v.state.key).or_insert(start);
        }
    }

    /// Of the `colliding` cars (key, scene index), those whose every
    /// overlapping box is a car inserted within `GRACE` (one not noted yet
    /// was inserted in this step) or one they already overlapped that way.
    /// The pairs that no longer overlap are forgotten.
    pub fn judge(&mut self, scene: &Scene, colliding: &[(VehicleKey, usize)]) -> HashSet<VehicleKey> {
        let mut pairs = HashSet::new();
        let mut excused = HashSet::new();
        let mut near = Vec::new();
        let footprints = scene.footprints();
        let new = |k: VehicleKey| self.first_seen.get(&k).map_or(true, |&t| scene.time - t < GRACE - 1e-9);
        for &(key, i) in colliding {
            let me = &footprints[i];
            scene.near(me.x, me.y, me.radius + scene.max_radius(), &mut near);
            let partners: Vec<VehicleKey> = near.iter().filter(|&&j| j != i && me.on_one_level(&footprints[j]) && boxes_overlap(me, &footprints[j])).map(|&j| scene.vehicles()[j].state.key).collect();
            let inserted = |p: &VehicleKey| new(*p) || new(key) || self.pairs.contains(&(key, *p));
            if !partners.is_empty() && partners.iter().all(inserted) {
                excused.insert(key);
                for p in partners {
                    pairs.insert((key, p));
                    pairs.insert((p, key));
                }
            }
        }
        self.pairs = pairs;
        excused
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::{car, road};

    #[test]
    fn an_overlap_soon_after_an_insertion_is_the_insertion_s_while_it_lasts() {
        let road = road();
        let key = VehicleKey;
        let mut overlaps = InsertionOverlaps::default();
        // cars 0 and 1 there from the start
        let two = vec![car(0, 50.0, 0.0, 0.0, 20.0), car(1, 80.0, 0.0, 0.0, 20.0)];
        overlaps.note(&Scene::new(0.0, two.clone(), &road));
        // at 5 s SUMO inserts car 2 beside car 0, half on its lane
        let cars = |t: f64, x2: f64| Scene::new(t, two.iter().copied().chain([car(2, x2, 1.5, 0.0, 20.0)]).collect(), &road);
        let scene = cars(5.0, 51.0);
        assert_eq!(overlaps.judge(&scene, &[(key(0), 0)]), [key(0)].into_iter().collect());
        overlaps.note(&scene);
        // the same overlap later on is still the insertion's, for both
        assert_eq!(overlaps.judge(&cars(7.0, 51.5), &[(key(0), 0), (key(2), 2)]).len(), 2);
        // once apart, a new overlap of the same cars, past the grace, is a collision
        assert!(overlaps.judge(&cars(7.1, 60.0), &[]).is_empty());
        assert!(overlaps.judge(&cars(7.2, 51.0), &[(key(0), 0)]).is_empty());
        // and an overlap of two cars there before always is
        let mut fresh = InsertionOverlaps::default();
        let scene = Scene::new(0.0, vec![car(0, 50.0, 0.0, 0.0, 20.0), car(1, 51.0, 1.5, 0.0, 20.0)], &road);
        fresh.note(&scene);
        assert!(fresh.judge(&Scene::new(0.1, scene.vehicles().iter().map(|v| v.state).collect(), &road), &[(key(0), 0)]).is_empty());
        // an overlap that begins within the grace of an insertion is the insertion's too
        let scene = cars(9.0, 70.0);
        let mut later = InsertionOverlaps::default();
        later.note(&Scene::new(0.0, two.clone(), &road));
        later.note(&scene);
        assert_eq!(later.judge(&cars(9.5, 78.0), &[(key(1), 1)]).len(), 1);
        assert!(later.judge(&cars(10.5, 70.0), &[]).is_empty());
        assert!(later.judge(&cars(10.6, 78.0), &[(key(1), 1)]).is_empty(), "past the grace");
    }
}
