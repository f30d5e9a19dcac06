//! The road model built from SUMO's lane table agrees with SUMO's own view of
//! where its vehicles are, on straight lanes, the ramp's arc and the bend.
mod common;

use common::{sumo_lock, synthetic_config};
use sumo_gail::env::{EnvConfig, Environment, Selection};

#[test]
fn frenet_projection_matches_sumos_lane_positions() {
    let _g = sumo_lock();
    let mut c = EnvConfig::new(synthetic_config());
    c.selection = Selection::Ids(Vec::new()); // SUMO drives everyone
    c.quiet_sumo = true;
    let (mut env, _) = Environment::open(c).unwrap();
    let mut samples = 0;
    let mut on_bend = 0;
    for _ in 0..600 {
        env.step(&[]).unwrap();
        for (i, v) in env.scene().vehicles().iter().enumerate() {
            let record = env.record(i).expect("SUMO carries every vehicle of a run");
            let (Some(pos), Some(lane)) = (v.position, record.lane) else { continue };
            let lane_ref = env.road().lane(lane);
            // SUMO places a vehicle by its front bumper; compare where the centre is on the same lane.
            if lane_ref.internal || record.lane_pos - 0.5 * record.length < 0.5 {
                continue;
            }
            // SUMO's lane is the one the projection picks...
            assert_eq!(pos.lane, lane, "{} vs {}", env.road().lane(pos.lane).id, lane_ref.id);
            // ...its lateral offset (0 without lane-change manoeuvres in progress) agrees...
            assert!((pos.frenet.offset - record.lateral).abs() < 0.1, "{} offset {} vs {}", lane_ref.id, pos.frenet.offset, record.lateral);
            // ...and so does the position along the lane (SUMO's is the front bumper,
            // measured in the lane's nominal length).
            let scale = lane_ref.centre.length() / lane_ref.nominal_length;
            let sumo_s = (record.lane_pos - 0.5 * record.length) * scale;
            assert!((pos.frenet.s - sumo_s).abs() < 0.1, "{} s {} vs {}", lane_ref.id, pos.frenet.s, sumo_s);
            assert!(pos.frenet.heading.abs() < 0.02, "{} heading {}", lane_ref.id, pos.frenet.heading);
            samples += 1;
            // the bend: 500 m radius at the edge line, the lanes 1.8 to 12.6 m outside it
            if lane_ref.id.starts_with("down") && (100.0..230.0).contains(&pos.frenet.s) {
                on_bend += 1;
                let radius = 500.0 + 1.8 + 3.6 * (3 - lane_ref.index_in_edge) as f64;
                // SUMO rounds shape points to 0.01 m: a few per cent of noise remain
                assert!((pos.frenet.curvature * radius - 1.0).abs() < 0.15, "{} curvature {} at s {}", lane_ref.id, pos.frenet.curvature, pos.frenet.s);
            }
        }
    }
    assert!(samples > 1000, "{samples}");
    assert!(on_bend > 100, "{on_bend}");
}
