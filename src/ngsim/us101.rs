//! Facts of the US-101 study area shared by the pipeline and its tests.

/// The three 15-minute periods of 15 June 2005 (07:50, 08:05, 08:20 PDT), as
/// (label, start in ms since 1970 UTC). PDT is UTC-7.
pub const PERIODS: [(&str, i64); 3] =
    [("0750am-0805am", 1_118_847_000_000), ("0805am-0820am", 1_118_847_900_000), ("0820am-0835am", 1_118_848_800_000)];
pub const PERIOD_MS: i64 = 15 * 60 * 1000;

/// The period (0, 1, 2) a Global_Time falls in.
pub fn period_of(global_time_ms: i64) -> Option<usize> {
    PERIODS.iter().position(|&(_, start)| global_time_ms >= start && global_time_ms < start + PERIOD_MS)
}

/// The study area's extent in State Plane feet (from the CAD drawing), with a margin:
/// rows outside it are not US-101.
pub const AREA_FT: ([f64; 2], [f64; 2]) = ([6_450_500.0, 1_871_300.0], [6_453_400.0, 1_873_900.0]);

pub fn in_area(x_ft: f64, y_ft: f64) -> bool {
    x_ft >= AREA_FT.0[0] && x_ft <= AREA_FT.1[0] && y_ft >= AREA_FT.0[1] && y_ft <= AREA_FT.1[1]
}

/// The NGSIM Lane_ID (1..5 mainline from the left, 6 auxiliary, 7 on-ramp,
/// 8 off-ramp) of a lane of `sumo_nets/us101`; None for junction lanes.
pub fn ngsim_lane_of(sumo_lane: &str) -> Option<u8> {
    let (edge, index) = sumo_lane.rsplit_once('_')?;
    let index: u8 = index.parse().ok()?;
    match (edge, index) {
        ("main_in" | "main_out", 0..=4) => Some(5 - index),
        ("weave", 0) => Some(6),
        ("weave", 1..=5) => Some(6 - index),
        ("on_ramp", 0) => Some(7),
        ("off_ramp", 0) => Some(8),
        _ => None,
    }
}

/// The SUMO lane of `sumo_nets/us101` for an NGSIM lane on a given edge.
pub fn sumo_lane_index(edge: &str, ngsim_lane: u8) -> Option<usize> {
    match (edge, ngsim_lane) {
        ("main_in" | "main_out", 1..=5) => Some(5 - ngsim_lane as usize),
        ("weave", 6) => Some(0),
        ("weave", 1..=5) => Some(6 - ngsim_lane as usize),
        ("on_ramp", 7) | ("off_ramp", 8) => Some(0),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_numbering_round_trips() {
        for (edge, lanes) in [("main_in", 5), ("weave", 6), ("main_out", 5), ("on_ramp", 1), ("off_ramp", 1)] {
            for i in 0..lanes {
                let k = ngsim_lane_of(&format!("{edge}_{i}")).unwrap();
                assert_eq!(sumo_lane_index(edge, k), Some(i), "{edge}_{i}");
            }
        }
        assert_eq!(ngsim_lane_of("main_in_4"), Some(1));
        assert_eq!(ngsim_lane_of(":merge_1_0"), None);
    }

    #[test]
    fn periods_are_consecutive_quarter_hours() {
        assert_eq!(period_of(PERIODS[0].1), Some(0));
        assert_eq!(period_of(PERIODS[1].1 - 1), Some(0));
        assert_eq!(period_of(PERIODS[2].1 + PERIOD_MS - 1), Some(2));
        assert_eq!(period_of(PERIODS[2].1 + PERIOD_MS), None);
    }
}
