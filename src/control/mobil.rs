//! IDM + MOBIL, the paper's rule-based baseline: IDM for the speed, MOBIL
//! (Kesting, Treiber and Helbing 2007, "General lane-changing model MOBIL for
//! car-following models") for the choice of lane, plus strategic changes that
//! keep a car on its route (SUMO's best lanes say which lanes continue it).
//! A change is driven through the turn-rate channel: the lateral target moves
//! to the next lane's centre and the lane-centering law steers there, inside
//! the action box. Speeds respect the curvature ahead and the end of a lane
//! (see `idm.rs`).
use std::collections::HashMap;

use serde::Deserialize;

use super::idm::{IdmController, IdmParams};
use super::{ControlError, Controller};
use crate::dynamics::Action;
use crate::env::AgentStep;
use crate::features::context::{DrivingContext, LaneView, Neighbour};
use crate::features::index;
use crate::road::LaneIndex;
use crate::scene::VehicleKey;

/// MOBIL's parameters and those of the lane-change manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MobilParams {
    /// Weight of the others' advantage against one's own (0: selfish, 1: altruistic).
    pub politeness: f64,
    /// Advantage a change must bring, m/s^2.
    pub threshold: f64,
    /// The deceleration a change may impose on the new follower at most, m/s^2 (safety).
    pub safe_decel: f64,
    /// Extra advantage for the right lane (keep-right), m/s^2; negative favours the left.
    pub right_bias: f64,
    /// Smallest gap to the new leader and the new follower, m.
    pub min_gap: f64,
    /// Seconds after a change before the next discretionary one.
    pub cooldown: f64,
    /// Lateral convergence rate while changing lane, 1/s.
    pub lateral_gain: f64,
    /// A route change becomes urgent this far before its lane stops carrying the car, m:
    /// from there on the braking it may ask of the new follower rises to `forced_decel`.
    pub urgency_distance: f64,
    /// The braking a change that must be made now may ask of the new follower, m/s^2 (how
    /// drivers force in at a lane's end; SUMO's drivers brake up to 4.5 by default).
    pub forced_decel: f64,
    /// The time gap a change that must be made now may leave the new follower, s: a driver
    /// lets a merging car in closer than it would follow (SUMO's followers close up to their
    /// own `tau`, 1 s by default, by braking gently).
    pub forced_headway: f64,
}

impl Default for MobilParams {
    fn default() -> Self {
        MobilParams {
            politeness: 0.3,
            threshold: 0.2,
            safe_decel: 2.5,
            right_bias: 0.1,
            min_gap: 2.0,
            cooldown: 3.0,
            lateral_gain: 0.7,
            urgency_distance: 250.0,
            forced_decel: 4.5,
            forced_headway: 0.6,
        }
    }
}

/// s: the driving a needed lane change is planned over (`change_distance`).
const CHANGE_TIME: f64 = 10.0;

/// A lane change under way.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LaneChange {
    /// +1 left, -1 right.
    direction: i32,
    from: LaneIndex,
    target: LaneIndex,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct DriverState {
    change: Option<LaneChange>,
    /// Policy steps since the last change ended (or since taken over).
    since_change: u32,
}

pub struct IdmMobilController {
    idm: IdmController,
    mobil: MobilParams,
    drivers: HashMap<VehicleKey, DriverState>,
    /// The controlled cars the last `act` asked to let a merging car in.
    yielding: Vec<VehicleKey>,
}

/// Which side a lane is on: +1 left, -1 right.
fn side(context: &DrivingContext, direction: i32) -> Option<&LaneView> {
    if direction > 0 {
        context.left.as_ref()
    } else {
        context.right.as_ref()
    }
}

/// Where `lane` stops carrying the route while a change to the lanes that
/// do is still to be made (m from the ego's centre): the car stops there,
/// as SUMO's drivers wait at that point for a gap (one that drove on missed
/// its exit); standing there, it goes back to SUMO (`stranded`).
fn route_end(lane: &LaneView) -> Option<f64> {
    (lane.route_offset != 0 && lane.route_remaining.is_finite()).then_some(lane.route_remaining.max(0.0))
}

/// m/s²: the braking a car plans for its route's end (a comfortable one).
const ROUTE_END_DECEL: f64 = 2.0;
/// m: how near its lane's centre a car must be to stop for its route's end.
const ROUTE_END_CENTRED: f64 = 0.5;

/// The highest acceleration of a car at speed `v` that is to stop within
/// `room` m: none (infinite) until stopping there takes `ROUTE_END_DECEL`,
/// then the constant braking that stops it there. It brakes only on the
/// last metres (IDM's standing obstacle slows a car at 25 m/s from 200 m
/// out, and a car slowed far from the end must find its gap at a crawl).
fn stop_before(v: f64, room: f64) -> f64 {
    let v = v.max(0.0);
    if room <= 0.0 {
        // (stop within the step: the action box bounds it)
        return -v / crate::dynamics::POLICY_STEP;
    }
    let needed = v * v / (2.0 * room);
    if needed >= ROUTE_END_DECEL {
        -needed
    } else {
        f64::INFINITY
    }
}

/// The urgency (see `urgency`) up to which a change waits for the cars
/// `beside_beyond` and `beside_behind_the_change` name: a discretionary
/// change, and a needed one while the place it must be made is farther than
/// `change_distance`; past that the road's need comes first (waiting longer
/// left cars to miss their exits or stop at a lane's end, where SUMO's cars
/// ran into them).
const WAIT_URGENCY: f64 = 0.0;

/// Whether a car alongside in the lane beyond `target` may change into it
/// too (`LaneView::beyond_may_change`: SUMO's drivers change within one
/// step, seeing the ego on its own lane until its centre crosses), so that
/// a change toward `target` at urgency `u` waits (`u` up to `WAIT_URGENCY`).
/// Seen as the change starts and while the car's centre has not crossed.
fn beside_beyond(target: &LaneView, u: f64) -> bool {
    target.beyond_may_change && u <= WAIT_URGENCY
}

/// Whether a SUMO-driven car is alongside on the lane on the other side of
/// the ego's (away from `direction`): SUMO's drivers change into the lane
/// the ego leaves as soon as its centre has crossed, onto the part of its
/// box still there. A change that can wait (urgency `u` up to `WAIT_URGENCY`)
/// waits for it; controlled cars do not jump, and waiting for them jammed a lane
/// drop at full control.
fn beside_behind_the_change(c: &DrivingContext, direction: i32, u: f64) -> bool {
    u <= WAIT_URGENCY && side(c, -direction).is_some_and(|o| o.sumo_alongside)
}

impl IdmMobilController {
    pub fn new(idm: IdmParams, mobil: MobilParams) -> Self {
        IdmMobilController { idm: IdmController::new(idm), mobil, drivers: HashMap::new(), yielding: Vec::new() }
    }

    pub fn idm(&self) -> &IdmController {
        &self.idm
    }

    /// IDM acceleration of a vehicle at speed `v` behind `leader` on a lane limited to `limit`.
    fn follow(&self, v: f64, limit: f64, leader: Option<Neighbour>) -> f64 {
        self.idm.accel(v, self.idm.desired_speed(limit), leader.map(|l| (l.gap, l.speed)))
    }

    /// How a change may press the new follower at urgency `u` (0: MOBIL's
    /// discretionary bound, 1: a change that must be made now): the braking it
    /// may ask (m/s^2) and the time gap it may leave (s).
    fn insistence(&self, u: f64) -> (f64, f64) {
        let m = &self.mobil;
        let headway = self.idm.params().time_headway;
        (m.safe_decel + u * (m.forced_decel - m.safe_decel).max(0.0), headway + u * (m.forced_headway - headway).min(0.0))
    }

    /// Whether a change to `lane` is safe: gaps to the new leader and follower,
    /// and the follower's braking for the ego. In a standstill (a queue at a
    /// lane's end, zipper-wise) half a metre to a stopped follower is enough:
    /// nobody has to brake.
    fn safe(&self, lane: &LaneView, v: f64) -> bool {
        self.safe_with(lane, v, 0.0)
    }

    /// `safe` at urgency `u` (see `insistence`).
    fn safe_with(&self, lane: &LaneView, v: f64, u: f64) -> bool {
        let (decel, headway) = self.insistence(u);
        let crawling = v < 2.0 && lane.follower.map_or(true, |f| f.speed < 1.0);
        let min_gap = if crawling { 0.5 } else { self.mobil.min_gap };
        let gaps_ok = lane.leader.map_or(true, |l| l.gap > min_gap) && lane.follower.map_or(true, |f| f.gap > min_gap);
        if crawling {
            return gaps_ok;
        }
        let follower_ok = lane.follower.map_or(true, |f| self.idm.accel_with_headway(f.speed, self.idm.desired_speed(lane.speed_limit), Some((f.gap, v)), headway) >= -decel);
        // nor into a gap behind a slower car closer than the ego could brake
        // for at the same bound (a forced change took cars in 4 m behind one
        // 5 m/s slower)
        let leader_ok = lane.leader.map_or(true, |l| self.idm.accel_with_headway(v, self.idm.desired_speed(lane.speed_limit), Some((l.gap, l.speed)), headway) >= -decel);
        gaps_ok && follower_ok && leader_ok
    }

    /// MOBIL's incentive to change to `target` (positive: worth it), before the threshold.
    fn incentive(&self, c: &DrivingContext, target: &LaneView, v: f64, own_accel: f64) -> f64 {
        let mine = self.idm.accel_with_obstacle(v, self.idm.desired_speed(target.speed_limit), target.leader.map(|l| (l.gap, l.speed)), target.lane_end, c.length) - own_accel;
        let ego = |gap: f64| Neighbour { key: VehicleKey(-1), gap, speed: v };
        // the new follower: behind its leader now, behind the ego after
        let new_follower = target.follower.map_or(0.0, |f| {
            let now = self.follow(f.speed, target.speed_limit, target.leader.map(|l| Neighbour { gap: l.gap + f.gap + 5.0, ..l }));
            let after = self.follow(f.speed, target.speed_limit, Some(ego(f.gap)));
            after - now
        });
        // the old follower: behind the ego now, behind the ego's leader after
        let old_follower = c.own.follower.map_or(0.0, |f| {
            let now = self.follow(f.speed, c.own.speed_limit, Some(ego(f.gap)));
            let after = self.follow(f.speed, c.own.speed_limit, c.own.leader.map(|l| Neighbour { gap: l.gap + f.gap + 5.0, ..l }));
            after - now
        });
        mine + self.mobil.politeness * (new_follower + old_follower)
    }

    /// The direction the route needs the ego to change to (toward the lanes
    /// that continue it, or away from a lane that ends), if any.
    fn needed(&self, c: &DrivingContext) -> Option<i32> {
        if c.own.route_offset != 0 {
            Some(c.own.route_offset.signum())
        } else if c.own.lane_end.is_some() {
            // no route to say: away from the end, to a side that goes on
            [1, -1].into_iter().find(|&d| side(c, d).is_some_and(|l| l.lane_end.is_none()))
        } else {
            None
        }
    }

    /// Whether the last `act` asked this car to let a merging car in.
    pub(super) fn is_yielding(&self, key: VehicleKey) -> bool {
        self.yielding.contains(&key)
    }

    /// Whether the road forces a change on the ego at speed `v` now: one is
    /// needed and the place where it must be made is within `change_distance`.
    pub(super) fn change_forced(&self, c: &DrivingContext, v: f64) -> bool {
        self.needed(c).is_some() && self.urgency(c, v) > 0.0
    }

    /// How far before the place where its lane stops carrying it a car at
    /// speed `v` that needs `changes` lane changes begins to insist on them:
    /// `urgency_distance`, or `CHANGE_TIME` s of driving if that is more, per
    /// change (SUMO's drivers too look further ahead the more changes they
    /// need and the faster they go; 250 m alone left a car at 33 m/s needing
    /// three changes to an exit 8 s for them).
    pub fn change_distance(&self, v: f64, changes: u32) -> f64 {
        self.mobil.urgency_distance.max(v.max(0.0) * CHANGE_TIME) * changes.max(1) as f64
    }

    /// How urgent a needed change is: 0 far from where it must be done,
    /// rising to 1 over the last `change_distance` metres.
    fn urgency(&self, c: &DrivingContext, v: f64) -> f64 {
        let remaining = c.own.route_remaining.min(c.own.lane_end.unwrap_or(f64::INFINITY));
        (1.0 - remaining / self.change_distance(v, c.own.route_offset.unsigned_abs())).clamp(0.0, 1.0)
    }

    /// The lane change the ego should start now, if any: a needed change when
    /// safe, else MOBIL's discretionary choice.
    fn decide(&self, c: &DrivingContext, v: f64, own_accel: f64) -> Option<i32> {
        if let Some(needed) = self.needed(c) {
            let target = side(c, needed)?;
            let u = self.urgency(c, v);
            return (self.safe_with(target, v, u) && !beside_beyond(target, u) && !beside_behind_the_change(c, needed, u)).then_some(needed);
        }
        let mut best: Option<(f64, i32)> = None;
        for direction in [1, -1] {
            let Some(target) = side(c, direction) else { continue };
            // a discretionary change never leaves the route, nor goes into a lane that ends,
            // nor starts beside someone two lanes over who may be heading for the same lane
            if target.route_offset != 0 || target.lane_end.is_some() || target.route_remaining < c.own.route_remaining.min(self.change_distance(v, 1)) || target.beyond_alongside.is_some() || beside_behind_the_change(c, direction, 0.0) {
                continue;
            }
            let bias = if direction < 0 { self.mobil.right_bias } else { -self.mobil.right_bias };
            let gain = self.incentive(c, target, v, own_accel) + bias - self.mobil.threshold;
            if gain > 0.0 && self.safe(target, v) && best.map_or(true, |(g, _)| gain > g) {
                best = Some((gain, direction));
            }
        }
        best.map(|(_, d)| d)
    }

    /// The courtesy a blocked change asks of the vehicle behind in the target
    /// lane: (that vehicle, the ego as a leader it should keep a gap to).
    fn courtesy(&self, a: &AgentStep, state: &DriverState) -> Option<(VehicleKey, Neighbour)> {
        let c = a.context.as_ref()?;
        if state.change.is_some() {
            return None;
        }
        let target = side(c, self.needed(c)?)?;
        let follower = target.follower?;
        let v = a.observation.features[index::SPEED];
        (!self.safe_with(target, v, self.urgency(c, v))).then_some((follower.key, Neighbour { key: a.key, gap: follower.gap, speed: v }))
    }

    /// The ego's action and its next state. `yield_to`: a controlled car in
    /// a neighbouring lane that must change in front of the ego (it is kept
    /// as a leader, so that a gap opens).
    fn drive(&self, a: &AgentStep, mut state: DriverState, yield_to: Option<Neighbour>) -> (Action, DriverState) {
        let f = &a.observation.features;
        let v = f[index::SPEED];
        let Some(c) = a.context.as_ref() else {
            // nothing to change lanes by: plain IDM
            return (self.idm.action(a), state);
        };
        let cruise = self.idm.cruise_speed(c, v);
        // (a car between two lanes does not stop for its route's end: standing
        // there, SUMO's cars on the other lane, which see it on one, run into it)
        let centred = c.steer.offset.abs() < ROUTE_END_CENTRED;
        let obstacle = |lane: &LaneView| {
            let idm = self.idm.accel_with_obstacle(v, cruise.min(self.idm.desired_speed(lane.speed_limit)), lane.leader.map(|l| (l.gap, l.speed)), lane.lane_end, c.length);
            idm.min(route_end(lane).filter(|_| centred).map_or(f64::INFINITY, |d| stop_before(v, d - 0.5 * c.length - 1.0)))
        };
        let mut accel = obstacle(&c.own);
        // leave room for a neighbour about to change in ahead
        accel = self.idm.make_room(v, cruise.min(self.idm.desired_speed(c.own.speed_limit)), c.cut_in, accel);
        if let Some(y) = yield_to {
            // hold back a few metres more than IDM would, so that the merging car fits in
            accel = accel.min(self.follow(v, c.own.speed_limit, Some(Neighbour { gap: (y.gap - 3.0).max(0.1), ..y })));
        }
        state.since_change = state.since_change.saturating_add(1);
        // a change under way: finished once on the target lane and near its centre, abandoned when it stops being safe
        if let Some(change) = state.change {
            if c.own.lane == change.target {
                if c.steer.offset.abs() < 0.3 {
                    state.change = None;
                    state.since_change = 0;
                }
            } else if c.own.lane != change.from || side(c, change.direction).map_or(true, |t| t.lane != change.target || !self.safe_with(t, v, self.urgency(c, v)) || beside_beyond(t, self.urgency(c, v)) || beside_behind_the_change(c, change.direction, self.urgency(c, v))) {
                state.change = None;
            }
        }
        let cooled = state.since_change as f64 * 0.1 >= self.mobil.cooldown;
        if state.change.is_none() && (cooled || c.own.route_offset != 0 || c.own.lane_end.is_some()) {
            if let Some(direction) = self.decide(c, v, accel) {
                let target = side(c, direction).expect("decide picks an existing lane").lane;
                state.change = Some(LaneChange { direction, from: c.own.lane, target });
            }
        }
        // a needed change that no gap allows yet: fall behind a car alongside
        // or too close ahead in the target lane, or pull ahead of one too close
        // behind, so that a gap opens (the own lane's IDM still bounds it)
        if state.change.is_none() {
            if let Some(t) = self.needed(c).and_then(|d| side(c, d)) {
                let leader_blocks = t.leader.is_some_and(|l| l.gap < self.mobil.min_gap || self.follow(v, t.speed_limit, Some(l)) < -self.mobil.safe_decel);
                let follower_blocks = !self.safe_with(t, v, self.urgency(c, v));
                // a follower close behind is let by (IDM will not pull far ahead of it)
                let pace = match (leader_blocks, follower_blocks, t.leader, t.follower) {
                    (true, _, Some(l), _) => Some(l.speed - 2.0),
                    (false, true, _, Some(f)) if f.gap < 10.0 => Some(f.speed - 2.5),
                    (false, true, _, Some(f)) => Some(f.speed + 3.0),
                    _ => None,
                };
                if let Some(pace) = pace {
                    accel = accel.min(0.5 * (pace.max(0.0) - v));
                }
            }
        }
        let mut target_offset = 0.0;
        let mut gain = None;
        if let Some(change) = state.change {
            if let Some(t) = side(c, change.direction).filter(|_| c.own.lane == change.from) {
                // between two lanes: follow the slower of the two leaders
                accel = accel.min(obstacle(t));
                target_offset = change.direction as f64 * 0.5 * (c.own.width + t.width);
            }
            gain = Some(self.mobil.lateral_gain);
        }
        let turn_rate = self.idm.turn_rate_with(v, c.steer.offset - target_offset, c.steer.heading, c.steer.curvature, gain);
        (Action { accel, turn_rate }, state)
    }
}

impl Controller for IdmMobilController {
    fn name(&self) -> &str {
        "idm-mobil"
    }

    fn reset(&mut self, _seed: u64) {
        self.drivers.clear();
    }

    fn wants_context(&self) -> bool {
        true
    }

    fn act(&mut self, agents: &[&AgentStep]) -> Result<Vec<Action>, ControlError> {
        // the courtesies asked of controlled cars, nearest merging car first
        let mut courtesies: HashMap<VehicleKey, Neighbour> = HashMap::new();
        for a in agents {
            if let Some((by, merging)) = self.courtesy(a, &self.drivers.get(&a.key).copied().unwrap_or_default()) {
                let slot = courtesies.entry(by).or_insert(merging);
                if merging.gap < slot.gap {
                    *slot = merging;
                }
            }
        }
        let mut next = HashMap::with_capacity(agents.len());
        let actions = agents
            .iter()
            .map(|a| {
                let (action, state) = self.drive(a, self.drivers.get(&a.key).copied().unwrap_or_default(), courtesies.get(&a.key).copied());
                next.insert(a.key, state);
                action
            })
            .collect();
        // the state of cars no longer controlled goes (one taken back after a junction starts afresh)
        self.drivers = next;
        self.yielding = courtesies.into_keys().collect();
        Ok(actions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::context::driving_context;
    use crate::scene::tests::car;
    use crate::scene::Scene;

    /// Three parallel straight lanes of one edge, 3.5 m apart (c_0 right, c_2 left).
    fn three_lanes() -> crate::road::RoadNetwork {
        let lane = crate::road::tests::straight;
        crate::road::RoadNetwork::new(&[lane("c_0", "c", 0, -3.5, 0.0, 1000.0, vec![]), lane("c_1", "c", 1, 0.0, 0.0, 1000.0, vec![]), lane("c_2", "c", 2, 3.5, 0.0, 1000.0, vec![])]).unwrap()
    }

    fn decide(cars: Vec<crate::scene::VehicleState>) -> Option<i32> {
        let road = three_lanes();
        let scene = Scene::new(0.0, cars, &road);
        let c = driving_context(&scene, &road, 0, &[]).unwrap();
        let m = IdmMobilController::new(IdmParams::default(), MobilParams::default());
        let v = scene.vehicles()[0].state.speed;
        let own = m.idm().accel_with_obstacle(v, m.idm().desired_speed(c.own.speed_limit), c.own.leader.map(|l| (l.gap, l.speed)), c.own.lane_end, c.length);
        m.decide(&c, v, own)
    }

    #[test]
    fn a_car_stops_at_its_routes_end_braking_only_on_the_last_metres() {
        // 25 m/s, 300 m out: no braking yet; at 2 m/s² it needs 156 m
        assert_eq!(stop_before(25.0, 300.0), f64::INFINITY);
        assert_eq!(stop_before(25.0, 156.0), -625.0 / 312.0);
        assert!((stop_before(10.0, 10.0) + 5.0).abs() < 1e-12);
        // at the point: standing it stays, moving it brakes as hard as it can (finitely)
        assert_eq!(stop_before(0.0, 0.0), 0.0);
        assert_eq!(stop_before(3.0, -1.0), -30.0);
        // only a lane whose route needs a change has such an end
        let lane = |route_offset: i32, route_remaining: f64| LaneView { route_offset, route_remaining, ..LaneView::free() };
        assert_eq!(route_end(&lane(1, 120.0)), Some(120.0));
        assert_eq!(route_end(&lane(0, 120.0)), None);
        assert_eq!(route_end(&lane(-1, f64::INFINITY)), None);
    }

    #[test]
    fn mobil_changes_to_a_free_faster_lane() {
        // the ego (middle lane, 25 m/s) behind a slow car (15 m/s, 30 m ahead); the left lane is free
        let cars = vec![car(0, 100.0, 0.0, 0.0, 25.0), car(1, 134.0, 0.0, 0.0, 15.0), car(2, 150.0, -3.5, 0.0, 15.0)];
        assert_eq!(decide(cars), Some(1), "left: free and faster");
        // with the slow car gone there is nothing to gain
        assert_eq!(decide(vec![car(0, 100.0, 0.0, 0.0, 25.0)]), None);
    }

    #[test]
    fn a_change_waits_for_a_sumo_driven_car_alongside_on_the_other_side() {
        // as above, with a car alongside on the right lane: SUMO's drivers
        // move into the lane the ego leaves as soon as its centre crosses
        let cars = |sumo_driven: bool| {
            let beside = crate::scene::VehicleState { sumo_driven, ..car(3, 103.0, -3.5, 0.0, 25.0) };
            vec![car(0, 100.0, 0.0, 0.0, 25.0), car(1, 134.0, 0.0, 0.0, 15.0), beside]
        };
        assert_eq!(decide(cars(true)), None, "SUMO's car beside: wait");
        assert_eq!(decide(cars(false)), Some(1), "a controlled car beside does not jump");
    }

    #[test]
    fn mobil_keeps_its_lane_when_the_new_follower_would_brake_too_hard() {
        // the same slow leader; on the left a fast car 8 m behind the ego, which would have to
        // brake hard; on the right a car alongside
        let cars = vec![car(0, 100.0, 0.0, 0.0, 25.0), car(1, 134.0, 0.0, 0.0, 15.0), car(2, 101.0, -3.5, 0.0, 25.0), car(3, 88.0, 3.5, 0.0, 32.0)];
        assert_eq!(decide(cars), None);
        // without the car on the right, the right lane takes the change instead
        let cars = vec![car(0, 100.0, 0.0, 0.0, 25.0), car(1, 134.0, 0.0, 0.0, 15.0), car(3, 88.0, 3.5, 0.0, 32.0)];
        assert_eq!(decide(cars), Some(-1));
    }

    #[test]
    fn a_change_that_must_be_made_now_accepts_a_shorter_gap_behind() {
        let road = three_lanes();
        // the ego (middle lane, 26 m/s); on the right a car 24 m behind at the same speed
        let scene = Scene::new(0.0, vec![car(0, 100.0, 0.0, 0.0, 26.0), car(1, 76.0, -3.5, 0.0, 26.0)], &road);
        let c = driving_context(&scene, &road, 0, &[]).unwrap();
        let right = c.right.as_ref().unwrap();
        let m = IdmMobilController::new(IdmParams::default(), MobilParams::default());
        // discretionary: the follower would have to brake beyond 2.5 m/s^2 to keep 1.5 s
        assert!(!m.safe_with(right, 26.0, 0.0));
        // urgent: 0.6 s and up to 4.5 m/s^2 are allowed, and the follower hardly brakes
        assert!(m.safe_with(right, 26.0, 1.0));
        // half-way: braking and time gap half-way between the two bounds
        let (decel, headway) = m.insistence(0.5);
        assert!((decel - 3.5).abs() < 1e-12 && (headway - 1.05).abs() < 1e-12, "{decel} {headway}");
    }

    #[test]
    fn a_change_is_insisted_on_earlier_the_faster_and_the_more_changes_it_takes() {
        let m = IdmMobilController::new(IdmParams::default(), MobilParams::default());
        // slow: the urgency distance per change
        assert_eq!(m.change_distance(10.0, 1), 250.0);
        assert_eq!(m.change_distance(10.0, 0), 250.0, "a lane end without a route offset: one change");
        // 33 m/s: 10 s of driving per change, three changes 990 m
        assert!((m.change_distance(33.0, 3) - 990.0).abs() < 1e-9);
        // so a car 500 m before its exit, two lanes off it, already insists at
        // 30 m/s (1 - 500 / 600) but not at 10 m/s (2 x 250 m)
        let road = three_lanes();
        let scene = Scene::new(0.0, vec![car(0, 100.0, 3.5, 0.0, 30.0)], &road);
        let mut c = driving_context(&scene, &road, 0, &[]).unwrap();
        c.own.route_offset = -2;
        c.own.route_remaining = 500.0;
        assert!(m.change_forced(&c, 30.0) && !m.change_forced(&c, 10.0));
        assert!((m.urgency(&c, 30.0) - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn a_change_never_starts_beside_someone_two_lanes_over() {
        let road = three_lanes();
        // the ego on the right lane behind a slow car; a car on the left lane alongside
        let scene = Scene::new(0.0, vec![car(0, 100.0, -3.5, 0.0, 25.0), car(1, 134.0, -3.5, 0.0, 15.0), car(2, 102.0, 3.5, 0.0, 25.0)], &road);
        let c = driving_context(&scene, &road, 0, &[]).unwrap();
        assert!(c.left.as_ref().unwrap().beyond_alongside.is_some());
        let m = IdmMobilController::new(IdmParams::default(), MobilParams::default());
        let own = m.idm().accel(25.0, 30.0, c.own.leader.map(|l| (l.gap, l.speed)));
        assert_eq!(m.decide(&c, 25.0, own), None);
    }
}
