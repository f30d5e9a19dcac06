//! IDM + MOBIL on the committed highway test networks (sumo_nets/highway_cases),
//! and on a grid with traffic lights (sumo_nets/urban_grid):
//! an acceleration lane that ends, an off-ramp three lane changes away, a
//! cloverleaf loop of 55 m radius with a 33 m/s limit, and a lane drop. A
//! third of the cars and then all of them are controlled, from the 0.1 s
//! configs and from copies at 0.2 s (which run at 0.1 s).
mod common;

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use common::{repo, scratch_dir, sumo_lock};
use sumo_gail::control::{Controller, DriverParams, IdmMobilController};
use sumo_gail::env::{EndReason, EnvConfig, Environment, RunMetrics, Selection};

/// What a run did, by the tests' measures.
#[derive(Debug, Default)]
struct Outcome {
    metrics: RunMetrics,
    /// Controlled cars of the exiting flows, and those of them that reached the exit edge.
    exiting: HashSet<String>,
    exited: HashSet<String>,
    /// Controlled cars SUMO reported on no lane, at some step.
    lane_less: HashSet<String>,
    /// Controlled cars whose last lane was one that ends (they never merged).
    stranded: Vec<String>,
}

/// A copy of a highway case's config with another step length.
fn with_step(name: &str, step: f64, dir: &Path) -> PathBuf {
    let src = repo().join("sumo_nets/highway_cases");
    let text = std::fs::read_to_string(src.join(format!("{name}.sumocfg"))).unwrap();
    let text = text
        .replace("<step-length value=\"0.1\"/>", &format!("<step-length value=\"{step}\"/>"))
        .replace(&format!("value=\"{name}.net.xml\""), &format!("value=\"{}\"", src.join(format!("{name}.net.xml")).display()))
        .replace(&format!("value=\"{name}.rou.xml\""), &format!("value=\"{}\"", src.join(format!("{name}.rou.xml")).display()));
    let path = dir.join(format!("{name}_{step}.sumocfg"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Opens `config` with a `fraction` of its cars controlled (seed 1) and runs
/// it to its end under `controller`, showing `each_step` every step result.
fn run_case(config: &Path, fraction: f64, controller: &mut dyn Controller, each_step: impl FnMut(&Environment, &sumo_gail::env::StepResult)) -> RunMetrics {
    run_seeded(config, fraction, 1, controller, each_step)
}

/// `run_case` at another seed (which cars are controlled, SUMO's randomness).
fn run_seeded(config: &Path, fraction: f64, seed: u64, controller: &mut dyn Controller, mut each_step: impl FnMut(&Environment, &sumo_gail::env::StepResult)) -> RunMetrics {
    let mut c = EnvConfig::new(config);
    c.seed = seed;
    c.selection = Selection::Fraction(fraction);
    c.driving_context = true;
    c.quiet_sumo = true;
    let (mut env, first) = Environment::open(c).unwrap();
    controller.reset(seed);
    let mut metrics = RunMetrics::default();
    metrics.record(&first);
    let mut last = first;
    while !env.is_finished().unwrap() {
        let acting: Vec<_> = last.agents.iter().filter(|a| !a.done).collect();
        let actions = controller.act(&acting).unwrap();
        last = env.step(&actions).unwrap();
        metrics.record(&last);
        each_step(&env, &last);
    }
    env.close().unwrap();
    metrics
}

fn idm_mobil() -> IdmMobilController {
    IdmMobilController::new(DriverParams::default().idm, DriverParams::default().mobil)
}

/// Runs a case to its end under IDM + MOBIL. `exit_edge` / `exit_flows`: where
/// the cars of those flows must go; `dead_end`: the lane that ends.
fn drive(config: &Path, fraction: f64, seed: u64, exit_edge: Option<&str>, exit_flows: &[&str], dead_end: Option<&str>) -> Outcome {
    drive_with(&mut idm_mobil(), config, fraction, seed, exit_edge, exit_flows, dead_end)
}

/// `drive` under another controller.
fn drive_with(controller: &mut dyn Controller, config: &Path, fraction: f64, seed: u64, exit_edge: Option<&str>, exit_flows: &[&str], dead_end: Option<&str>) -> Outcome {
    let mut out = Outcome::default();
    let mut last_lane: HashMap<String, String> = HashMap::new();
    out.metrics = run_seeded(config, fraction, seed, controller, |env, _| {
        let index_of: HashMap<_, _> = env.scene().vehicles().iter().enumerate().map(|(i, v)| (v.state.key, i)).collect();
        for agent in env.agents() {
            let Some(&i) = index_of.get(&agent.key) else { continue };
            let lane = env.record(i).and_then(|r| r.lane).map(|l| env.road().lane(l).id.clone());
            let flow = agent.id.split('.').next().unwrap_or_default();
            if exit_flows.contains(&flow) {
                out.exiting.insert(agent.id.clone());
                if let (Some(l), Some(e)) = (&lane, exit_edge) {
                    if l.starts_with(&format!("{e}_")) {
                        out.exited.insert(agent.id.clone());
                    }
                }
            }
            match lane {
                Some(l) => {
                    last_lane.insert(agent.id.clone(), l);
                }
                None => {
                    out.lane_less.insert(agent.id.clone());
                }
            }
        }
    });
    out.stranded = last_lane.into_iter().filter(|(_, l)| Some(l.as_str()) == dead_end).map(|(id, _)| id).collect();
    out
}

fn check(name: &str, exit_edge: Option<&str>, exit_flows: &[&str], dead_end: Option<&str>) {
    let _g = sumo_lock();
    let dir = scratch_dir(&format!("highway_{name}"));
    for step in [0.1, 0.2] {
        let config = if step == 0.1 { repo().join(format!("sumo_nets/highway_cases/{name}.sumocfg")) } else { with_step(name, step, &dir) };
        for fraction in [0.3, 1.0] {
            let o = drive(&config, fraction, 1, exit_edge, exit_flows, dead_end);
            let m = &o.metrics;
            let what = format!("{name} at {step} s, {fraction} controlled: {m:?}");
            println!("{name} step {step} fraction {fraction}: {} cars, {} agent-steps, {} simulated s, exits {}/{}, hard brakes {}", m.controlled_vehicles, m.agent_steps, m.simulated_seconds, o.exited.len(), o.exiting.len(), m.hard_brakes);
            assert!(m.controlled_vehicles > 20, "{what}");
            assert_eq!(m.collisions, 0, "{what}");
            assert_eq!(m.off_road_steps, 0, "{what}");
            assert!(o.lane_less.is_empty(), "{what}: SUMO placed no lane under {:?}", o.lane_less);
            assert!(o.stranded.is_empty(), "{what}: never left the lane that ends: {:?}", o.stranded);
            assert_eq!(m.stranded, 0, "{what}: none needed SUMO's help at a lane's end");
            assert_eq!(m.junction_handovers, 0, "{what}: highway merges and diverges stay under the controller");
            if exit_edge.is_some() {
                assert!(!o.exiting.is_empty(), "{what}");
                let missed: Vec<&String> = o.exiting.difference(&o.exited).collect();
                assert!(missed.is_empty(), "{what}: {} of {} exiting cars missed the exit: {missed:?}", missed.len(), o.exiting.len());
            }
        }
    }
}

#[test]
fn an_acceleration_lane_that_ends_is_left_in_time() {
    check("merge_end", None, &[], Some("accel_0"));
}

#[test]
fn an_off_ramp_three_lane_changes_away_is_reached() {
    check("offramp", Some("exit"), &["exit_left", "exit_right"], None);
}

#[test]
fn the_cloverleaf_loop_is_driven_at_its_curve_speed() {
    check("cloverleaf", Some("loop"), &["loop"], None);
}

#[test]
fn a_lane_drop_is_merged_away_from() {
    check("lane_drop", None, &[], Some("up_0"));
}

/// The test networks: (name, the edge the exiting flows must reach, those
/// flows, the lane that ends).
const CASES: [(&str, Option<&str>, &[&str], Option<&str>); 4] = [
    ("merge_end", None, &[], Some("accel_0")),
    ("offramp", Some("exit"), &["exit_left", "exit_right"], None),
    ("cloverleaf", Some("loop"), &["loop"], None),
    ("lane_drop", None, &[], Some("up_0")),
];

/// Seed 1 above; here seeds 2-8 with a third of the cars controlled, where
/// SUMO's drivers (who never yield to ours) are most of the traffic: still no
/// collision, no off-road step, no car on no lane, every exit taken. A car
/// that finds no gap before its lane ends may stand there and go back to
/// SUMO (counted as stranded; 1 car in 2 of the 7 merge_end seeds today;
/// that SUMO merges such cars is the next test).
#[test]
fn every_seed_is_clean_with_a_third_of_the_cars_controlled() {
    let _g = sumo_lock();
    for (name, exit_edge, exit_flows, dead_end) in CASES {
        let config = repo().join(format!("sumo_nets/highway_cases/{name}.sumocfg"));
        for seed in 2..=8 {
            let o = drive(&config, 0.3, seed, exit_edge, exit_flows, dead_end);
            let m = &o.metrics;
            let what = format!("{name}, seed {seed}: {m:?}");
            assert!(m.controlled_vehicles > 20, "{what}");
            assert_eq!((m.collisions, m.off_road_steps, m.placed_on_no_lane), (0, 0, 0), "{what}");
            assert!(o.lane_less.is_empty(), "{what}: SUMO placed no lane under {:?}", o.lane_less);
            assert_eq!(o.stranded.len(), m.stranded, "{what}: a car last seen on the lane that ends was handed to SUMO, counted: {:?}", o.stranded);
            assert!(m.stranded <= 1, "{what}: at most one car per run needs SUMO's help at a lane's end");
            let missed: Vec<&String> = o.exiting.difference(&o.exited).collect();
            assert!(missed.is_empty(), "{what}: missed the exit: {missed:?}");
            assert!(exit_edge.is_none() || !o.exiting.is_empty(), "{what}");
        }
    }
}

/// IDM does not change lanes: its cars stop at the end of the lane that ends,
/// and after 3 s there they go back to SUMO, which merges them (before, they
/// were removed as if they had left the network).
#[test]
fn a_car_stranded_at_a_lane_end_goes_back_to_sumo_and_is_merged() {
    let _g = sumo_lock();
    let mut idm = sumo_gail::control::IdmController::new(DriverParams::default().idm);
    let mut stranded: HashSet<sumo_gail::scene::VehicleKey> = HashSet::new();
    let mut merged: HashSet<sumo_gail::scene::VehicleKey> = HashSet::new();
    let metrics = run_case(&repo().join("sumo_nets/highway_cases/lane_drop.sumocfg"), 1.0, &mut idm, |env, last| {
        for a in last.agents.iter().filter(|a| matches!(a.end_reason, Some(EndReason::Stranded { .. }))) {
            assert!(a.done && !a.events().left_network, "handed back, not removed: {a:?}");
            stranded.insert(a.key);
        }
        for (i, v) in env.scene().vehicles().iter().enumerate() {
            if stranded.contains(&v.state.key) && env.record(i).and_then(|r| r.lane).is_some_and(|l| env.road().lane(l).id.starts_with("down_")) {
                merged.insert(v.state.key);
            }
        }
    });
    assert!(metrics.stranded > 0 && metrics.stranded == stranded.len(), "{metrics:?}");
    assert_eq!(merged, stranded, "SUMO merged every car it was given");
    assert_eq!(metrics.collisions, 0, "{metrics:?}");
}

/// The route envelope (`route:` in a policy spec) gives a driver that never
/// changes lane (IDM) the changes the road forces: out of the lane that ends
/// before its end, over to the exit its route takes; and its cars, which
/// alone stand at the lane's end until SUMO is handed them, need no help.
#[test]
fn the_route_envelope_makes_the_lane_changes_the_road_forces() {
    let _g = sumo_lock();
    for (name, exit_edge, exit_flows, dead_end) in CASES {
        let config = repo().join(format!("sumo_nets/highway_cases/{name}.sumocfg"));
        let idm = || Box::new(sumo_gail::control::IdmController::new(DriverParams::default().idm));
        let alone = drive_with(&mut *idm(), &config, 0.3, 1, exit_edge, exit_flows, dead_end);
        let missed_alone = alone.exiting.difference(&alone.exited).count();
        assert!(alone.metrics.stranded > 0 || missed_alone > 0, "{name}: IDM alone should miss what the road forces: {:?}", alone.metrics);
        let mut routed = sumo_gail::control::Route::new(idm(), DriverParams::default().idm, DriverParams::default().mobil);
        let o = drive_with(&mut routed, &config, 0.3, 1, exit_edge, exit_flows, dead_end);
        let m = &o.metrics;
        let what = format!("{name}: {m:?}");
        assert!(m.controlled_vehicles > 20, "{what}");
        assert_eq!((m.stranded, m.placed_on_no_lane, m.off_road_steps), (0, 0, 0), "{what}");
        assert!(o.lane_less.is_empty() && o.stranded.is_empty(), "{what}: {:?} {:?}", o.lane_less, o.stranded);
        let missed: Vec<&String> = o.exiting.difference(&o.exited).collect();
        assert!(missed.is_empty(), "{what}: missed the exit: {missed:?} (IDM alone missed {missed_alone})");
        assert!(exit_edge.is_none() || !o.exiting.is_empty(), "{what}");
        assert_eq!(m.collisions, 0, "{what}");
    }
}

/// Not a highway: a grid with traffic lights. The controlled cars go to SUMO
/// before each junction and come back after it, so nothing goes off road.
#[test]
fn urban_junctions_are_handed_to_sumo_and_the_cars_taken_back_after() {
    let _g = sumo_lock();
    for fraction in [0.3, 1.0] {
        let m = run_case(&repo().join("sumo_nets/urban_grid/urban_grid.sumocfg"), fraction, &mut idm_mobil(), |_, last| {
            for a in last.agents.iter().filter(|a| matches!(a.end_reason, Some(EndReason::Junction { .. }))) {
                assert!(a.done && !a.events().left_network, "handed over, not removed: {a:?}");
            }
        });
        assert!(m.controlled_vehicles > 20, "{m:?}");
        assert!(m.junction_handovers >= m.controlled_vehicles, "every route crosses a junction: {m:?}");
        assert!(m.junction_returns > m.controlled_vehicles / 3, "taken back after: {m:?}");
        assert_eq!((m.collisions, m.off_road_steps, m.placed_on_no_lane), (0, 0, 0), "{m:?}");
    }
}

/// IDM does not change lanes, so the exiting cars that enter in the left lane
/// miss the off-ramp: driving off the route is no error, it is counted, and
/// SUMO's route follows the car to the network's end.
#[test]
fn a_car_that_misses_its_exit_is_off_route_not_lost() {
    let _g = sumo_lock();
    let mut idm = sumo_gail::control::IdmController::new(DriverParams::default().idm);
    let mut off: HashSet<String> = HashSet::new();
    let mut left_at_the_end: HashSet<String> = HashSet::new();
    let m = run_case(&repo().join("sumo_nets/highway_cases/offramp.sumocfg"), 1.0, &mut idm, |_, last| {
        for a in &last.agents {
            if a.off_route {
                assert!(a.id.starts_with("exit_"), "only exiting cars can leave their route here: {}", a.id);
                assert!(off.insert(a.id.clone()), "counted once: {}", a.id);
            }
            if matches!(&a.end_reason, Some(EndReason::ReachedEnd { lane }) if lane.starts_with("down_")) {
                left_at_the_end.insert(a.id.clone());
            }
        }
    });
    assert!(m.off_route > 0 && m.off_route == off.len(), "{m:?}");
    assert!(off.is_subset(&left_at_the_end), "they drive on to the network's end: {:?}", off.difference(&left_at_the_end).collect::<Vec<_>>());
    assert_eq!(m.collisions, 0, "{m:?}");
}

/// A driver that always steers left as hard as the action box allows, at 20 m/s.
struct Drifter;

impl Controller for Drifter {
    fn name(&self) -> &str {
        "drifter"
    }
    fn act(&mut self, agents: &[&sumo_gail::env::AgentStep]) -> Result<Vec<sumo_gail::dynamics::Action>, sumo_gail::control::ControlError> {
        let speed = sumo_gail::features::index::SPEED;
        Ok(agents.iter().map(|a| sumo_gail::dynamics::Action { accel: 0.5 * (20.0 - a.observation.features[speed]), turn_rate: 0.15 }).collect())
    }
}

/// The lateral envelope (`lateral:` in a policy spec) turns a car back before
/// it drifts off the road: the drifter alone leaves the road with most of its
/// cars, inside the envelope with none, on every test network.
#[test]
fn the_lateral_envelope_keeps_a_drifting_driver_on_the_road() {
    let _g = sumo_lock();
    for name in ["merge_end", "offramp", "cloverleaf", "lane_drop"] {
        let config = repo().join(format!("sumo_nets/highway_cases/{name}.sumocfg"));
        let alone = run_case(&config, 0.3, &mut Drifter, |_, _| ());
        // off the road, or off every lane where SUMO puts it (removed)
        let lost = alone.off_road + alone.placed_on_no_lane;
        assert!(lost > alone.controlled_vehicles / 2, "{name}: the drifter alone should leave the road: {alone:?}");
        let mut guarded = sumo_gail::control::Lateral::new(Box::new(Drifter), Default::default());
        let m = run_case(&config, 0.3, &mut guarded, |_, _| ());
        assert!(m.controlled_vehicles > 20 && m.agent_steps > 10_000, "{name}: {m:?}");
        assert_eq!((m.off_road_steps, m.placed_on_no_lane), (0, 0), "{name}: inside the envelope no car leaves the road: {m:?}");
    }
}
