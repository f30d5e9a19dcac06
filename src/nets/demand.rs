//! A random highway's demand: a flow for every source (the mainline's start,
//! each on-ramp) and every sink it can reach (the mainline's end, each
//! off-ramp downstream), at one of three levels, with a share of trucks, and
//! in the forms real route files take (`vehsPerHour` or `probability`,
//! `departSpeed` max / desired / a number, `departPos` random / free / base).
use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::layout::Layout;
use super::plain::{mainline, Ramp};

/// How much traffic, per mainline lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum DemandLevel {
    /// 500-900 vehicles per hour and lane.
    Free,
    /// 1100-1500.
    Moderate,
    /// 1700-2100: above the capacity of a lane drop or a weave.
    Congested,
}

impl DemandLevel {
    pub const ALL: [DemandLevel; 3] = [DemandLevel::Free, DemandLevel::Moderate, DemandLevel::Congested];

    fn per_lane(self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            DemandLevel::Free => rng.gen_range(500.0..900.0),
            DemandLevel::Moderate => rng.gen_range(1100.0..1500.0),
            DemandLevel::Congested => rng.gen_range(1700.0..2100.0),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            DemandLevel::Free => "free",
            DemandLevel::Moderate => "moderate",
            DemandLevel::Congested => "congested",
        }
    }
}

/// The demand's choices, for the summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DemandSummary {
    pub level: DemandLevel,
    pub vehicles_per_hour: f64,
    pub truck_share: f64,
    pub truck_length: f64,
    pub depart_speed: String,
    pub depart_pos: String,
    pub routes: usize,
}

/// The route file's text and what it chose.
pub fn routes(layout: &Layout, ramps: &[Ramp], level: DemandLevel, seed: u64) -> (String, DemandSummary) {
    let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, 0xde3a));
    let last = layout.sections.len() - 1;
    let truck_share = if rng.gen_bool(0.2) { 0.0 } else { rng.gen_range(0.02..0.2) };
    let truck_length = rng.gen_range(12.0..18.0);
    let first_speed = layout.sections[0].speed;
    let depart_speed = match rng.gen_range(0..3) {
        0 => "max".to_string(),
        1 => "desired".to_string(),
        _ => format!("{:.1}", (0.7 * first_speed).min(20.0)),
    };
    let depart_pos = ["base", "free", "random"][rng.gen_range(0..3)].to_string();
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- made by sumo-gail nets random -->\n<routes>\n");
    let _ = writeln!(text, "    <vType id=\"car\" vClass=\"passenger\" length=\"4.5\" width=\"1.8\" minGap=\"2.5\" accel=\"2.6\" decel=\"4.5\" sigma=\"0.5\" tau=\"1.2\" speedFactor=\"normc(1.0,0.1,0.8,1.2)\"/>");
    let _ = writeln!(text, "    <vType id=\"truck\" vClass=\"truck\" length=\"{truck_length:.1}\" width=\"2.5\" minGap=\"3.0\" accel=\"1.0\" decel=\"4.0\" sigma=\"0.5\" tau=\"1.5\" maxSpeed=\"25.0\"/>");
    // sources: (first section, its edge if a ramp, vehicles per hour); sinks: (last section, its edge if a ramp, share)
    let mut sources = vec![(0usize, None, level.per_lane(&mut rng) * layout.through_lanes(0) as f64)];
    sources.extend(ramps.iter().filter(|r| r.entry).map(|r| (r.section, Some(r.edge.clone()), rng.gen_range(300.0..900.0))));
    let sinks: Vec<(usize, Option<String>, f64)> = ramps.iter().filter(|r| !r.entry).map(|r| (r.section, Some(r.edge.clone()), rng.gen_range(0.08..0.25))).chain(std::iter::once((last, None, 1.0))).collect();
    let (mut total, mut count) = (0.0, 0);
    for (k, (from, source, rate)) in sources.iter().enumerate() {
        let reachable: Vec<&(usize, Option<String>, f64)> = sinks.iter().filter(|(to, _, _)| to >= from).collect();
        // each exit takes its share of what reaches it; the mainline's end the rest
        let exits: f64 = reachable.iter().filter(|s| s.1.is_some()).map(|s| s.2).sum::<f64>().min(0.8);
        for (j, (to, sink, share)) in reachable.iter().enumerate() {
            let share = if sink.is_some() { share / reachable.iter().filter(|s| s.1.is_some()).map(|s| s.2).sum::<f64>().max(1e-9) * exits } else { 1.0 - exits };
            let mut edges: Vec<String> = source.iter().cloned().collect();
            edges.extend((*from..=*to).map(mainline));
            edges.extend(sink.iter().cloned());
            let id = format!("s{k}_{j}");
            let _ = writeln!(text, "    <route id=\"{id}\" edges=\"{}\"/>", edges.join(" "));
            for (vtype, part) in [("car", 1.0 - truck_share), ("truck", truck_share)] {
                let vph = rate * share * part;
                if vph < 1.0 {
                    continue;
                }
                let amount = if vph >= 1800.0 || rng.gen_bool(0.5) { format!("vehsPerHour=\"{vph:.1}\"") } else { format!("probability=\"{:.5}\"", vph / 3600.0) };
                let lane = if source.is_some() { "best" } else { ["best", "random", "free"][rng.gen_range(0..3)] };
                // a number may be more than a ramp allows (SUMO refuses the vehicle)
                let speed = if source.is_some() && depart_speed.parse::<f64>().is_ok() { "max" } else { depart_speed.as_str() };
                let _ = writeln!(text, "    <flow id=\"{id}_{vtype}\" type=\"{vtype}\" route=\"{id}\" begin=\"0\" end=\"3600\" {amount} departLane=\"{lane}\" departSpeed=\"{speed}\" departPos=\"{depart_pos}\"/>");
                total += vph;
            }
            count += 1;
        }
    }
    text.push_str("</routes>\n");
    (text, DemandSummary { level, vehicles_per_hour: total, truck_share, truck_length, depart_speed, depart_pos, routes: count })
}
