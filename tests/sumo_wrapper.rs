//! The safe SUMO wrapper against the real libsumo: errors name what they are
//! about, one simulation per process, frames converted once.
mod common;

use common::{scratch_dir, sumo_lock, synthetic_config};
use sumo_gail::ffi;
use sumo_gail::sumo::{LaunchOptions, Simulation, SumoError};

fn open_synthetic() -> Simulation {
    Simulation::open(&LaunchOptions::new(synthetic_config()).seed(1).quiet(true)).expect("the synthetic scenario loads")
}

#[test]
fn missing_config_is_an_error_naming_the_file() {
    let _g = sumo_lock();
    let err = Simulation::open(&LaunchOptions::new("/nonexistent/nowhere.sumocfg")).err().expect("must fail");
    assert!(matches!(err, SumoError::ConfigMissing(_)), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/nowhere.sumocfg"), "{err}");
}

#[test]
fn malformed_config_is_an_error_with_sumos_reason() {
    let _g = sumo_lock();
    let dir = scratch_dir("malformed");
    let bad_xml = dir.join("broken.sumocfg");
    std::fs::write(&bad_xml, "<configuration><input><net-file value=").unwrap();
    let err = Simulation::open(&LaunchOptions::new(&bad_xml)).err().expect("must fail");
    let text = err.to_string();
    assert!(matches!(err, SumoError::Load { .. }), "{err:?}");
    assert!(text.contains("broken.sumocfg"), "{text}");

    let missing_net = dir.join("missing_net.sumocfg");
    std::fs::write(&missing_net, r#"<configuration><input><net-file value="no_such.net.xml"/></input></configuration>"#).unwrap();
    let text = Simulation::open(&LaunchOptions::new(&missing_net)).err().expect("must fail").to_string();
    assert!(text.contains("missing_net.sumocfg") && text.contains("no_such.net.xml"), "{text}");

    // A failed load leaves the process able to load a good scenario.
    let sim = open_synthetic();
    sim.close().map_err(|(_, e)| e).unwrap();
}

#[test]
fn one_live_simulation_per_process() {
    let _g = sumo_lock();
    let sim = open_synthetic();
    let second = Simulation::open(&LaunchOptions::new(synthetic_config()));
    assert!(matches!(second, Err(SumoError::AlreadyOpen)));
    sim.close().map_err(|(_, e)| e).unwrap();
    // closed: a new one may open; dropping closes too
    let again = open_synthetic();
    drop(again);
    let third = open_synthetic();
    drop(third);
}

#[test]
fn after_close_libsumo_calls_fail_cleanly() {
    let _g = sumo_lock();
    open_synthetic().close().map_err(|(_, e)| e).unwrap();
    // The shim catches libsumo's exception: an error code and a message, no crash.
    let status = unsafe { ffi::sg_step() };
    assert_ne!(status, ffi::sg_status::SG_OK);
    let message = unsafe { std::ffi::CStr::from_ptr(ffi::sg_last_error()) }.to_string_lossy().into_owned();
    assert!(!message.is_empty());
    let mut n = 0;
    let status = unsafe { ffi::sg_read_vehicles(std::ptr::null_mut(), 0, &mut n) };
    assert_ne!(status, ffi::sg_status::SG_OK);
}

#[test]
fn unknown_vehicle_and_lane_ids_are_errors_naming_the_id() {
    let _g = sumo_lock();
    let mut sim = open_synthetic();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let err = sim.vehicle_handle("no-such-car").unwrap_err();
    assert!(matches!(&err, SumoError::UnknownVehicle(id) if id == "no-such-car"), "{err:?}");
    assert!(err.to_string().contains("no-such-car"));
    let err = sim.lane_index("no_such_lane_0").unwrap_err();
    assert!(matches!(&err, SumoError::UnknownLane(id) if id == "no_such_lane_0"), "{err:?}");
    // a real one works
    assert!(sim.lane_index("up_0").is_ok());
    let mut records = Vec::new();
    sim.read_vehicles(&mut records).unwrap();
    let first = records.first().expect("vehicles after 2 s");
    let id = sim.vehicle_id(first.handle).unwrap();
    assert_eq!(sim.vehicle_handle(&id).unwrap(), first.handle);
}

#[test]
fn vehicle_state_comes_out_as_box_centre_and_math_heading() {
    let _g = sumo_lock();
    let mut sim = open_synthetic();
    let lanes = sim.lanes().unwrap();
    let up0 = sim.lane_index("up_0").unwrap();
    let lane_y = lanes[up0].shape[0][1];
    let lane_x0 = lanes[up0].shape[0][0];
    let mut records = Vec::new();
    let mut checked = 0;
    for _ in 0..60 {
        sim.step().unwrap();
        sim.read_vehicles(&mut records).unwrap();
        for r in records.iter().filter(|r| r.lane == Some(up0)) {
            // up_0 runs along +x: SUMO's 90 degrees is heading 0, and the centre is
            // half a length behind the front bumper SUMO reports as lane position.
            assert!(r.heading.abs() < 1e-6, "{r:?}");
            assert!((r.y - lane_y).abs() < 1e-6, "{r:?}");
            assert!((r.x - (lane_x0 + r.lane_pos - 0.5 * r.length)).abs() < 1e-6, "{r:?}");
            assert!(r.length > 4.0 && r.width > 1.5);
            checked += 1;
        }
    }
    assert!(checked > 10, "only {checked} samples on up_0");
}

#[test]
fn lane_table_has_shapes_widths_and_links() {
    let _g = sumo_lock();
    let mut sim = open_synthetic();
    let lanes = sim.lanes().unwrap();
    let by_id = |id: &str| lanes.iter().position(|l| l.id == id).unwrap();
    let up0 = &lanes[by_id("up_0")];
    assert_eq!(up0.edge, "up");
    assert_eq!(up0.index_in_edge, 0);
    assert!((up0.width - 3.6).abs() < 1e-9);
    // up_0 leads into down_1 through the junction lane
    let via = &lanes[up0.successors[0]];
    assert!(via.internal, "{via:?}");
    assert_eq!(lanes[via.successors[0]].id, "down_1");
    assert!(lanes[by_id("down_0")].shape.len() > 20, "the bend is sampled densely");
}

/// A route file with the ways SUMO loses vehicles: out of order, a route with
/// no connection (ignore-route-errors drops it without a word), a lane that
/// does not exist.
fn lossy_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::write(
        dir.join("lossy.rou.xml"),
        r#"<routes>
  <vType id="car" length="4.5"/>
  <vehicle id="ok1" type="car" depart="0"><route edges="up down"/></vehicle>
  <vehicle id="late" type="car" depart="5"><route edges="up down"/></vehicle>
  <vehicle id="early" type="car" depart="3"><route edges="up down"/></vehicle>
  <vehicle id="badlane" type="car" depart="6" departLane="7"><route edges="up down"/></vehicle>
</routes>
"#,
    )
    .unwrap();
    let cfg = dir.join("lossy.sumocfg");
    std::fs::write(
        &cfg,
        format!(
            r#"<configuration><input><net-file value="{}"/><route-files value="lossy.rou.xml"/></input>
<time><end value="60"/><step-length value="0.1"/></time><processing><ignore-route-errors value="true"/></processing></configuration>"#,
            common::repo().join("sumo_nets/synthetic/synthetic.net.xml").display()
        ),
    )
    .unwrap();
    cfg
}

#[test]
fn closing_reports_every_vehicle_sumo_dropped_and_its_warnings() {
    let _g = sumo_lock();
    let dir = scratch_dir("lossy");
    let cfg = lossy_scenario(&dir);
    let mut sim = Simulation::open(&LaunchOptions::new(&cfg).quiet(true)).unwrap();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let report = sim.close().map_err(|(_, e)| e).unwrap();
    let dropped: Vec<&str> = report.dropped.iter().map(|d| d.id.as_str()).collect();
    assert_eq!(dropped, vec!["early", "badlane"], "{report:?}");
    assert!(report.dropped[0].reason.contains("not sorted"), "{report:?}");
    assert!(report.dropped[1].reason.contains("departlane"), "SUMO's warning names the reason: {report:?}");
    assert_eq!((report.vehicles_loaded, report.vehicles_departed, report.vehicles_waiting), (3, 2, 0), "{report:?}");
    assert_eq!(report.warnings, 2, "{report:?}");
    assert!(report.log.contains("ignoring 'early'"), "the log text comes back: {}", report.log);
}

#[test]
fn what_is_not_a_config_says_what_to_pass() {
    let _g = sumo_lock();
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    let err = Simulation::open(&LaunchOptions::new(&net)).err().unwrap().to_string();
    assert!(err.contains("synthetic.net.xml") && err.contains("SUMO network") && err.contains("<route-files"), "{err}");
    let dir = common::repo().join("sumo_nets/synthetic");
    let err = Simulation::open(&LaunchOptions::new(&dir)).err().unwrap().to_string();
    assert!(err.contains("is a folder"), "{err}");
    // SUMO's own reason for a bad option, continuation line included
    let mut options = LaunchOptions::new(synthetic_config()).quiet(true);
    options.extra_args.push("--bogus".into());
    let err = Simulation::open(&options).err().unwrap().to_string();
    assert!(err.contains("No option with the name 'bogus' exists"), "{err}");
}

#[test]
fn turn_signals_show_the_lane_change_sumos_drivers_want() {
    // lane_drop: up_0 ends, its cars must change left; there is no lane to its right
    let _g = sumo_lock();
    let config = common::repo().join("sumo_nets/highway_cases/lane_drop.sumocfg");
    let mut sim = Simulation::open(&LaunchOptions::new(config).seed(1).quiet(true)).expect("lane_drop loads");
    let ending = sim.lane_index("up_0").unwrap();
    let mut records = Vec::new();
    let (mut left, mut right, mut seen) = (0, 0, 0);
    for _ in 0..600 {
        sim.step().unwrap();
        sim.read_vehicles(&mut records).unwrap();
        for r in records.iter().filter(|r| r.lane == Some(ending)) {
            seen += 1;
            match r.blinker {
                1 => left += 1,
                -1 => right += 1,
                _ => {}
            }
        }
    }
    assert!(seen > 50, "only {seen} samples on up_0");
    assert!(left > 0, "no car on the ending lane signalled left ({seen} samples)");
    assert_eq!(right, 0, "cars signalled right toward no lane");
}
