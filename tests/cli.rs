//! The `sumo-gail` binary as a user runs it.
mod common;

use std::process::Command;

use common::{scratch_dir, sumo_lock, synthetic_config, synthetic_config_with_step};

fn sumo_gail() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
}

#[test]
fn run_writes_fcd_and_metrics_and_prints_a_summary() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_run");
    let (fcd, metrics) = (dir.join("fcd.csv"), dir.join("metrics.json"));
    let out = sumo_gail()
        .args(["run", synthetic_config().to_str().unwrap(), "--policy", "idm", "--steps", "600", "--seed", "3", "--quiet"])
        .arg("--fcd-out")
        .arg(&fcd)
        .arg("--metrics-out")
        .arg(&metrics)
        .args(["--sumo-arg=--no-warnings", "--sumo-arg=true"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for line in ["vehicles controlled", "collisions", "off-road", "hard brakes", "mean speed"] {
        assert!(stdout.contains(line), "summary lacks '{line}':\n{stdout}");
    }

    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    for key in ["controlled_vehicles", "collisions", "off_road", "hard_brakes", "mean_speed"] {
        assert!(json.get(key).is_some(), "metrics lack {key}: {json}");
    }
    assert!(json["controlled_vehicles"].as_u64().unwrap() > 20);
    assert_eq!(json["collisions"].as_u64(), Some(0));
    assert!(json["mean_speed"].as_f64().unwrap() > 20.0);

    let mut reader = csv::ReaderBuilder::new().delimiter(b';').from_path(&fcd).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    for col in ["timestep_time", "vehicle_id", "vehicle_x", "vehicle_y", "vehicle_angle", "vehicle_speed", "vehicle_lane", "vehicle_pos", "vehicle_type"] {
        assert!(header.iter().any(|h| h == col), "FCD lacks {col}: {header:?}");
    }
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert!(rows.len() > 1000);
    let last_time: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!((last_time - 60.0).abs() < 1e-6, "600 steps of 0.1 s end at 60 s, got {last_time}");
    // the FCD is in SUMO's frame: on the straight mainline the angle is 90 degrees
    let up = rows.iter().find(|r| r[3].starts_with("up_")).unwrap();
    assert_eq!(&up[1], "90.00");
}

/// `make demo`'s scene with the shipped policy: it loads, drives a third of
/// the cars, and stays within loose bounds of safe driving (the README gives
/// its measured rates).
#[test]
fn the_shipped_policy_drives_the_demo_scene() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_demo");
    let metrics = dir.join("metrics.json");
    let repo = common::repo();
    let policy = repo.join("configs/policies/us101_rail_reactive.pt");
    let meta = sumo_gail::policy::GaussianPolicy::load(&policy).unwrap().meta().clone();
    assert_eq!(meta.training.method, "rail");
    let out = sumo_gail()
        .arg("run")
        .arg(repo.join("sumo_nets/us101/demo/us101-0805am-0820am.sumocfg"))
        .arg("--policy")
        .arg(format!("route:safe:lateral:{}", policy.display()))
        .args(["--control-fraction", "0.33", "--end-on-collision", "--seed", "42", "--steps", "1200", "--quiet"])
        .arg("--metrics-out")
        .arg(&metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert!(m["controlled_vehicles"].as_u64().unwrap() > 30, "{m}");
    assert!(m["agent_steps"].as_u64().unwrap() > 10_000, "{m}");
    for (rate, bound) in [("collision_rate", 0.01), ("off_road_rate", 0.03), ("hard_brake_rate", 0.03)] {
        assert!(m[rate].as_f64().unwrap() < bound, "{rate} over {bound}: {m}");
    }
    // congested, as the training data: SUMO's own drivers set the pace
    let speed = m["mean_speed"].as_f64().unwrap();
    assert!(speed > 2.0 && speed < 20.0, "{m}");
}

#[test]
fn run_refuses_bad_inputs_with_messages_that_name_them() {
    let _g = sumo_lock();
    let out = sumo_gail().args(["run", "/no/such/scenario.sumocfg", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/scenario.sumocfg"));

    // a step length that does not divide 0.1 s runs at 0.1 s, said once and recorded
    let dir = scratch_dir("cli_bad");
    for step in [0.2, 0.5, 1.0] {
        let cfg = synthetic_config_with_step(&dir, step);
        let metrics = dir.join("m.json");
        let out = sumo_gail().args(["run", cfg.to_str().unwrap(), "--quiet", "--steps", "30"]).arg("--metrics-out").arg(&metrics).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        assert_eq!(stderr.matches(&format!("step length of {step} s")).count(), 1, "{stderr}");
        let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
        assert_eq!((m["sumo_step_length"].as_f64(), m["config_step_length"].as_f64()), (Some(0.1), Some(step)), "{m}");
        assert_eq!(m["steps"].as_u64(), Some(30));
    }

    let out = sumo_gail().args(["run", synthetic_config().to_str().unwrap(), "--policy", "nonsense", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown controller 'nonsense'"));

    let out = sumo_gail().args(["run", synthetic_config().to_str().unwrap(), "--control-fraction", "1.5", "--quiet"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1.5"));
}

#[test]
fn help_explains_every_run_flag() {
    let out = sumo_gail().args(["run", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in ["--policy", "--steps", "--seed", "--control-count", "--control-fraction", "--control-ids", "--control-type", "--initial-only", "--warmup", "--fcd-out", "--metrics-out", "--sumo-arg", "--quiet"] {
        assert!(help.contains(flag), "--help lacks {flag}");
    }
}

/// Waits until `path` exists (the run has started writing), at most `secs`.
fn wait_for(path: &std::path::Path, secs: u64) {
    let until = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    while !path.exists() && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(path.exists(), "{} never appeared", path.display());
}

/// A long run (an hour of the synthetic scenario) with both outputs, interrupted.
fn interrupted_run(name: &str, signals: &[i32]) -> (std::process::Output, std::path::PathBuf) {
    let dir = scratch_dir(name);
    let child = sumo_gail()
        .args(["run", synthetic_config().to_str().unwrap(), "--quiet", "--sumo-arg=--end", "--sumo-arg=3600"])
        .arg("--fcd-out")
        .arg(dir.join("fcd.csv"))
        .arg("--metrics-out")
        .arg(dir.join("metrics.json"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the metrics file's temporary twin appears once the run has checked its outputs
    let pid = child.id();
    let temp = dir.join(format!(".metrics.json.{pid}.tmp"));
    wait_for(&temp, 60);
    std::thread::sleep(std::time::Duration::from_millis(500));
    let pid = pid as i32;
    if signals.len() > 1 {
        // stopped while the signals arrive, so that they are all pending when it
        // goes on: otherwise it may finish its outputs between two of them (a
        // loaded machine can hold this process back between the calls)
        // SAFETY: signalling and waiting for our own child process; waitpid with
        // WUNTRACED only reports the stop, the child is reaped by `wait` below.
        unsafe {
            assert_eq!(libc::kill(pid, libc::SIGSTOP), 0);
            let mut status = 0;
            assert_eq!(libc::waitpid(pid, &mut status, libc::WUNTRACED), pid);
            assert!(libc::WIFSTOPPED(status));
        }
    }
    for &s in signals {
        // SAFETY: sending a signal to our own child process.
        assert_eq!(unsafe { libc::kill(pid, s) }, 0);
    }
    if signals.len() > 1 {
        // SAFETY: as above.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGCONT) }, 0);
    }
    (child.wait_with_output().unwrap(), dir)
}

#[test]
fn an_interrupted_run_writes_whole_outputs_a_summary_and_exits_130_or_143() {
    let _g = sumo_lock();
    for (signal, code, name) in [(libc::SIGINT, 130, "SIGINT"), (libc::SIGTERM, 143, "SIGTERM")] {
        let (out, dir) = interrupted_run(&format!("cli_interrupt_{code}"), &[signal]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(code), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("vehicles controlled"), "the summary is printed: {stdout}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(name));
        let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(m["interrupted"], serde_json::Value::Bool(true), "{m}");
        assert_eq!(m["interrupted_by"].as_str(), Some(name));
        let steps = m["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < 36_000, "{m}");
        // every line of the FCD is whole, and the last step is complete
        let fcd = std::fs::read_to_string(dir.join("fcd.csv")).unwrap();
        assert!(fcd.ends_with('\n'));
        assert!(fcd.lines().all(|l| l.split(';').count() == 14), "a cut line in the FCD");
        let last_time: f64 = fcd.lines().last().unwrap().split(';').next().unwrap().parse().unwrap();
        assert!((last_time - steps as f64 * 0.1).abs() < 1e-6, "FCD ends at {last_time}, the metrics at step {steps}");
        assert!(dir.join("metrics.sumo.log").is_file(), "SUMO's log lies beside the metrics");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3, "no temporary file is left");
    }
    // a second signal stops at once: no output at all rather than half of one
    // (two different signals, so the kernel cannot merge them into one)
    let (out, dir) = interrupted_run("cli_interrupt_twice", &[libc::SIGTERM, libc::SIGINT]);
    assert!(matches!(out.status.code(), Some(130 | 143)), "{:?}", out.status);
    assert!(!dir.join("fcd.csv").exists() && !dir.join("metrics.json").exists() && !dir.join("metrics.sumo.log").exists());
}

#[test]
fn outputs_never_overwrite_inputs_or_each_other_and_are_checked_first() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_outputs");
    let cfg = synthetic_config_with_step(&dir, 0.1);
    let original = std::fs::read_to_string(&cfg).unwrap();
    let routes = common::repo().join("sumo_nets/synthetic/synthetic.rou.xml");
    let run = |extra: &[&std::ffi::OsStr]| {
        let mut c = sumo_gail();
        c.args(["run", cfg.to_str().unwrap(), "--quiet"]).args(extra);
        if !extra.iter().any(|a| *a == "--steps") {
            c.args(["--steps", "50"]);
        }
        let started = std::time::Instant::now();
        let out = c.output().unwrap();
        (out, started.elapsed())
    };
    for (flag, path, says) in [
        ("--fcd-out", cfg.clone(), "is the config"),
        ("--metrics-out", routes.clone(), "route-files"),
        ("--sumo-log", common::repo().join("sumo_nets/synthetic/synthetic.net.xml"), "net-file"),
    ] {
        let (out, _) = run(&[flag.as_ref(), path.as_os_str()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(flag) && err.contains(says), "{flag}: {err}");
    }
    assert_eq!(std::fs::read_to_string(&cfg).unwrap(), original, "the config is untouched");
    let same = dir.join("same.out");
    let (out, _) = run(&["--fcd-out".as_ref(), same.as_os_str(), "--metrics-out".as_ref(), same.as_os_str()]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("are the same file"), "{}", String::from_utf8_lossy(&out.stderr));
    let nowhere = dir.join("no/such/folder/metrics.json");
    let (out, _) = run(&["--metrics-out".as_ref(), nowhere.as_os_str(), "--steps".as_ref(), "100000".as_ref()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--metrics-out") && err.contains("cannot be written"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).is_empty(), "refused before running: {}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn numeric_flags_and_scenario_paths_are_validated() {
    let _g = sumo_lock();
    let cfg = synthetic_config();
    let fails = |args: &[&str], says: &str| {
        let out = sumo_gail().arg("run").args(args).arg("--quiet").output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(says), "{args:?}: {err}");
    };
    let c = cfg.to_str().unwrap();
    fails(&[c, "--warmup", "inf"], "--warmup inf");
    fails(&[c, "--warmup", "nan"], "--warmup NaN");
    fails(&[c, "--warmup", "-5"], "--warmup -5");
    fails(&[c, "--warmup", "400"], "reaches past the end");
    fails(&[c, "--control-fraction", "nan"], "NaN");
    let folder = common::repo().join("sumo_nets/synthetic");
    fails(&[folder.to_str().unwrap()], "is a folder");
    let net = folder.join("synthetic.net.xml");
    fails(&[net.to_str().unwrap()], "is a SUMO network");
    fails(&[c, "--sumo-arg=--bogus"], "No option with the name 'bogus' exists");
}

#[test]
fn flags_that_match_nothing_say_so() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_unmatched");
    let metrics = dir.join("m.json");
    let out = sumo_gail()
        .args(["run", synthetic_config().to_str().unwrap(), "--quiet", "--steps", "30", "--control-type", "nosuch"])
        .arg("--metrics-out")
        .arg(&metrics)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("--control-type 'nosuch'") && err.contains("car"), "the vTypes it has are listed: {err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["unmatched_type"].as_str(), Some("nosuch"), "{m}");
    let out = sumo_gail().args(["run", synthetic_config().to_str().unwrap(), "--quiet", "--steps", "10", "--control-count", "0"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--control-count 0 controls no vehicle"));
    // the steps are counted even when nothing is controlled
    assert!(String::from_utf8_lossy(&out.stdout).contains("run: 10 steps"), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn the_committed_demo_demand_enters_sumo_whole() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_demo_demand");
    let demo = common::repo().join("sumo_nets/us101/demo");
    let vehicles = std::fs::read_to_string(demo.join("us101-0805am-0820am.rou.xml")).unwrap().matches("<vehicle ").count();
    let metrics = dir.join("m.json");
    let out = sumo_gail()
        .arg("run")
        .arg(demo.join("us101-0805am-0820am.sumocfg"))
        .args(["--control-count", "0", "--quiet"])
        .arg("--metrics-out")
        .arg(&metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let sumo = &serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&metrics).unwrap()).unwrap()["sumo"];
    assert_eq!(sumo["vehicles_dropped"].as_u64(), Some(0), "{sumo}");
    assert_eq!(sumo["vehicles_loaded"].as_u64(), Some(vehicles as u64), "{sumo}");
    let entered = sumo["vehicles_departed"].as_u64().unwrap() + sumo["vehicles_waiting"].as_u64().unwrap();
    assert_eq!(entered, vehicles as u64, "every vehicle of the .rou.xml entered or waits at the end: {sumo}");
}

#[test]
fn what_sumo_dropped_is_in_the_summary_and_the_metrics() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_dropped");
    std::fs::write(
        dir.join("d.rou.xml"),
        "<routes><vType id=\"car\"/>\n<vehicle id=\"a\" type=\"car\" depart=\"2\"><route edges=\"up down\"/></vehicle>\n<vehicle id=\"b\" type=\"car\" depart=\"1\"><route edges=\"up down\"/></vehicle>\n</routes>\n",
    )
    .unwrap();
    let cfg = dir.join("d.sumocfg");
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    std::fs::write(&cfg, format!("<configuration><input><net-file value=\"{}\"/><route-files value=\"d.rou.xml\"/></input><time><end value=\"20\"/><step-length value=\"0.1\"/></time></configuration>", net.display())).unwrap();
    let (metrics, log) = (dir.join("m.json"), dir.join("sumo.log"));
    let out = sumo_gail().arg("run").arg(&cfg).arg("--quiet").arg("--metrics-out").arg(&metrics).arg("--sumo-log").arg(&log).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(stdout.contains("DROPPED BY SUMO") && stdout.contains("'b'"), "{stdout}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("Warning:"), "SUMO's warnings stay off the terminal");
    assert!(std::fs::read_to_string(&log).unwrap().contains("ignoring 'b'"));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["sumo"]["vehicles_dropped"].as_u64(), Some(1), "{m}");
    assert_eq!(m["sumo"]["dropped"][0]["id"].as_str(), Some("b"), "{m}");
}

/// A config may ask SUMO for its duration statistics (the peers' benchmark
/// scene does): the terminal shows them only with --verbose.
#[test]
fn sumo_statistics_stay_off_the_terminal_unless_verbose() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_sumo_statistics");
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    let routes = common::repo().join("sumo_nets/synthetic/synthetic.rou.xml");
    let cfg = dir.join("stats.sumocfg");
    std::fs::write(
        &cfg,
        format!(
            "<configuration><input><net-file value=\"{}\"/><route-files value=\"{}\"/></input><time><step-length value=\"0.1\"/></time>\
             <report><duration-log.statistics value=\"true\"/></report></configuration>",
            net.display(),
            routes.display()
        ),
    )
    .unwrap();
    let run = |verbose: bool| {
        let mut c = sumo_gail();
        if verbose {
            c.arg("--verbose");
        }
        let out = c.args(["run", cfg.to_str().unwrap(), "--quiet", "--steps", "20"]).arg("--sumo-log").arg(dir.join("s.log")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let plain = run(false);
    assert!(plain.starts_with("sumo-gail run:") && !plain.contains("Performance"), "{plain}");
    let verbose = run(true);
    assert!(verbose.contains("Performance") && verbose.contains("sumo-gail run:"), "{verbose}");
}

/// A vehicle SUMO cannot insert makes it print an error every step it
/// retries: in the log and the summary's count, on the terminal only with --verbose.
#[test]
fn sumos_errors_while_it_steps_stay_off_the_terminal_unless_verbose() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_step_errors");
    let bench = common::repo().join("sumo_nets/us101_like");
    // the bench scene's platoon as it was: its last car 1 m before the 7 m/s bottleneck at 7 m/s
    let routes = std::fs::read_to_string(bench.join("us101_like.rou.xml")).unwrap();
    assert!(routes.contains(r#"id="init15" type="car" route="e3_through" depart="0.00" departLane="0" departPos="130.34""#));
    std::fs::write(dir.join("r.rou.xml"), routes.replace(r#"departPos="130.34""#, r#"departPos="137.34""#)).unwrap();
    let cfg = dir.join("slow.sumocfg");
    let net = bench.join("us101_like.net.xml");
    std::fs::write(&cfg, format!("<configuration><input><net-file value=\"{}\"/><route-files value=\"r.rou.xml\"/></input><time><step-length value=\"0.1\"/></time></configuration>", net.display())).unwrap();
    let run = |verbose: bool| {
        let mut c = sumo_gail();
        if verbose {
            c.arg("--verbose");
        }
        let out = c.args(["run", cfg.to_str().unwrap(), "--policy", "idm", "--steps", "30"]).arg("--sumo-log").arg(dir.join("s.log")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (summary, terminal) = run(false);
    assert!(!terminal.contains("init15"), "{terminal}");
    let errors = summary.lines().find(|l| l.contains("SUMO's messages")).unwrap_or_else(|| panic!("{summary}"));
    assert!(!errors.contains(" 0 errors"), "{errors}");
    assert!(std::fs::read_to_string(dir.join("s.log")).unwrap().contains("Vehicle 'init15' will not be able to depart"));
    let (_, terminal) = run(true);
    assert!(terminal.contains("Error: Vehicle 'init15' will not be able to depart"), "{terminal}");
}

/// An output that is a device or a symbolic link is written through, never
/// replaced by a file, and SUMO's log does not go beside a device.
#[test]
fn outputs_write_through_devices_and_symlinks() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_output_kinds");
    let cfg = synthetic_config();
    let target = dir.join("target.csv");
    std::os::unix::fs::symlink("target.csv", dir.join("link.csv")).unwrap();
    let out = sumo_gail()
        .args(["run", cfg.to_str().unwrap(), "--policy", "idm", "--steps", "20", "--quiet", "--fcd-out", "/dev/null", "--metrics-out"])
        .arg(dir.join("link.csv"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device(), "/dev/null is still the device");
    assert!(std::fs::symlink_metadata(dir.join("link.csv")).unwrap().file_type().is_symlink(), "the link is still a link");
    let metrics: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&target).unwrap()).unwrap();
    assert!(metrics["agent_steps"].as_u64().unwrap() > 0, "{metrics}");
    assert!(!std::path::Path::new("/dev/null.sumo.log").exists(), "no log beside a device");
}

#[test]
fn a_full_device_is_named_and_a_dash_is_stdout_with_the_summary_on_stderr() {
    let _g = sumo_lock();
    let cfg = synthetic_config();
    let run = |fcd: &str| sumo_gail().args(["run", cfg.to_str().unwrap(), "--policy", "idm", "--steps", "200", "--quiet", "--fcd-out", fcd]).output().unwrap();
    let full = run("/dev/full");
    let said = String::from_utf8_lossy(&full.stderr);
    assert!(!full.status.success() && said.contains("writing FCD output '/dev/full'") && said.contains("No space left") && !said.contains("controller"), "{said}");
    let dash = run("-");
    assert!(dash.status.success(), "{}", String::from_utf8_lossy(&dash.stderr));
    let csv = String::from_utf8_lossy(&dash.stdout);
    assert!(csv.starts_with("timestep_time;") && csv.lines().count() > 200 && csv.lines().all(|l| l.contains(';')), "stdout is the CSV alone: {}", &csv[..300.min(csv.len())]);
    assert!(String::from_utf8_lossy(&dash.stderr).contains("sumo-gail run: 200 steps"), "the summary went to stderr");
}

#[test]
fn a_training_refuses_a_held_folder_and_an_output_that_is_an_input() {
    let dir = scratch_dir("cli_train_held");
    let config = common::repo().join("tests/golden/mixture.toml");
    let train = |out: &std::path::Path, demos: &std::path::Path| sumo_gail().arg("train").arg("--config").arg(&config).arg("--set").arg(format!("data.demonstrations=\"{}\"", demos.display())).arg("--out").arg(out).output().unwrap();
    let held = dir.join("held");
    std::fs::create_dir_all(&held).unwrap();
    let lock = sumo_gail::output::lock_folder(&held, ".sumo-gail.lock").unwrap();
    let out = train(&held, &dir.join("demos"));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains(&format!("pid {}", std::process::id())), "{said}");
    drop(lock);
    // demonstrations named like the model the training writes into --out
    let out = train(&dir, &dir.join("mixture_regression"));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("is the demonstrations"), "{said}");
}

#[test]
fn any_u64_seed_runs_and_reproduces() {
    let _g = sumo_lock();
    let dir = scratch_dir("cli_seeds");
    let run = |seed: &str, name: &str| {
        let fcd = dir.join(name);
        let out = sumo_gail()
            .args(["run", synthetic_config().to_str().unwrap(), "--quiet", "--steps", "100", "--control-fraction", "0.5", "--seed", seed])
            .arg("--fcd-out")
            .arg(&fcd)
            .output()
            .unwrap();
        assert!(out.status.success(), "--seed {seed}: {}", String::from_utf8_lossy(&out.stderr));
        std::fs::read(&fcd).unwrap()
    };
    let a = run("18446744073709551615", "a.csv");
    assert_eq!(a, run("18446744073709551615", "b.csv"), "the same seed, the same run");
    assert_ne!(a, run("2147484", "c.csv"), "seeds past SUMO's 31 bits still differ");
    let help = String::from_utf8_lossy(&sumo_gail().args(["run", "--help"]).output().unwrap().stdout).into_owned();
    assert!(help.contains("18446744073709551615"), "--help says what seeds may be");
}

#[test]
fn curves_draws_the_shipped_training_logs_and_names_a_bad_one() {
    let dir = scratch_dir("cli_curves");
    let logs = ["docs/shipped_policy/rail_phase1_log.csv", "docs/shipped_policy/rail_phase2_log.csv"].map(|p| common::repo().join(p));
    let out = sumo_gail().arg("curves").args(&logs).arg("--out").arg(dir.join("curves.png")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("1109 iterations in 2 log(s)"));
    for f in ["curves.svg", "curves.png"] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 10_000, "{f}");
    }
    let bad = dir.join("bad_log.csv");
    std::fs::write(&bad, "iteration,kl\n1,0.01\n2,fast\n").unwrap();
    let out = sumo_gail().arg("curves").arg(&bad).arg("--out").arg(dir.join("bad.svg")).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad_log.csv, line 3: kl 'fast' is not a number"), "{err}");
    assert!(!dir.join("bad.svg").exists(), "nothing written for a bad log");
    // a figure onto a log it draws: refused, the log kept
    let log = dir.join("log.png");
    std::fs::copy(&logs[0], &log).unwrap();
    let out = sumo_gail().arg("curves").arg(&log).arg("--out").arg(dir.join("log.svg")).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("is a training log"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&log).unwrap(), std::fs::read(&logs[0]).unwrap());
}
