//! Run metrics over the controlled vehicles: counts of events (onsets: a
//! vehicle entering the state), the paper's per-(vehicle, step) rates, and
//! mean speed.

use std::collections::{HashMap, HashSet};

use serde::Serialize;

use super::{EndReason, StepResult};
use crate::features::{index, Events};
use crate::math;
use crate::scene::VehicleKey;

#[derive(Debug, Clone, Default, Serialize)]
pub struct RunMetrics {
    /// Distinct vehicles driven by the controller.
    pub controlled_vehicles: usize,
    /// Policy steps taken by the environment.
    pub steps: usize,
    /// (controlled vehicle, step) samples observed after acting.
    pub agent_steps: usize,
    pub simulated_seconds: f64,
    /// Collisions: times a controlled vehicle entered a collision.
    pub collisions: usize,
    pub collision_steps: usize,
    /// Off-road: times a controlled vehicle's centre went beyond a road edge by 0.1 m.
    pub off_road: usize,
    pub off_road_steps: usize,
    /// Hard brakes: times a controlled vehicle started braking at -3 m/s^2 or harder.
    pub hard_brakes: usize,
    pub hard_brake_steps: usize,
    /// Emergency brakes: times a controlled vehicle started braking beyond
    /// the action box on its own, where the box could not have kept it off
    /// its leader (`dynamics::emergency_accel`), and its agent-steps so.
    #[serde(default)]
    pub emergency_brakes: usize,
    #[serde(default)]
    pub emergency_brake_steps: usize,
    /// Insertion overlaps: times SUMO inserted a car onto a controlled
    /// vehicle's box (`env::insertion`; not collisions).
    #[serde(default)]
    pub insertion_overlaps: usize,
    pub left_network: usize,
    /// Of those: vehicles SUMO put on no lane after they were moved (removed then).
    pub placed_on_no_lane: usize,
    /// Vehicles that stood at the end of a lane that ends and went back to SUMO.
    pub stranded: usize,
    /// Vehicles that drove off their routes (not an error: SUMO's route follows them).
    pub off_route: usize,
    /// Hand-overs to SUMO before an urban junction, and take-backs after it.
    pub junction_handovers: usize,
    pub junction_returns: usize,
    /// Vehicles handed back to SUMO because the controller gave them a
    /// non-finite action (`NonFiniteActions::HandBack`).
    pub non_finite_actions: usize,
    /// Mean speed over the agent steps, m/s.
    pub mean_speed: f64,
    /// Distinct controlled vehicles that collided at least once.
    #[serde(default)]
    pub colliding_vehicles: usize,
    /// Lateral wobble: the standard deviation over the agent steps of the
    /// lane-offset rate, v sin(lane-relative heading), m/s (a lane change
    /// counts too; a weaving driver scores high).
    #[serde(default)]
    pub lateral_speed_sd: f64,
    /// Per-(vehicle, step) fractions, as the paper reports them.
    pub collision_rate: f64,
    pub off_road_rate: f64,
    pub hard_brake_rate: f64,
    #[serde(default)]
    pub emergency_brake_rate: f64,
    #[serde(skip)]
    speed_sum: f64,
    #[serde(skip)]
    lateral_sum: f64,
    #[serde(skip)]
    lateral_sq_sum: f64,
    #[serde(skip)]
    collided: HashSet<VehicleKey>,
    #[serde(skip)]
    start_time: Option<f64>,
    /// The first result recorded is the reset's; every later one is a step.
    #[serde(skip)]
    reset_seen: bool,
    #[serde(skip)]
    previous: HashMap<VehicleKey, Events>,
    #[serde(skip)]
    vehicles: HashSet<VehicleKey>,
}

impl RunMetrics {
    /// Accounts for one reset or step result.
    pub fn record(&mut self, result: &StepResult) {
        let start = *self.start_time.get_or_insert(result.time);
        self.simulated_seconds = result.time - start;
        if self.reset_seen {
            self.steps += 1;
        }
        self.reset_seen = true;
        for a in &result.agents {
            let e = a.events();
            if a.new {
                self.junction_returns += self.vehicles.contains(&a.key) as usize;
                self.vehicles.insert(a.key);
                // Whatever state a vehicle was in when taken over is not the controller's doing.
                self.previous.insert(a.key, e);
                continue;
            }
            let before = self.previous.get(&a.key).copied().unwrap_or_default();
            if a.non_finite_action.is_some() {
                // SUMO drove it in this step, not the controller
                self.non_finite_actions += 1;
            } else if e.left_network {
                self.left_network += 1;
                self.placed_on_no_lane += matches!(a.end_reason, Some(EndReason::PlacedOnNoLane)) as usize;
            } else {
                self.agent_steps += 1;
                let f = &a.observation.features;
                self.speed_sum += f[index::SPEED];
                let lateral = f[index::SPEED] * math::sin(f[index::HEADING]);
                self.lateral_sum += lateral;
                self.lateral_sq_sum += lateral * lateral;
                if e.collision {
                    self.collided.insert(a.key);
                }
                self.collision_steps += e.collision as usize;
                self.off_road_steps += e.off_road as usize;
                self.hard_brake_steps += e.hard_brake as usize;
                self.collisions += (e.collision && !before.collision) as usize;
                self.off_road += (e.off_road && !before.off_road) as usize;
                self.hard_brakes += (e.hard_brake && !before.hard_brake) as usize;
                self.emergency_brake_steps += e.emergency_brake as usize;
                self.emergency_brakes += (e.emergency_brake && !before.emergency_brake) as usize;
                self.insertion_overlaps += (e.insertion_overlap && !before.insertion_overlap) as usize;
            }
            self.off_route += a.off_route as usize;
            self.stranded += matches!(a.end_reason, Some(EndReason::Stranded { .. })) as usize;
            self.junction_handovers += matches!(a.end_reason, Some(EndReason::Junction { .. })) as usize;
            if a.done {
                self.previous.remove(&a.key);
            } else {
                self.previous.insert(a.key, e);
            }
        }
        self.controlled_vehicles = self.vehicles.len();
        let n = self.agent_steps.max(1) as f64;
        self.mean_speed = if self.agent_steps > 0 { self.speed_sum / n } else { 0.0 };
        self.collision_rate = self.collision_steps as f64 / n;
        self.off_road_rate = self.off_road_steps as f64 / n;
        self.hard_brake_rate = self.hard_brake_steps as f64 / n;
        self.emergency_brake_rate = self.emergency_brake_steps as f64 / n;
        self.colliding_vehicles = self.collided.len();
        let mean = self.lateral_sum / n;
        self.lateral_speed_sd = (self.lateral_sq_sum / n - mean * mean).max(0.0).sqrt();
    }
}

/// SUMO's own vehicles (those no controller drives) over the same steps:
/// the yardstick a controlled car's speed and braking are read against.
#[derive(Debug, Clone, Default, Serialize)]
pub struct BackgroundMetrics {
    /// (vehicle, step) samples of SUMO's own vehicles.
    pub vehicle_steps: usize,
    /// Their mean speed, m/s.
    pub mean_speed: f64,
    /// The share of their samples braking at -3 m/s² or harder.
    pub hard_brake_rate: f64,
    #[serde(skip)]
    speed_sum: f64,
    #[serde(skip)]
    hard_brake_steps: usize,
}

impl BackgroundMetrics {
    /// Accounts for one scene: every vehicle but the `controlled` ones.
    pub fn record(&mut self, vehicles: impl Iterator<Item = (VehicleKey, f64, f64)>, controlled: &HashSet<VehicleKey>) {
        for (_, speed, accel) in vehicles.filter(|(k, _, _)| !controlled.contains(k)) {
            self.vehicle_steps += 1;
            self.speed_sum += speed;
            self.hard_brake_steps += (accel <= crate::features::HARD_BRAKE) as usize;
        }
        let n = self.vehicle_steps.max(1) as f64;
        self.mean_speed = self.speed_sum / n;
        self.hard_brake_rate = self.hard_brake_steps as f64 / n;
    }
}
