//! The co-simulation environment against the real SUMO: the step-length rule,
//! closed-loop IDM control, events, SUMO's traffic reacting, determinism.

mod common;

use common::{repo, scratch_dir, sumo_lock, synthetic_config, synthetic_config_with_step};
use sumo_gail::control::{Controller, IdmController, IdmParams};
use sumo_gail::dynamics::Action;
use sumo_gail::env::{EndReason, EnvConfig, Environment, Placement, RunMetrics, Selection, StepResult};
use sumo_gail::features::index;
use sumo_gail::math;

fn config(selection: Selection, seed: u64) -> EnvConfig {
    let mut c = EnvConfig::new(synthetic_config());
    c.seed = seed;
    c.selection = selection;
    c.quiet_sumo = true;
    c
}

/// Runs `steps` policy steps under IDM; returns every step result.
fn run_idm(config: EnvConfig, steps: usize) -> (Environment, Vec<StepResult>) {
    let (mut env, first) = Environment::open(config).expect("environment opens");
    let mut controller = IdmController::new(IdmParams::default());
    let mut results = vec![first];
    for _ in 0..steps {
        let acting: Vec<_> = results.last().unwrap().agents.iter().filter(|a| !a.done).collect();
        let actions = controller.act(&acting).unwrap();
        results.push(env.step(&actions).expect("step"));
    }
    (env, results)
}

#[test]
fn idm_drivers_keep_their_lanes_without_collisions_in_free_flow() {
    let _g = sumo_lock();
    let (_env, results) = run_idm(config(Selection::All, 3), 2000);
    let mut metrics = RunMetrics::default();
    for r in &results {
        metrics.record(r);
        for a in r.agents.iter().filter(|a| a.events().left_network) {
            let ended_downstream = matches!(&a.end_reason, Some(EndReason::ReachedEnd { lane }) if lane.starts_with("down_"));
            assert!(ended_downstream, "{} left because {:?}", a.id, a.end_reason);
        }
        for a in r.agents.iter().filter(|a| !a.events().left_network) {
            let f = &a.observation.features;
            // on a lane and near its centre: lane centering works on the straight, the ramp and the bend
            assert!(f[index::OFFSET].abs() < 0.6, "{} at t={} offset {}", a.id, r.time, f[index::OFFSET]);
            assert_eq!(f[index::OUT_OF_LANE], 0.0, "{} at t={}", a.id, r.time);
        }
    }
    assert!(metrics.controlled_vehicles > 80, "{metrics:?}");
    assert_eq!(metrics.collisions, 0, "{metrics:?}");
    assert_eq!(metrics.off_road, 0, "{metrics:?}");
    assert!(metrics.left_network > 60, "vehicles drive through and leave: {metrics:?}");
    assert!(metrics.mean_speed > 20.0, "{metrics:?}");
}

#[test]
fn same_seed_gives_identical_trajectories_and_another_seed_does_not() {
    let _g = sumo_lock();
    let trace = |seed: u64| {
        let (env, results) = run_idm(config(Selection::Fraction(0.5), seed), 400);
        let states: Vec<(i32, u64, u64, u64)> = env
            .scene()
            .vehicles()
            .iter()
            .map(|v| (v.state.key.0, v.state.x.to_bits(), v.state.y.to_bits(), v.state.speed.to_bits()))
            .collect();
        let observed: Vec<(String, Vec<u64>)> = results
            .iter()
            .flat_map(|r| r.agents.iter().map(|a| (a.id.clone(), a.observation.features.iter().map(|f| f.to_bits()).collect())))
            .collect();
        (states, observed)
    };
    let a = trace(11);
    let b = trace(11);
    assert!(!a.1.is_empty());
    assert_eq!(a, b, "same seed, same run, bit for bit");
    let c = trace(12);
    assert_ne!(a, c);
}

#[test]
fn any_step_length_runs_at_the_policy_step_or_a_divisor_of_it() {
    let _g = sumo_lock();
    let dir = scratch_dir("step_length");
    for other in [0.2, 0.5, 1.0, 0.07] {
        let mut c = config(Selection::All, 1);
        c.sumo_config = synthetic_config_with_step(&dir, other);
        c.warmup = 5.0;
        let (mut env, first) = Environment::open(c).unwrap();
        assert_eq!(env.sumo_step_length(), 0.1, "{other} s runs at 0.1 s");
        assert_eq!(env.config_step_length(), Some(other));
        let mut last = first;
        for _ in 0..10 {
            let n = last.agents.iter().filter(|a| !a.done).count();
            last = env.step(&vec![Action::default(); n]).unwrap();
        }
        assert!((last.time - 6.0).abs() < 1e-9, "{other}: 5 s of warm-up and 10 steps of 0.1 s end at {}", last.time);
    }
    // 0.05 s: two SUMO steps per policy step, the policy still acts every 0.1 s
    let mut c = config(Selection::All, 1);
    c.sumo_config = synthetic_config_with_step(&dir, 0.05);
    c.warmup = 5.0;
    let (mut env, first) = Environment::open(c).unwrap();
    assert_eq!(env.sumo_step_length(), 0.05);
    let t0 = first.time;
    let mut last = first;
    let mut controller = IdmController::new(IdmParams::default());
    for _ in 0..10 {
        let acting: Vec<_> = last.agents.iter().filter(|a| !a.done).collect();
        let actions = controller.act(&acting).unwrap();
        last = env.step(&actions).unwrap();
    }
    assert!((last.time - t0 - 1.0).abs() < 1e-9, "10 policy steps are 1 s: {} -> {}", t0, last.time);
    // a controlled vehicle moved 1 s worth at its speed
    let a = last.agents.iter().find(|a| !a.done && !a.new).expect("a controlled vehicle");
    assert!(a.observation.features[index::SPEED] > 15.0);
}

#[test]
fn selection_by_count_ids_and_type() {
    let _g = sumo_lock();
    let mut c = config(Selection::Count(3), 5);
    c.warmup = 20.0;
    c.takeover_departing = false;
    let (mut env, first) = Environment::open(c).unwrap();
    assert_eq!(first.agents.len(), 3);
    assert!(first.agents.iter().all(|a| a.new && !a.done));
    let ids: Vec<String> = first.agents.iter().map(|a| a.id.clone()).collect();
    let r = env.step(&[Action::default(); 3]).unwrap();
    assert_eq!(r.agents.iter().filter(|a| !a.new).count(), 3, "no top-up without takeover of departing vehicles");
    drop(env);

    // explicit ids: the same vehicles
    let mut c = config(Selection::Ids(ids.clone()), 5);
    c.warmup = 20.0;
    c.takeover_departing = false;
    let (_env, first) = Environment::open(c).unwrap();
    let mut got: Vec<String> = first.agents.iter().map(|a| a.id.clone()).collect();
    got.sort();
    let mut want = ids;
    want.sort();
    assert_eq!(got, want);
    drop(_env);

    // an id that is not there is an error naming it
    let mut c = config(Selection::Ids(vec!["ghost.7".into()]), 5);
    c.takeover_departing = false;
    c.warmup = 5.0;
    let err = Environment::open(c).err().expect("unknown id refused");
    assert!(err.to_string().contains("ghost.7"), "{err}");

    // by vType: only trucks, as they enter
    let c = config(Selection::VehicleType("truck".into()), 5);
    let (mut env, _) = Environment::open(c).unwrap();
    let mut controlled = std::collections::HashSet::new();
    for _ in 0..600 {
        let actions = vec![Action::default(); env.agents().len()];
        for a in env.step(&actions).unwrap().agents {
            controlled.insert(a.id);
        }
        assert!(env.agents().iter().all(|a| a.length > 10.0));
    }
    assert!(controlled.len() >= 2, "{controlled:?}");
    assert!(controlled.iter().all(|id| id.starts_with("main_t")), "{controlled:?}");
}

#[test]
fn sumo_traffic_reacts_to_a_controlled_vehicle_that_stops() {
    let _g = sumo_lock();
    // control one vehicle on the mainline and brake it to a standstill
    let c = config(Selection::Ids(vec!["main_1.3".into()]), 2);
    let (mut env, _) = Environment::open(c).unwrap();
    let mut stopped: Option<(f64, usize)> = None;
    let mut hard_brake_seen = false;
    // SUMO vehicles seen behind it on its lane after it stopped
    let mut behind = std::collections::HashSet::new();
    for _ in 0..700 {
        let actions: Vec<Action> = env.agents().iter().map(|_| Action { accel: -4.0, turn_rate: 0.0 }).collect();
        let r = env.step(&actions).unwrap();
        for a in &r.agents {
            hard_brake_seen |= a.events().hard_brake;
            assert!(!a.events().collision, "nobody runs into the stopped vehicle (t = {})", r.time);
        }
        let Some(me) = env.agents().first().cloned() else { continue };
        let mine = env.scene().vehicles().iter().find(|v| v.state.key == me.key).unwrap();
        if me.state.speed == 0.0 && stopped.is_none() {
            stopped = Some((me.state.x, mine.position.unwrap().lane));
        }
        if let Some((x, lane)) = stopped {
            for v in env.scene().vehicles() {
                if v.state.key != me.key && v.position.is_some_and(|p| p.lane == lane) && v.state.x < x {
                    behind.insert(v.state.key);
                }
            }
        }
    }
    let (x, lane) = stopped.expect("the controlled vehicle stopped");
    assert!(hard_brake_seen, "braking at -4 m/s^2 is a hard brake event");
    assert!(behind.len() >= 3, "traffic came up behind the stopped vehicle: {behind:?}");
    // Each of them either waits behind it or went round it in another lane.
    let mut waiting = 0;
    let mut passed = 0;
    for v in env.scene().vehicles().iter().filter(|v| behind.contains(&v.state.key)) {
        let on_lane = v.position.is_some_and(|p| p.lane == lane);
        if on_lane && v.state.x < x {
            assert!(v.state.speed < 0.5, "a follower drives on into the stopped vehicle");
            waiting += 1;
        } else {
            assert!(!on_lane || v.state.x > x);
            passed += 1;
        }
    }
    let gone = behind.len() - waiting - passed;
    assert!(passed + gone > 0, "SUMO's drivers changed lanes to pass it");
}

#[test]
fn collisions_off_road_and_leaving_the_network_are_events_not_crashes() {
    let _g = sumo_lock();
    let mut c = config(Selection::All, 4);
    c.warmup = 30.0;
    c.takeover_departing = false;
    let (mut env, first) = Environment::open(c).unwrap();
    assert!(first.agents.len() > 5);
    let mut metrics = RunMetrics::default();
    metrics.record(&first);
    // Everyone floors it and steers left: vehicles run into each other and off the road.
    for _ in 0..300 {
        let actions: Vec<Action> = env.agents().iter().map(|_| Action { accel: 4.0, turn_rate: 0.15 }).collect();
        let r = env.step(&actions).unwrap();
        metrics.record(&r);
        for a in r.agents.iter().filter(|a| a.events().left_network) {
            assert!(a.done && a.end_reason.as_ref().is_some_and(EndReason::left_network), "{a:?}");
        }
        if env.agents().is_empty() {
            break;
        }
    }
    assert!(metrics.off_road > 0, "{metrics:?}");
    assert!(metrics.left_network > 0, "{metrics:?}");
    assert!(env.agents().is_empty(), "every vehicle ends up off the network: {}", env.agents().len());
    drop(env);

    // A vehicle driven into the one ahead of it collides.
    let c = config(Selection::Ids(vec!["main_1.2".into(), "main_1.3".into()]), 4);
    let (mut env, _) = Environment::open(c).unwrap();
    let mut collided = false;
    let mut pair = RunMetrics::default();
    for _ in 0..600 {
        // the leader stops, its follower floors it
        let actions: Vec<Action> = env
            .agents()
            .iter()
            .map(|a| Action { accel: if a.id == "main_1.3" { 4.0 } else { -4.0 }, turn_rate: 0.0 })
            .collect();
        let r = env.step(&actions).unwrap();
        pair.record(&r);
        if let Some(a) = r.agents.iter().find(|a| a.id == "main_1.3" && a.events().collision) {
            assert_eq!(a.observation.features[index::IS_COLLIDING], 1.0);
            let leader = r.agents.iter().find(|a| a.id == "main_1.2").expect("both are controlled");
            assert!(leader.events().collision, "a collision involves both vehicles");
            collided = true;
            break;
        }
    }
    assert!(collided, "driving into stopped traffic is a collision");
    assert_eq!(pair.colliding_vehicles, 2, "{pair:?}");
    // straight on: no lateral wobble
    assert!(pair.lateral_speed_sd < 0.05, "{pair:?}");
    // everyone steering left in the first run wobbled
    assert!(metrics.lateral_speed_sd > 0.5, "{metrics:?}");
}

#[test]
fn reset_reloads_the_same_episode_for_the_same_seed() {
    let _g = sumo_lock();
    let mut c = config(Selection::Count(5), 8);
    c.warmup = 20.0;
    let (mut env, first) = Environment::open(c).unwrap();
    let summary = |r: &StepResult| r.agents.iter().map(|a| (a.id.clone(), a.observation.features.map(f64::to_bits))).collect::<Vec<_>>();
    assert_eq!(first.agents.len(), 5);
    for _ in 0..50 {
        let actions = vec![Action { accel: 1.0, turn_rate: 0.0 }; env.agents().len()];
        env.step(&actions).unwrap();
    }
    let again = env.reset(8).unwrap();
    assert_eq!(summary(&first), summary(&again));
    assert_eq!(again.time, first.time);
    let other = env.reset(9).unwrap();
    assert_ne!(summary(&first), summary(&other));
}

#[test]
fn placed_vehicles_are_in_sumo_where_they_were_put() {
    let _g = sumo_lock();
    let (mut env, _) = Environment::open(config(Selection::Ids(Vec::new()), 1)).unwrap();
    let lane = env.road().lane_index("up_1").unwrap();
    // by its pose (moveToXY), and along its lane (moveTo, SUMO driving the step to it)
    for (id, along_lane) in [("log.1", false), ("log.2", true)] {
        for k in 0..30 {
            let s = 20.0 + 2.0 * k as f64;
            let l = env.road().lane(lane);
            let (c, heading) = l.centre.point_at(s);
            // 0.4 m left and right of the centre line in turn
            let side = |offset: f64| (c.x - offset * math::sin(heading), c.y + offset * math::cos(heading));
            let p = side(if k % 2 == 0 { 0.4 } else { -0.4 });
            let on_lane = along_lane.then(|| (lane, (s + 0.5 * 4.5) * l.nominal_length / l.centre.length()));
            let placement = Placement { id: id.into(), x: p.0, y: p.1, heading, speed: 20.0, length: 4.5, width: 1.8, vclass: "passenger", on_lane, in_sumo: true };
            assert!(env.place(vec![placement]).unwrap().is_empty());
            env.step(&[]).unwrap();
            let key = env.placed_key(id).expect("placed");
            let i = env.scene_index(key).expect("in the scene");
            // SUMO's own record, not the scene's copy of the placement: at the pose,
            // or (moved along the lane after the first step's insertion) at the
            // lateral offset it had then
            let r = env.record(i).expect("SUMO carries it");
            let at = if along_lane && k > 0 { side(0.4) } else { p };
            assert!((r.x - at.0).abs() < 0.05 && (r.y - at.1).abs() < 0.05, "{id} step {k}: SUMO has it at ({}, {}), expected ({}, {})", r.x, r.y, at.0, at.1);
            let v = &env.scene().vehicles()[i].state;
            assert!((v.x - p.0).abs() < 1e-9 && (v.y - p.1).abs() < 1e-9, "{id}: the scene keeps the pose");
            assert!((r.speed - 20.0).abs() < 1e-6, "{id}: SUMO's speed {}", r.speed);
            assert_eq!(r.lane, Some(lane), "{id}");
            assert_eq!(env.vehicle_id(key).unwrap(), id);
        }
        if along_lane {
            // at the very end of its lane (its route ends there): still in SUMO
            let l = env.road().lane(lane);
            let front = l.nominal_length - 0.05;
            let (c, heading) = l.centre.point_at(front * l.centre.length() / l.nominal_length - 2.25);
            let placement = Placement { id: id.into(), x: c.x, y: c.y, heading, speed: 20.0, length: 4.5, width: 1.8, vclass: "passenger", on_lane: Some((lane, front)), in_sumo: true };
            assert!(env.place(vec![placement]).unwrap().is_empty());
            env.step(&[]).unwrap();
            let key = env.placed_key(id).expect("placed");
            assert!(env.scene_index(key).is_some(), "{id} left SUMO at its lane's end");
        }
        env.place(Vec::new()).unwrap();
        env.step(&[]).unwrap();
    }
    // no longer placed: gone from SUMO
    env.place(Vec::new()).unwrap();
    env.step(&[]).unwrap();
    let ids: Vec<String> = (0..env.scene().len()).map(|i| env.scene().vehicles()[i].state.key).collect::<Vec<_>>().into_iter().map(|k| env.vehicle_id(k).unwrap().to_string()).collect();
    assert!(!ids.iter().any(|id| id == "log.1"), "{ids:?}");
    // a placement no lane can carry is refused, not added
    let far = Placement { id: "nowhere".into(), x: 5000.0, y: 5000.0, heading: 0.0, speed: 0.0, length: 4.5, width: 1.8, vclass: "passenger", on_lane: None, in_sumo: true };
    assert_eq!(env.place(vec![far]).unwrap().len(), 1);
}

/// A placed vehicle SUMO does not carry is in the scene alone, at its pose,
/// under the key SUMO gives it when it enters: it goes in and out of SUMO
/// with its history, and neither the controller nor SUMO can drive it.
#[test]
fn placed_vehicles_outside_sumo_are_in_the_scene_alone_and_keep_their_key() {
    let _g = sumo_lock();
    let (mut env, _) = Environment::open(config(Selection::Ids(Vec::new()), 1)).unwrap();
    let lane = env.road().lane_index("up_1").unwrap();
    let at = |env: &Environment, s: f64, in_sumo: bool| {
        let (c, heading) = env.road().lane(lane).centre.point_at(s);
        Placement { id: "log.9".into(), x: c.x, y: c.y, heading, speed: 20.0, length: 4.5, width: 1.8, vclass: "passenger", on_lane: None, in_sumo }
    };
    let mut key = None;
    for (k, in_sumo) in [false, false, true, true, false, false, true].into_iter().enumerate() {
        let p = at(&env, 30.0 + 2.0 * k as f64, in_sumo);
        assert!(env.place(vec![p.clone()]).unwrap().is_empty());
        env.step(&[]).unwrap();
        let here = env.placed_key("log.9").expect("placed");
        assert_eq!(*key.get_or_insert(here), here, "step {k}: one key throughout");
        let i = env.scene_index(here).expect("in the scene");
        let v = env.scene().vehicles()[i].state;
        assert!((v.x - p.x).abs() < 1e-9 && (v.y - p.y).abs() < 1e-9 && (v.speed - 20.0).abs() < 1e-9, "step {k}: at its pose");
        assert_eq!(env.scene().vehicles()[i].position.map(|p| p.lane), Some(lane), "step {k}");
        assert_eq!(env.record(i).is_some(), in_sumo, "step {k}: SUMO's record");
        assert_eq!(env.simulation().vehicle_handle("log.9").is_ok(), in_sumo, "step {k}: in SUMO");
        // the history goes on in and out of SUMO: 20 m/s held, no acceleration after the first step
        if k > 0 {
            assert!(env.observe(&[i])[0].features[sumo_gail::features::index::ACCEL].abs() < 1e-9, "step {k}");
        }
    }
    env.place(vec![at(&env, 50.0, false)]).unwrap();
    env.step(&[]).unwrap();
    // SUMO's drivers cannot take it; the controller can, outside SUMO
    let err = env.release_placed("log.9", &[]).unwrap_err().to_string();
    assert!(err.contains("log.9") && err.contains("outside SUMO"), "{err}");
    let first = env.take_over_placed("log.9", &[]).unwrap().expect("an agent");
    assert_eq!((first.key, first.new), (key.unwrap(), true));
    for k in 0..10 {
        env.place(Vec::new()).unwrap();
        let r = env.step(&[Action { accel: 1.0, turn_rate: 0.0 }]).unwrap();
        let me = &r.agents[0];
        assert!(!me.done, "step {k}: {:?}", me.end_reason);
        let i = env.scene_index(me.key).expect("in the scene");
        assert!(env.record(i).is_none() && env.simulation().vehicle_handle("log.9").is_err(), "step {k}: not in SUMO");
        let v = env.scene().vehicles()[i];
        assert_eq!(v.position.map(|p| p.lane), Some(lane), "step {k}: located on its lane by the scene");
        assert!((v.state.speed - (20.0 + 0.1 * (k + 1) as f64)).abs() < 1e-9, "step {k}: the dynamics' speed {}", v.state.speed);
        assert!((me.observation.features[sumo_gail::features::index::ACCEL] - 1.0).abs() < 1e-6 || k == 0, "step {k}");
    }
    // driving it elsewhere than its lane's end: done when it would leave, and gone
    let mut steps = 0;
    while !env.agents().is_empty() && steps < 400 {
        env.step(&[Action { accel: 0.0, turn_rate: 0.0 }]).unwrap();
        steps += 1;
    }
    assert!(env.agents().is_empty(), "it left the network");
    env.step(&[]).unwrap();
    assert!(env.scene_index(key.unwrap()).is_none());
}

#[test]
fn sumo_has_a_controlled_vehicle_where_the_dynamics_put_it_keeping_and_changing_lanes() {
    let _g = sumo_lock();
    // among SUMO's own drivers: a car off its lane's centre line, changing
    // lanes, goes by its pose
    let (mut env, _) = Environment::open(config(Selection::Ids(vec!["main_1.3".into()]), 2)).unwrap();
    for _ in 0..300 {
        if !env.agents().is_empty() {
            break;
        }
        env.step(&[]).unwrap();
    }
    assert!(!env.agents().is_empty(), "main_1.3 departed");
    let seen = drive_one_lane_change(&mut env, 0.8);
    assert!(seen.along_lane >= 3 && seen.by_pose >= 5 && seen.neither == 0, "both ways of placing it: {seen:?}");
    // libsumo holds one simulation per process
    env.close().unwrap();
    // alone in SUMO (a replayed background), nothing sees more than its lane and
    // the position along it: along the lane all the way
    let mut c = EnvConfig::new(repo().join("sumo_nets/us101/us101.sumocfg"));
    c.selection = Selection::Ids(Vec::new());
    c.quiet_sumo = true;
    let (mut env, _) = Environment::open(c).unwrap();
    let lane = env.road().lane_index("main_in_1").unwrap();
    let (p, heading) = env.road().lane(lane).centre.point_at(40.0);
    let car = Placement { id: "log.1".into(), x: p.x, y: p.y, heading, speed: 15.0, length: 4.5, width: 1.8, vclass: "passenger", on_lane: None, in_sumo: true };
    env.place(vec![car]).unwrap();
    env.step(&[]).unwrap();
    assert!(env.take_over_placed("log.1", &[env.road().edges()[env.road().lane(lane).edge].id.clone()]).unwrap().is_some());
    let seen = drive_one_lane_change(&mut env, 2.0);
    // SUMO keeps the lateral offset it was inserted at while the car's own moves over a lane
    let spread = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
    assert!(seen.by_pose == 0 && spread(&seen.sumo_lateral) < 1e-6 && spread(&seen.offset) > 1.5, "along the lane all the way: {seen:?}");
}

/// Drives the one controlled car straight on, through a lane change to the
/// left and straight on, checking each step that SUMO's record of it is the pose the
/// dynamics integrated (same speed, the lane of its front, the front at the
/// same place along it, its centre within `lateral` metres).
fn drive_one_lane_change(env: &mut Environment, lateral: f64) -> Placing {
    let mut seen = Placing::default();
    let mut changes_left = 0;
    let mut previous = None;
    for step in 0..60 {
        // straight on, a lane change to the left (heading out and back), straight on
        let turn_rate = match step {
            20..=29 => 0.15,
            30..=39 => -0.15,
            _ => 0.0,
        };
        // on a bend, the turn the lane takes besides
        let bend = env.agents().iter().map(|a| env.road().locate(a.state.x, a.state.y, a.state.heading, None).map_or(0.0, |p| p.frenet.curvature * a.state.speed)).collect::<Vec<_>>();
        let actions: Vec<Action> = bend.iter().map(|b| Action { accel: 0.0, turn_rate: turn_rate + b }).collect();
        env.step(&actions).unwrap();
        let me = env.agents().first().cloned().expect("still driven");
        let i = env.scene_index(me.key).expect("in the scene");
        let r = *env.record(i).expect("SUMO carries it");
        let s = me.state;
        assert!((r.speed - s.speed).abs() < 1e-6, "step {step}: SUMO's speed {} vs {}", r.speed, s.speed);
        let (front_x, front_y) = (s.x + 0.5 * me.length * math::cos(s.heading), s.y + 0.5 * me.length * math::sin(s.heading));
        let front = env.road().locate(front_x, front_y, s.heading, r.lane).expect("on the road");
        assert_eq!(r.lane, Some(front.lane), "step {step}");
        let lane = env.road().lane(front.lane);
        assert!((r.lane_pos - lane.sumo_position(front.frenet.s)).abs() < 0.05, "step {step}: SUMO's lane position {} vs {}", r.lane_pos, lane.sumo_position(front.frenet.s));
        assert!(math::hypot(r.x, r.y) > 0.0 && math::hypot(r.x - s.x, r.y - s.y) < lateral, "step {step}: SUMO has it {} m away", math::hypot(r.x - s.x, r.y - s.y));
        // either at its heading (placed by pose) or, keeping its lane, on the lane's
        // (which tells the two apart where the headings differ)
        if (s.heading - front.frenet.lane_heading).abs() > 1e-3 {
            if (r.heading - s.heading).abs() < 1e-3 {
                seen.by_pose += 1;
            } else if (r.heading - front.frenet.lane_heading).abs() < 1e-3 {
                seen.along_lane += 1;
            } else {
                seen.neither += 1;
            }
        }
        seen.sumo_lateral.push(r.lateral);
        seen.offset.push(env.road().locate(s.x, s.y, s.heading, None).map_or(0.0, |p| p.frenet.offset + env.road().lane(p.lane).width_right));
        if previous.is_some_and(|p| env.road().lane(p).left == Some(front.lane)) {
            changes_left += 1;
        }
        previous = Some(front.lane);
    }
    assert_eq!(changes_left, 1, "one lane change to the left");
    seen
}

/// How SUMO showed a controlled car, step by step: on its own heading (placed
/// by its pose), on the lane's (moved along it; told apart where the two
/// differ), or neither (on a bend, a car moved along the lane points along
/// its chord); SUMO's lateral offset and the car's own from the road's right edge.
#[derive(Debug, Default)]
struct Placing {
    along_lane: usize,
    by_pose: usize,
    neither: usize,
    sumo_lateral: Vec<f64>,
    offset: Vec<f64>,
}
