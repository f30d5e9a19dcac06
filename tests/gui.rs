//! `run --gui` inside sumo-gui, on a virtual display (xvfb-run, installed by
//! the Makefile's `deps`), and without a display.
mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{scratch_dir, synthetic_config};

/// `sumo-gail ARGS` under a fresh virtual X display.
fn under_xvfb(args: &[&str]) -> Output {
    Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1600x1000x24", env!("CARGO_BIN_EXE_sumo-gail")])
        .args(args)
        .output()
        .expect("xvfb-run (Debian: apt-get install xvfb xauth; `make deps` does)")
}

fn text(out: &Output) -> String {
    format!("{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// Pixels of an RGB(A) PNG within `tolerance` of `colour` on every channel.
fn pixels_of(png_file: &Path, colour: [u8; 3], tolerance: u8) -> usize {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png_file).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().expect("a PNG of a sane size")];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    buf[..info.buffer_size()].chunks(channels).filter(|p| (0..3).all(|c| p[c].abs_diff(colour[c]) <= tolerance)).count()
}

/// The closed loop in sumo-gui steps to the end, the controlled cars show
/// their controller's colour in a screenshot taken through libsumo, the view
/// follows the car asked for, and the trajectories are those of a run without
/// the GUI, byte for byte.
#[test]
fn run_in_sumo_gui_colours_the_controlled_cars_and_changes_nothing_else() {
    let dir = scratch_dir("gui_run");
    let config = synthetic_config();
    let (shot, fcd_gui, fcd_plain) = (dir.join("view.png"), dir.join("gui.csv"), dir.join("plain.csv"));
    let common = ["--policy", "idm-mobil", "--control-fraction", "0.5", "--steps", "300", "--seed", "5", "--quiet"];
    let mut args = vec!["run", config.to_str().unwrap()];
    args.extend(common);
    args.extend(["--fcd-out", fcd_gui.to_str().unwrap(), "--gui", "--gui-screenshot", shot.to_str().unwrap()]);
    let out = under_xvfb(&args);
    let said = text(&out);
    assert!(out.status.success(), "{said}");
    assert!(said.contains("controlled cars (idm-mobil) green") && said.contains("collision flashes red"), "the legend: {said}");
    assert!(said.contains("300 steps"), "{said}");
    // IDM + MOBIL's green (50, 205, 50): a few cars' worth of pixels
    let green = pixels_of(&shot, [50, 205, 50], 12);
    assert!(green > 30, "{green} green pixels in {}", shot.display());

    let plain = Command::new(env!("CARGO_BIN_EXE_sumo-gail"))
        .args(["run", config.to_str().unwrap()])
        .args(common)
        .args(["--fcd-out", fcd_plain.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(plain.status.success(), "{}", text(&plain));
    assert!(std::fs::read(&fcd_gui).unwrap() == std::fs::read(&fcd_plain).unwrap(), "the GUI changed the trajectories");

    // the view follows a car that enters later; one that never comes is named
    for (id, found) in [("main_0.2", true), ("nobody", false)] {
        let out = under_xvfb(&["run", config.to_str().unwrap(), "--steps", "200", "--quiet", "--gui", "--gui-track", id]);
        let said = text(&out);
        assert!(out.status.success(), "{said}");
        assert_eq!(!said.contains(&format!("--gui-track '{id}' never appeared")), found, "{said}");
    }
}

#[test]
fn without_a_display_gui_says_so() {
    let config = synthetic_config();
    for display in [None, Some(":987")] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sumo-gail"));
        cmd.args(["run", config.to_str().unwrap(), "--steps", "10", "--gui", "--quiet"]);
        match display {
            Some(d) => cmd.env("DISPLAY", d),
            None => cmd.env_remove("DISPLAY"),
        };
        let out = cmd.output().unwrap();
        let said = text(&out);
        assert_eq!(out.status.code(), Some(1), "{said}");
        assert!(said.contains("--gui needs a display") || said.contains("does not answer"), "{said}");
        assert!(said.contains("xvfb-run"), "the way out is named: {said}");
    }
    // the GUI's options need --gui
    let out = Command::new(env!("CARGO_BIN_EXE_sumo-gail")).args(["run", config.to_str().unwrap(), "--gui-track", "x"]).output().unwrap();
    assert!(!out.status.success() && text(&out).contains("--gui"), "{}", text(&out));
}

/// A sweep's cell replayed inside sumo-gui gives the metrics it recorded
/// without the GUI, bit for bit.
#[test]
fn a_sweep_cell_replayed_in_sumo_gui_reproduces_its_record() {
    let dir = scratch_dir("gui_sweep_replay");
    let plan = dir.join("plan.toml");
    let contents = format!(
        "name = \"gui\"\nseed = 1\n[[models]]\nname = \"idm\"\ndriver = \"idm-mobil\"\n[[scenarios]]\nname = \"synthetic\"\nsumocfg = \"{}\"\nsteps = 200\ncontrol_fraction = 0.5\n[sampler]\nkind = \"random\"\npoints = 1\n",
        synthetic_config().display()
    );
    std::fs::write(&plan, contents).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sumo-gail")).arg("sweep").arg(&plan).arg("--out").arg(dir.join("out")).arg("--quiet").output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let results = dir.join("out/results.jsonl");
    let out = under_xvfb(&["sweep", "replay", results.to_str().unwrap(), "0", "--gui"]);
    let said = text(&out);
    assert!(out.status.success() && said.contains("reproduced: every metric equals the record, bit for bit"), "{said}");
}
