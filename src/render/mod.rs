//! Top-down animations of a run: the lanes of the SUMO network, every vehicle
//! as its box (controlled ones in their own colour, a collision or an off-road
//! step marked), a time stamp and a legend, written as an animated GIF.
//!
//! Frames are drawn with plotters into RGB buffers in parallel, mapped to a
//! fixed palette (so every colour is exact, and no quantiser runs), and each
//! frame after the first stores only the pixels that changed (the others are
//! transparent over the previous frame), which keeps a fixed view's file small.

pub mod fcd;

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use ab_glyph::{Font, FontVec, PxScale, ScaleFont};
use plotters::prelude::*;
use rayon::prelude::*;

use crate::math;
use crate::output::AtomicFile;
use crate::road::RoadNetwork;
pub use fcd::{Event, FcdStep, FcdVehicle};

/// The palette: every colour a frame uses, by index.
pub const BACKGROUND: [u8; 3] = [28, 36, 28];
pub const ROAD: [u8; 3] = [82, 82, 82];
pub const MARKING: [u8; 3] = [190, 190, 190];
pub const SUMO_CAR: [u8; 3] = [240, 200, 60];
pub const CONTROLLED: [u8; 3] = [30, 144, 255];
pub const COLLISION: [u8; 3] = [255, 0, 0];
pub const OFF_ROAD: [u8; 3] = [255, 0, 255];
pub const EMERGENCY_BRAKE: [u8; 3] = [255, 120, 0];
pub const TEXT: [u8; 3] = [255, 255, 255];
const PALETTE: [[u8; 3]; 9] = [BACKGROUND, ROAD, MARKING, SUMO_CAR, CONTROLLED, COLLISION, OFF_ROAD, EMERGENCY_BRAKE, TEXT];
/// The palette index that means "as in the previous frame".
const UNCHANGED: u8 = PALETTE.len() as u8;
/// Frames drawn at once (each holds an RGB buffer while it is drawn).
const BATCH: usize = 32;

/// What part of the network the animation shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Window {
    /// The whole network.
    Network,
    /// A rectangle, network metres (x0, y0, x1, y1).
    Region([f64; 4]),
    /// Centred on a vehicle, this many metres wide.
    Follow { id: String, width: f64 },
    /// Centred on a point (network metres), this many metres wide.
    Centre { centre: (f64, f64), width: f64 },
}

#[derive(Debug, Clone, PartialEq)]
pub struct RenderConfig {
    /// Pixels.
    pub size: (u32, u32),
    pub fps: u32,
    /// Seconds of simulated time; None: the file's first / last step.
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub window: Window,
    /// The picture turned counter-clockwise by this much, radians (a road
    /// that runs diagonally can be shown level).
    pub rotation: f64,
}

impl RenderConfig {
    /// Every value in its range; the message names the option.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Config(m));
        if !(16..=4096).contains(&self.size.0) || !(16..=4096).contains(&self.size.1) {
            return bad(format!("--size {}x{}: each side must be 16 to 4096 pixels", self.size.0, self.size.1));
        }
        if !(1..=50).contains(&self.fps) {
            return bad(format!("--fps {}: must be 1 to 50 (GIF frame times are hundredths of a second)", self.fps));
        }
        for (flag, t) in [("--from", self.from), ("--to", self.to)] {
            if t.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
                return bad(format!("{flag} {}: must be a number of seconds, 0 or more", t.unwrap_or_default()));
            }
        }
        if !self.rotation.is_finite() {
            return bad("--rotate: must be a number of degrees".into());
        }
        if let (Some(a), Some(b)) = (self.from, self.to) {
            if b < a {
                return bad(format!("--to {b} is before --from {a}"));
            }
        }
        match &self.window {
            Window::Region([x0, y0, x1, y1]) if !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x1 > x0 && y1 > y0) => {
                bad(format!("--region {x0},{y0},{x1},{y1}: must be x0,y0,x1,y1 with x1 > x0 and y1 > y0"))
            }
            Window::Follow { width, .. } | Window::Centre { width, .. } if !(width.is_finite() && *width > 1.0) => bad(format!("--view-width {width}: must be more than 1 m")),
            Window::Centre { centre: (x, y), .. } if !(x.is_finite() && y.is_finite()) => bad(format!("--centre {x},{y}: must be two numbers")),
            _ => Ok(()),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Fcd(#[from] fcd::FcdError),
    #[error("the FCD file has no step between {from:.1} s and {to:.1} s (it covers {first:.1} to {last:.1} s)")]
    NoSteps { from: f64, to: f64, first: f64, last: f64 },
    #[error("--follow {0}: no such vehicle in the chosen time range")]
    UnknownVehicle(String),
    #[error("the font for the time stamp: {0}")]
    Font(String),
    #[error("drawing frame {frame}: {message}")]
    Draw { frame: usize, message: String },
    #[error("writing '{path}': {message}")]
    Write { path: PathBuf, message: String },
}

/// What a render made.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    pub frames: usize,
    pub from: f64,
    pub to: f64,
    pub bytes: u64,
}

/// The time stamp's font (`crate::fonts`).
pub fn load_font() -> Result<FontVec, RenderError> {
    let (path, bytes) = crate::fonts::read().map_err(RenderError::Font)?;
    FontVec::try_from_vec(bytes).map_err(|e| RenderError::Font(format!("{path}: {e}")))
}

/// The road as drawn: each lane's outline, and the boundaries of the normal
/// (not junction) lanes as markings. Network metres.
pub struct RoadShape {
    lanes: Vec<Vec<(f64, f64)>>,
    markings: Vec<Vec<(f64, f64)>>,
    bounds: [f64; 4],
}

impl RoadShape {
    pub fn new(road: &RoadNetwork) -> RoadShape {
        let (mut lanes, mut markings) = (Vec::new(), Vec::new());
        let mut bounds = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for lane in road.lanes() {
            let points: Vec<(f64, f64)> = lane.centre.points().iter().map(|p| (p.x, p.y)).collect();
            let (left, right) = (offset(&points, 0.5 * lane.width), offset(&points, -0.5 * lane.width));
            for &(x, y) in left.iter().chain(&right) {
                bounds = [bounds[0].min(x), bounds[1].min(y), bounds[2].max(x), bounds[3].max(y)];
            }
            if !lane.internal {
                markings.push(left.clone());
                markings.push(right.clone());
            }
            lanes.push(left.into_iter().chain(right.into_iter().rev()).collect());
        }
        RoadShape { lanes, markings, bounds }
    }
}

/// A polyline moved sideways by `d` (left positive), each vertex along the
/// mean normal of its segments.
fn offset(points: &[(f64, f64)], d: f64) -> Vec<(f64, f64)> {
    let n = points.len();
    let normal = |i: usize| {
        let (a, b) = (points[i], points[(i + 1).min(n - 1)]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = math::hypot(dx, dy).max(1e-9);
        (-dy / len, dx / len)
    };
    (0..n)
        .map(|i| {
            let (a, b) = (normal(i.saturating_sub(1).min(n.saturating_sub(2))), normal(i.min(n.saturating_sub(2))));
            let (mx, my) = (a.0 + b.0, a.1 + b.1);
            let len = math::hypot(mx, my).max(1e-9);
            (points[i].0 + d * mx / len, points[i].1 + d * my / len)
        })
        .collect()
}

/// Network metres to pixels.
#[derive(Debug, Clone, Copy)]
struct View {
    centre: (f64, f64),
    metres_per_pixel: f64,
    size: (u32, u32),
    /// (sin, cos) of the picture's rotation.
    turn: (f64, f64),
}

impl View {
    /// The smallest scale that shows `bounds` (network metres) whole, turned by `rotation`.
    fn fit(bounds: [f64; 4], size: (u32, u32), rotation: f64) -> View {
        let turn = math::sin_cos(rotation);
        let centre = (0.5 * (bounds[0] + bounds[2]), 0.5 * (bounds[1] + bounds[3]));
        let mut view = View { centre, metres_per_pixel: 1.0, size, turn };
        let corners = [(bounds[0], bounds[1]), (bounds[2], bounds[1]), (bounds[2], bounds[3]), (bounds[0], bounds[3])];
        let (mut w, mut h): (f64, f64) = (1.0, 1.0);
        for c in corners {
            let (u, v) = view.turned(c);
            (w, h) = (w.max(2.0 * u.abs()), h.max(2.0 * v.abs()));
        }
        view.metres_per_pixel = 1.05 * (w / size.0 as f64).max(h / size.1 as f64);
        view
    }

    /// A point relative to the centre, turned with the picture, metres.
    fn turned(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (dx, dy) = (x - self.centre.0, y - self.centre.1);
        let (sin, cos) = self.turn;
        (cos * dx - sin * dy, sin * dx + cos * dy)
    }

    fn pixel(&self, p: (f64, f64)) -> (i32, i32) {
        let (u, v) = self.turned(p);
        let px = u / self.metres_per_pixel + 0.5 * self.size.0 as f64;
        let py = 0.5 * self.size.1 as f64 - v / self.metres_per_pixel;
        (px.round().clamp(-1e6, 1e6) as i32, py.round().clamp(-1e6, 1e6) as i32)
    }

    /// Whether the bounding box of these points (in the picture's frame) meets the image.
    fn sees(&self, points: &[(f64, f64)]) -> bool {
        let half = (0.5 * self.size.0 as f64 * self.metres_per_pixel, 0.5 * self.size.1 as f64 * self.metres_per_pixel);
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for &p in points {
            let (u, v) = self.turned(p);
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        hi.0 >= -half.0 && lo.0 <= half.0 && hi.1 >= -half.1 && lo.1 <= half.1
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The frames' times and the step each shows: every 1 / fps s from the
/// first step at or after `from` to the last at or before `to`, each showing
/// the step nearest to its time.
fn frame_steps(steps: &[FcdStep], config: &RenderConfig) -> Result<Vec<(f64, usize)>, RenderError> {
    let (first, last) = (steps[0].time, steps[steps.len() - 1].time);
    let from = config.from.unwrap_or(first).max(first);
    let to = config.to.unwrap_or(last).min(last);
    if to < from {
        return Err(RenderError::NoSteps { from: config.from.unwrap_or(first), to: config.to.unwrap_or(last), first, last });
    }
    let n = ((to - from) * config.fps as f64 + 1e-6).floor() as usize + 1;
    Ok((0..n)
        .map(|k| {
            let t = from + k as f64 / config.fps as f64;
            let after = steps.partition_point(|s| s.time < t).min(steps.len() - 1);
            let best = if after > 0 && (steps[after - 1].time - t).abs() <= (steps[after].time - t).abs() { after - 1 } else { after };
            (t, best)
        })
        .collect())
}

/// Where the view is centred at each frame: fixed, or on the followed
/// vehicle (held where it was last seen while it is not in a step).
fn views(steps: &[FcdStep], frames: &[(f64, usize)], road: &RoadShape, config: &RenderConfig) -> Result<Vec<View>, RenderError> {
    let fixed = |bounds| vec![View::fit(bounds, config.size, config.rotation); frames.len()];
    match &config.window {
        Window::Network => Ok(fixed(road.bounds)),
        Window::Region(r) => Ok(fixed(*r)),
        Window::Centre { centre, width } => {
            Ok(vec![View { centre: *centre, metres_per_pixel: width / config.size.0 as f64, size: config.size, turn: math::sin_cos(config.rotation) }; frames.len()])
        }
        Window::Follow { id, width } => {
            let at = |i: usize| steps[i].vehicles.iter().find(|v| &v.id == id).map(FcdVehicle::centre);
            let first = frames.iter().find_map(|&(_, i)| at(i)).ok_or_else(|| RenderError::UnknownVehicle(id.clone()))?;
            let mut centre = first;
            let metres_per_pixel = width / config.size.0 as f64;
            Ok(frames
                .iter()
                .map(|&(_, i)| {
                    centre = at(i).unwrap_or(centre);
                    View { centre, metres_per_pixel, size: config.size, turn: math::sin_cos(config.rotation) }
                })
                .collect())
        }
    }
}

/// Draws one frame into `buf` (RGB, `view.size`).
fn draw(buf: &mut [u8], view: &View, road: &RoadShape, step: &FcdStep, time: f64, font: &FontVec) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    {
        let area = BitMapBackend::with_buffer(buf, view.size).into_drawing_area();
        area.fill(&rgb(BACKGROUND)).map_err(|e| err(&e))?;
        for lane in road.lanes.iter().filter(|l| view.sees(l)) {
            area.draw(&Polygon::new(lane.iter().map(|&p| view.pixel(p)).collect::<Vec<_>>(), rgb(ROAD).filled())).map_err(|e| err(&e))?;
        }
        for line in road.markings.iter().filter(|l| view.sees(l)) {
            area.draw(&PathElement::new(line.iter().map(|&p| view.pixel(p)).collect::<Vec<_>>(), rgb(MARKING))).map_err(|e| err(&e))?;
        }
        // SUMO's vehicles first, so that the controlled ones and events are on top
        let mut vehicles: Vec<&FcdVehicle> = step.vehicles.iter().filter(|v| view.sees(&v.corners())).collect();
        vehicles.sort_by_key(|v| (v.controlled, v.event.is_some()));
        for v in vehicles {
            let colour = match (v.event, v.controlled) {
                (Some(Event::Collision | Event::InsertionOverlap), _) => COLLISION,
                (Some(Event::OffRoad), _) => OFF_ROAD,
                (Some(Event::EmergencyBrake), _) => EMERGENCY_BRAKE,
                (None, true) => CONTROLLED,
                (None, false) => SUMO_CAR,
            };
            let corners: Vec<(i32, i32)> = v.corners().iter().map(|&p| view.pixel(p)).collect();
            area.draw(&Polygon::new(corners, rgb(colour).filled())).map_err(|e| err(&e))?;
            if v.event.is_some() {
                // a ring, so that an event shows at any zoom
                let radius = ((0.6 * v.length) / view.metres_per_pixel).max(7.0) as i32;
                area.draw(&Circle::new(view.pixel(v.centre()), radius, rgb(colour).stroke_width(2))).map_err(|e| err(&e))?;
            }
        }
        area.present().map_err(|e| err(&e))?;
    }
    text(buf, view.size, (10, 8), &format!("t = {time:.1} s"), 20.0, font);
    legend(buf, view.size, font);
    Ok(())
}

/// The colour key along the bottom left.
fn legend(buf: &mut [u8], size: (u32, u32), font: &FontVec) {
    let mut x = 10;
    let y = size.1 as i32 - 22;
    for (colour, label) in [(CONTROLLED, "controlled"), (SUMO_CAR, "SUMO"), (COLLISION, "collision"), (OFF_ROAD, "off road")] {
        for dy in 0..10 {
            for dx in 0..10 {
                put(buf, size, x + dx, y + 4 + dy, colour);
            }
        }
        x = text(buf, size, (x + 14, y), label, 14.0, font) + 14;
    }
}

/// Writes `s` in white with its top left at `at`, pixels of at least half
/// coverage only (the palette has no blends); returns the x after it.
fn text(buf: &mut [u8], size: (u32, u32), at: (i32, i32), s: &str, px: f32, font: &FontVec) -> i32 {
    let scaled = font.as_scaled(PxScale::from(px));
    let mut x = at.0 as f32;
    let baseline = at.1 as f32 + scaled.ascent();
    for c in s.chars() {
        let glyph = scaled.scaled_glyph(c);
        let advance = scaled.h_advance(glyph.id);
        let glyph = ab_glyph::Glyph { position: ab_glyph::point(x, baseline), ..glyph };
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                if coverage >= 0.5 {
                    put(buf, size, b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32, TEXT);
                }
            });
        }
        x += advance;
    }
    x.ceil() as i32
}

fn put(buf: &mut [u8], size: (u32, u32), x: i32, y: i32, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < size.0 && (y as u32) < size.1 {
        let i = 3 * (y as usize * size.0 as usize + x as usize);
        buf[i..i + 3].copy_from_slice(&c);
    }
}

/// The palette index of each pixel (the nearest colour: plotters blends a
/// few edge pixels of lines).
fn to_palette(buf: &[u8]) -> Vec<u8> {
    let mut last = ([0u8; 3], 0u8);
    buf.chunks_exact(3)
        .map(|p| {
            let c = [p[0], p[1], p[2]];
            if c == last.0 {
                return last.1;
            }
            let distance = |q: &[u8; 3]| (0..3).map(|k| (c[k] as i32 - q[k] as i32).pow(2)).sum::<i32>();
            let index = (0..PALETTE.len()).min_by_key(|&k| distance(&PALETTE[k])).unwrap_or(0) as u8;
            last = (c, index);
            index
        })
        .collect()
}

/// Renders `steps` on `road` into an animated GIF at `out` (written whole).
pub fn render_gif(steps: &[FcdStep], road: &RoadShape, config: &RenderConfig, font: &FontVec, out: &Path) -> Result<Rendered, RenderError> {
    config.validate()?;
    let frames = frame_steps(steps, config)?;
    let views = views(steps, &frames, road, config)?;
    let write_err = |e: &dyn std::fmt::Display| RenderError::Write { path: out.to_path_buf(), message: e.to_string() };
    let file = AtomicFile::create(out).map_err(|e| write_err(&e))?;
    let (w, h) = config.size;
    let mut palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
    palette.extend([0, 0, 0]); // UNCHANGED: transparent
    let mut encoder = gif::Encoder::new(file, w as u16, h as u16, &palette).map_err(|e| write_err(&e))?;
    encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| write_err(&e))?;
    let delay = (100 / config.fps) as u16;
    let mut previous: Option<Vec<u8>> = None;
    for (batch_start, batch) in frames.chunks(BATCH).enumerate().map(|(b, f)| (b * BATCH, f)) {
        let indexed: Vec<Vec<u8>> = batch
            .par_iter()
            .enumerate()
            .map(|(k, &(time, step))| {
                let mut buf = vec![0u8; 3 * w as usize * h as usize];
                draw(&mut buf, &views[batch_start + k], road, &steps[step], time, font).map_err(|message| RenderError::Draw { frame: batch_start + k, message })?;
                Ok(to_palette(&buf))
            })
            .collect::<Result<_, RenderError>>()?;
        for full in indexed {
            let shown: Vec<u8> = match &previous {
                Some(prev) => full.iter().zip(prev).map(|(&now, &was)| if now == was { UNCHANGED } else { now }).collect(),
                None => full.clone(),
            };
            let frame = gif::Frame {
                width: w as u16,
                height: h as u16,
                buffer: Cow::Owned(shown),
                delay,
                dispose: gif::DisposalMethod::Keep,
                transparent: previous.as_ref().map(|_| UNCHANGED),
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(|e| write_err(&e))?;
            previous = Some(full);
        }
    }
    let file = encoder.into_inner().map_err(|e| write_err(&e))?;
    file.commit().map_err(|e| write_err(&e))?;
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(Rendered { frames: frames.len(), from: frames[0].0, to: frames[frames.len() - 1].0, bytes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(time: f64) -> FcdStep {
        FcdStep { time, vehicles: Vec::new() }
    }

    #[test]
    fn frames_take_the_nearest_step_at_the_asked_rate() {
        let steps: Vec<FcdStep> = (0..=100).map(|i| step(i as f64 * 0.1)).collect();
        let config = RenderConfig { size: (64, 32), fps: 5, from: Some(2.0), to: Some(4.0), window: Window::Network, rotation: 0.0 };
        let frames = frame_steps(&steps, &config).unwrap();
        assert_eq!(frames.len(), 11);
        assert_eq!(frames[0].1, 20);
        assert_eq!(frames[10].1, 40);
        assert_eq!(frames[3].1, 26);
        let late = RenderConfig { from: Some(20.0), to: None, ..config };
        assert!(matches!(frame_steps(&steps, &late), Err(RenderError::NoSteps { .. })));
    }

    #[test]
    fn a_box_has_its_front_at_the_front_and_its_size() {
        let v = FcdVehicle { id: "a".into(), front: (10.0, 0.0), heading: 0.0, length: 4.0, width: 2.0, controlled: false, event: None };
        let c = v.corners();
        assert_eq!(c[0], (10.0, 1.0));
        assert_eq!(c[2], (6.0, -1.0));
        assert_eq!(v.centre(), (8.0, 0.0));
    }

    #[test]
    fn the_view_maps_metres_to_pixels_with_y_up() {
        let view = View::fit([0.0, 0.0, 100.0, 50.0], (210, 105), 0.0);
        let (x0, y0) = view.pixel((0.0, 0.0));
        let (x1, y1) = view.pixel((100.0, 50.0));
        assert!(x0 < x1 && y0 > y1, "{x0},{y0} {x1},{y1}");
        assert_eq!(view.pixel((50.0, 25.0)), (105, 53));
        // turned a quarter left: east is up, and the tall picture still fits
        let turned = View::fit([0.0, 0.0, 100.0, 50.0], (105, 210), std::f64::consts::FRAC_PI_2);
        let (e, w) = (turned.pixel((100.0, 25.0)), turned.pixel((0.0, 25.0)));
        assert!(e.1 < w.1 && (e.0 - w.0).abs() <= 1, "{e:?} {w:?}");
        assert!(e.1 >= 0 && w.1 < 210, "{e:?} {w:?}");
    }

    #[test]
    fn bad_settings_name_their_option() {
        let ok = RenderConfig { size: (64, 32), fps: 10, from: None, to: None, window: Window::Network, rotation: 0.0 };
        for (bad, flag) in [
            (RenderConfig { fps: 0, ..ok.clone() }, "--fps"),
            (RenderConfig { size: (2, 32), ..ok.clone() }, "--size"),
            (RenderConfig { from: Some(5.0), to: Some(1.0), ..ok.clone() }, "--to"),
            (RenderConfig { window: Window::Region([0.0, 0.0, -1.0, 1.0]), ..ok.clone() }, "--region"),
            (RenderConfig { from: Some(f64::NAN), ..ok.clone() }, "--from"),
        ] {
            let message = bad.validate().unwrap_err().to_string();
            assert!(message.contains(flag), "{message}");
        }
        assert!(ok.validate().is_ok());
    }
}
