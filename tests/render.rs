//! `sumo-gail render` on hand-made FCD files: the boxes are drawn where they
//! are, in their colours, and the animation has the frames asked for.
mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::scratch_dir;
use sumo_gail::render::{COLLISION, CONTROLLED, OFF_ROAD, SUMO_CAR};

fn render(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sumo-gail")).arg("render").args(args).output().unwrap()
}

fn text(out: &Output) -> String {
    format!("{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// Every frame of a GIF, composed (a frame's transparent pixels keep the
/// previous frame's), as RGB.
fn frames(gif_file: &Path) -> (u32, u32, Vec<Vec<[u8; 3]>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(gif_file).unwrap()).unwrap();
    let (w, h) = (decoder.width() as usize, decoder.height() as usize);
    let mut canvas = vec![[0u8; 3]; w * h];
    let mut out = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let p = &frame.buffer[4 * (y * frame.width as usize + x)..][..4];
                if p[3] > 0 {
                    canvas[(y + frame.top as usize) * w + x + frame.left as usize] = [p[0], p[1], p[2]];
                }
            }
        }
        out.push(canvas.clone());
    }
    (w as u32, h as u32, out)
}

const HEADER: &str = "timestep_time;vehicle_angle;vehicle_id;vehicle_lane;vehicle_pos;vehicle_slope;vehicle_speed;vehicle_type;vehicle_x;vehicle_y;vehicle_controlled;vehicle_length;vehicle_width;vehicle_event";

/// Three vehicles heading east (SUMO angle 90) for 2 s: a controlled one
/// whose centre is at (500, 300), a SUMO one 20 m ahead of it, and a
/// controlled one 20 m behind that collides from 1 s on and goes off the road at 2 s.
fn scene(dir: &Path) -> std::path::PathBuf {
    let mut text = String::from(HEADER);
    text.push('\n');
    for k in 0..=20 {
        let t = k as f64 * 0.1;
        // the front is half a length (2.5 m) ahead of the centre
        text.push_str(&format!("{t:.2};90.00;ego;;0;0;0;car;502.50;300.00;1;5.00;2.00;\n"));
        text.push_str(&format!("{t:.2};90.00;sumo;;0;0;0;car;522.50;300.00;0;5.00;2.00;\n"));
        let event = if k == 20 { "off_road" } else if k >= 10 { "collision" } else { "" };
        text.push_str(&format!("{t:.2};90.00;crash;;0;0;0;car;482.50;300.00;1;5.00;2.00;{event}\n"));
    }
    let path = dir.join("scene.csv");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn render_draws_each_box_where_it_is_and_writes_the_frames_asked_for() {
    let dir = scratch_dir("render_boxes");
    let fcd = scene(&dir);
    let gif_file = dir.join("scene.gif");
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    // 100 m over 400 px: 4 px per metre, centred on the ego car
    let out = render(&[fcd.to_str().unwrap(), "--net", net.to_str().unwrap(), "--out", gif_file.to_str().unwrap(), "--centre", "500,300", "--view-width", "100", "--size", "400x200", "--fps", "5"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("11 frames"), "{}", text(&out));
    let (w, h, frames) = frames(&gif_file);
    assert_eq!((w, h), (400, 200));
    assert_eq!(frames.len(), 11, "2 s at 5 frames a second, both ends included");
    let at = |frame: &Vec<[u8; 3]>, x: f64, y: f64| frame[((100.0 - (y - 300.0) * 4.0) as usize) * 400 + (200.0 + (x - 500.0) * 4.0) as usize];
    for (k, frame) in frames.iter().enumerate() {
        assert_eq!(at(frame, 500.0, 300.0), CONTROLLED, "frame {k}: the ego car's centre");
        assert_eq!(at(frame, 502.0, 300.7), CONTROLLED, "frame {k}: inside its box, near the front left");
        assert_ne!(at(frame, 503.5, 300.0), CONTROLLED, "frame {k}: a metre beyond its front");
        assert_ne!(at(frame, 500.0, 301.6), CONTROLLED, "frame {k}: beyond its side");
        assert_eq!(at(frame, 520.0, 300.0), SUMO_CAR, "frame {k}: SUMO's car");
        let crash = at(frame, 480.0, 300.0);
        let expected = match k {
            0..=4 => CONTROLLED,
            5..=9 => COLLISION,
            _ => OFF_ROAD,
        };
        assert_eq!(crash, expected, "frame {k} (t = {:.1} s): the crashing car", k as f64 * 0.2);
    }
    // a range the file does not cover, and a vehicle it does not hold, are named
    let out = render(&[fcd.to_str().unwrap(), "--net", net.to_str().unwrap(), "--out", gif_file.to_str().unwrap(), "--from", "5"]);
    assert!(!out.status.success() && text(&out).contains("no step between"), "{}", text(&out));
    let out = render(&[fcd.to_str().unwrap(), "--net", net.to_str().unwrap(), "--out", gif_file.to_str().unwrap(), "--follow", "nobody"]);
    assert!(!out.status.success() && text(&out).contains("--follow nobody"), "{}", text(&out));
}

#[test]
fn a_bad_fcd_file_is_named_with_its_line() {
    let dir = scratch_dir("render_bad");
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    let cases = [
        (format!("{HEADER}\n0.00;90.00;a;;0;0;0;car;1.0;2.0;1;5.00;2.00;\n0.10;90.00;a;;0;0;0;car;x;2.0;1;5.00;2.00;\n"), "line 3"),
        (format!("{HEADER}\n0.10;90.00;a;;0;0;0;car;1.0;2.0;1;5.00;2.00;\n0.00;90.00;a;;0;0;0;car;1.0;2.0;1;5.00;2.00;\n"), "time order"),
        (format!("{HEADER}\n0.00;90.00;a;;0;0;0;car;1.0;2.0;1;5.00;2.00;explosion\n"), "vehicle_event 'explosion'"),
        ("timestep_time;vehicle_id\n0.0;a\n".to_string(), "lacks the column 'vehicle_x'"),
        (format!("{HEADER}\n"), "no rows"),
    ];
    for (i, (content, expected)) in cases.iter().enumerate() {
        let fcd = dir.join(format!("bad{i}.csv"));
        std::fs::write(&fcd, content).unwrap();
        let out = render(&[fcd.to_str().unwrap(), "--net", net.to_str().unwrap(), "--out", dir.join("x.gif").to_str().unwrap()]);
        let said = text(&out);
        assert!(!out.status.success() && said.contains(expected) && said.contains(fcd.to_str().unwrap()), "case {i}: {said}");
        assert!(!dir.join("x.gif").exists(), "case {i}: no half-written output");
    }
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = scratch_dir("render_inputs");
    let fcd = scene(&dir);
    let before = std::fs::read(&fcd).unwrap();
    let net = common::repo().join("sumo_nets/synthetic/synthetic.net.xml");
    for (out_path, what) in [(fcd.clone(), "the FCD file"), (net.clone(), "the network")] {
        let out = render(&[fcd.to_str().unwrap(), "--net", net.to_str().unwrap(), "--out", out_path.to_str().unwrap()]);
        let said = text(&out);
        assert!(!out.status.success() && said.contains(what) && said.contains("--out"), "{said}");
    }
    assert_eq!(std::fs::read(&fcd).unwrap(), before, "the FCD file is what it was");
    assert!(std::fs::read_to_string(&net).unwrap().starts_with("<?xml"), "the network is what it was");
}
