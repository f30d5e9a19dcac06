//! A random highway's layout: a one-way mainline of sections (straight or
//! curved, 2-6 lanes, its own speed limit) with the elements motorway design
//! manuals list between them (on-ramps with acceleration lanes, off-ramps
//! with deceleration lanes or tapers, loop ramps, weaves, lane drops and
//! gains, left-hand exits, speed-limit changes). Pure: a seed gives the same
//! layout on every machine; `xml` writes it for netconvert.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math;

/// Lane width, m.
pub const LANE_WIDTH: f64 = 3.6;
/// The lateral acceleration a curve's speed limit allows, m/s² (a design value).
const CURVE_LATERAL_ACCEL: f64 = 2.0;

/// A point of the plane, m.
pub type Point = (f64, f64);

/// What happens at the start of a mainline section (the element it carries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Element {
    /// The road goes on; its speed limit may change.
    Plain,
    /// An on-ramp joins as a new rightmost lane that ends `accel` m later
    /// (the section is the acceleration lane's length).
    OnRamp { ramp: RampShape },
    /// A deceleration lane opens on the right; the off-ramp leaves from its end.
    OffRamp { ramp: RampShape },
    /// The off-ramp leaves the rightmost through lane directly (a taper exit).
    TaperExit { ramp: RampShape },
    /// An on-ramp's added lane becomes the off-ramp's lane at the section's end.
    Weave { on: RampShape, off: RampShape },
    /// The rightmost lane ends at the section's end.
    LaneDrop,
    /// The rightmost lane splits in two at the section's start.
    LaneGain,
    /// A deceleration lane opens on the left; the off-ramp leaves from it, to the left.
    LeftExit { ramp: RampShape },
}

impl Element {
    /// Whether it adds, ends or branches off a lane on the right.
    pub fn on_the_right(self) -> bool {
        !matches!(self, Element::Plain | Element::LeftExit { .. })
    }

    /// The name the checks' tables use.
    pub fn name(self) -> &'static str {
        match self {
            Element::Plain => "plain",
            Element::OnRamp { ramp } if ramp.is_loop() => "loop on-ramp",
            Element::OnRamp { .. } => "on-ramp",
            Element::OffRamp { ramp } if ramp.is_loop() => "loop off-ramp",
            Element::OffRamp { .. } => "off-ramp",
            Element::TaperExit { .. } => "taper exit",
            Element::Weave { .. } => "weave",
            Element::LaneDrop => "lane drop",
            Element::LaneGain => "lane gain",
            Element::LeftExit { .. } => "left exit",
        }
    }
}

/// A ramp's path from (or to) the mainline: a direct arc of `radius` over
/// `angle` rad, or a loop (270 degrees), plus a straight lead away from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampShape {
    pub radius: f64,
    pub angle: f64,
    pub lead: f64,
}

impl RampShape {
    pub fn is_loop(self) -> bool {
        self.angle > std::f64::consts::PI
    }

    /// The ramp's speed limit: what its curve allows, at most 25 m/s.
    pub fn speed(self) -> f64 {
        curve_speed(self.radius).min(25.0)
    }

    fn random(rng: &mut ChaCha8Rng) -> RampShape {
        if rng.gen_bool(0.25) {
            RampShape { radius: rng.gen_range(25.0..70.0), angle: 1.5 * std::f64::consts::PI, lead: rng.gen_range(60.0..150.0) }
        } else {
            RampShape { radius: rng.gen_range(150.0..500.0), angle: rng.gen_range(0.25..0.6), lead: rng.gen_range(80.0..250.0) }
        }
    }
}

/// The speed a curve of this radius allows, m/s.
pub fn curve_speed(radius: f64) -> f64 {
    (CURVE_LATERAL_ACCEL * radius).sqrt()
}

/// One section of the mainline.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub element: Element,
    pub length: f64,
    /// Signed curvature, 1/m (positive: to the left); 0 on a straight.
    pub curvature: f64,
    /// Lanes of the section (through lanes plus any added one).
    pub lanes: usize,
    /// Lanes left of the reference line (1 where a left lane is added).
    pub left_shift: usize,
    pub speed: f64,
    /// The rightmost lane's own limit, when lower (a per-lane limit).
    pub right_lane_speed: Option<f64>,
    /// Trucks may not use the leftmost lane.
    pub no_trucks_left: bool,
}

/// The whole layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub seed: u64,
    pub sections: Vec<Section>,
}

/// How many sections a layout has at most (its length stays a few km).
const MAX_SECTIONS: usize = 14;

impl Layout {
    /// The layout of `seed`: a lead-in, 4-12 elements with plain sections
    /// between some of them, a run-out.
    pub fn random(seed: u64) -> Layout {
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, 0x4e7));
        let mut lanes = rng.gen_range(2..=5usize);
        let mut speed = speed_limit(&mut rng);
        let mut sections = vec![plain(&mut rng, lanes, speed, 0.0)];
        let elements = rng.gen_range(4..=12usize).min(MAX_SECTIONS - 2);
        let mut heading = 0.0f64;
        while sections.len() < elements + 1 {
            let element = element(&mut rng, lanes);
            // two elements on the right back to back meet at one node: an
            // on-ramp's last metres lay on the exit lane or the dropped lane
            // before it, and its cars drove through that lane's (a weave is
            // its own element): a plain section between them
            if element.on_the_right() && sections.last().is_some_and(|s| s.element.on_the_right()) {
                sections.push(plain(&mut rng, lanes, speed, 0.0));
                continue;
            }
            let section = match element {
                Element::Plain => {
                    if rng.gen_bool(0.4) {
                        speed = speed_limit(&mut rng);
                    }
                    // curves alternate in direction so that the road never turns back on itself
                    let radius = if rng.gen_bool(0.3) { rng.gen_range(150.0..400.0) } else { rng.gen_range(400.0..2000.0) };
                    let turn = if heading > 0.3 { -1.0 } else if heading < -0.3 { 1.0 } else if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                    let curvature = if rng.gen_bool(0.6) { turn / radius } else { 0.0 };
                    let s = plain(&mut rng, lanes, speed, curvature);
                    heading += s.curvature * s.length;
                    s
                }
                Element::OnRamp { .. } => fixed(element, rng.gen_range(100.0..400.0), lanes + 1, 0, speed),
                Element::OffRamp { .. } => fixed(element, rng.gen_range(100.0..300.0), lanes + 1, 0, speed),
                Element::TaperExit { .. } => fixed(element, rng.gen_range(150.0..400.0), lanes, 0, speed),
                Element::Weave { .. } => fixed(element, rng.gen_range(150.0..800.0), lanes + 1, 0, speed),
                Element::LaneDrop => {
                    lanes -= 1;
                    fixed(element, rng.gen_range(150.0..400.0), lanes + 1, 0, speed)
                }
                Element::LaneGain => {
                    lanes += 1;
                    fixed(element, rng.gen_range(200.0..600.0), lanes, 0, speed)
                }
                Element::LeftExit { .. } => fixed(element, rng.gen_range(100.0..300.0), lanes + 1, 1, speed),
            };
            sections.push(section);
        }
        sections.push(plain(&mut rng, lanes, speed, 0.0));
        for s in &mut sections {
            // a plain section only: a left exit's lane must take every vehicle
            s.no_trucks_left = s.element == Element::Plain && s.lanes >= 3 && rng.gen_bool(0.2);
            if s.lanes >= 3 && rng.gen_bool(0.15) {
                s.right_lane_speed = Some((s.speed - 5.0).max(15.0));
            }
        }
        Layout { seed, sections }
    }

    /// The through lanes after section `i` (those the next section's element starts from).
    pub fn through_lanes(&self, i: usize) -> usize {
        let s = &self.sections[i];
        match s.element {
            Element::OnRamp { .. } | Element::OffRamp { .. } | Element::Weave { .. } | Element::LeftExit { .. } | Element::LaneDrop => s.lanes - 1,
            _ => s.lanes,
        }
    }
}

fn speed_limit(rng: &mut ChaCha8Rng) -> f64 {
    [22.2, 25.0, 27.8, 30.6, 33.3, 36.1][rng.gen_range(0..6)]
}

fn plain(rng: &mut ChaCha8Rng, lanes: usize, speed: f64, curvature: f64) -> Section {
    let length = if rng.gen_bool(0.3) { rng.gen_range(80.0..200.0) } else { rng.gen_range(200.0..1200.0) };
    // a curve's speed limit is what its radius allows
    let speed = if curvature != 0.0 { speed.min((curve_speed(1.0 / curvature.abs()) / 2.5).round() * 2.5) } else { speed };
    Section { element: Element::Plain, length, curvature, lanes, left_shift: 0, speed, right_lane_speed: None, no_trucks_left: false }
}

fn fixed(element: Element, length: f64, lanes: usize, left_shift: usize, speed: f64) -> Section {
    Section { element, length, curvature: 0.0, lanes, left_shift, speed, right_lane_speed: None, no_trucks_left: false }
}

/// The next element, given the through lanes now (2-6 are kept).
fn element(rng: &mut ChaCha8Rng, lanes: usize) -> Element {
    loop {
        let e = match rng.gen_range(0..9) {
            0 | 1 => Element::Plain,
            2 => Element::OnRamp { ramp: RampShape::random(rng) },
            3 => Element::OffRamp { ramp: RampShape::random(rng) },
            4 => Element::TaperExit { ramp: RampShape::random(rng) },
            5 => Element::Weave { on: RampShape::random(rng), off: RampShape::random(rng) },
            6 => Element::LaneDrop,
            7 => Element::LaneGain,
            _ => Element::LeftExit { ramp: RampShape::random(rng) },
        };
        let ok = match e {
            Element::LaneDrop => lanes > 2,
            Element::LaneGain => lanes < 6,
            Element::OnRamp { .. } | Element::OffRamp { .. } | Element::Weave { .. } | Element::LeftExit { .. } => lanes < 6,
            _ => true,
        };
        if ok {
            return e;
        }
    }
}

/// Points along an arc from `start` at `heading` (rad, from +x) with signed
/// `curvature`, every `step` m or closer; and the heading at its end.
pub fn arc(start: Point, heading: f64, curvature: f64, length: f64, step: f64) -> (Vec<Point>, f64) {
    let n = (length / step).ceil().max(1.0) as usize;
    let points = (0..=n)
        .map(|k| {
            let s = length * k as f64 / n as f64;
            if curvature.abs() < 1e-9 {
                (start.0 + s * math::cos(heading), start.1 + s * math::sin(heading))
            } else {
                let (r, a) = (1.0 / curvature, heading + curvature * s);
                (start.0 + r * (math::sin(a) - math::sin(heading)), start.1 - r * (math::cos(a) - math::cos(heading)))
            }
        })
        .collect();
    (points, heading + curvature * length)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_layout_and_seeds_give_every_element() {
        assert_eq!(Layout::random(7), Layout::random(7));
        assert_ne!(Layout::random(7), Layout::random(8));
        let mut seen = std::collections::BTreeSet::new();
        for seed in 0..100 {
            let l = Layout::random(seed);
            assert!(l.sections.len() >= 5 && l.sections.len() <= MAX_SECTIONS, "{seed}: {}", l.sections.len());
            for (i, s) in l.sections.iter().enumerate() {
                assert!((2..=7).contains(&s.lanes) && s.length >= 80.0 && s.speed > 10.0, "{seed}/{i}: {s:?}");
                assert!((2..=6).contains(&l.through_lanes(i)), "{seed}/{i}");
                seen.insert(s.element.name());
                // no two elements on the right meet at one node
                assert!(i == 0 || !(s.element.on_the_right() && l.sections[i - 1].element.on_the_right()), "{seed}/{i}");
            }
        }
        for name in ["plain", "on-ramp", "loop on-ramp", "off-ramp", "loop off-ramp", "taper exit", "weave", "lane drop", "lane gain", "left exit"] {
            assert!(seen.contains(name), "no {name} in 100 seeds: {seen:?}");
        }
    }

    #[test]
    fn an_arc_keeps_its_radius_and_turns_by_its_length() {
        let (points, end) = arc((0.0, 0.0), 0.0, 1.0 / 100.0, std::f64::consts::PI * 50.0, 5.0);
        assert!((end - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        for p in &points {
            assert!((math::hypot(p.0, p.1 - 100.0) - 100.0).abs() < 1e-9, "{p:?}");
        }
        let last = points.last().unwrap();
        assert!((last.0 - 100.0).abs() < 1e-9 && (last.1 - 100.0).abs() < 1e-9, "{last:?}");
        assert!((curve_speed(200.0) - 20.0).abs() < 1e-12);
    }
}
