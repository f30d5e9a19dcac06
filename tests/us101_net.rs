//! The US-101 network against the CAD geometry it was built from: every CAD
//! centre-line point outside junction areas lies within 0.3 m of the centre
//! line of the SUMO lane that carries it.
mod common;

use common::{repo, sumo_lock};
use sumo_gail::ngsim::cad::read_centerlines;
use sumo_gail::ngsim::us101::ngsim_lane_of;
use sumo_gail::road::Polyline;
use sumo_gail::sumo::{LaunchOptions, Simulation};

#[test]
fn every_cad_centre_line_point_lies_on_its_sumo_lane() {
    let _g = sumo_lock();
    let mut sim = Simulation::open(&LaunchOptions::new(repo().join("sumo_nets/us101/us101.sumocfg")).quiet(true)).unwrap();
    let lanes = sim.lanes().unwrap();
    let families: Vec<(usize, Polyline, String)> = lanes
        .iter()
        .filter(|l| !l.internal)
        // the ramps (7, 8) carry the auxiliary centre line (6) before and after the weave
        .filter_map(|l| Some((ngsim_lane_of(&l.id)?.min(6) as usize, Polyline::new(&l.shape).ok()?, l.id.clone())))
        .collect();
    assert_eq!(families.len(), 5 + 6 + 5 + 2, "lanes: {:?}", lanes.iter().map(|l| &l.id).collect::<Vec<_>>());
    let junction_lanes: Vec<Polyline> = lanes.iter().filter(|l| l.internal).filter_map(|l| Polyline::new(&l.shape).ok()).collect();
    let in_junction_area = |p: [f64; 2]| {
        junction_lanes.iter().any(|j| {
            let f = j.project(p[0], p[1], 0.0);
            f.offset.abs() < 2.0 && f.s > -3.0 && f.s < j.length() + 3.0
        })
    };

    let cad = read_centerlines(&repo().join("sumo_nets/us101/geometry/centerlines101.txt")).unwrap();
    let (mut checked, mut in_junctions, mut worst) = (0usize, 0usize, 0.0f64);
    for line in &cad {
        let k = match line.name.as_str() {
            "auxilliary" => 6,
            name => name.trim_start_matches("centerline").parse().expect("centre line name"),
        };
        for p in line.points() {
            // the lane of this line's family whose extent covers the point
            let carrying = families
                .iter()
                .filter(|(family, _, _)| *family == k)
                .map(|(_, shape, id)| (shape.project(p[0], p[1], 0.0), shape.length(), id))
                .find(|(f, len, _)| f.s >= 0.0 && f.s <= *len);
            match carrying {
                None => {
                    assert!(in_junction_area(p), "{}: CAD point {p:?} is on no lane and in no junction", line.name);
                    in_junctions += 1;
                }
                Some((f, _, id)) => {
                    assert!(f.offset.abs() <= 0.3, "{}: CAD point {p:?} is {:.3} m from {id}", line.name, f.offset.abs());
                    worst = worst.max(f.offset.abs());
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 2500, "{checked}");
    assert!(in_junctions * 50 < checked, "{in_junctions} points fell in junctions");
    eprintln!("{checked} CAD points checked, worst distance {worst:.4} m, {in_junctions} in junction areas");
}
