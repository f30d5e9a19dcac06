//! `ngsim_to_sumo generate`: NGSIM-format data made by SUMO on the US-101
//! network, for tests and demos (it is not NGSIM). Varied drivers, mainline,
//! on-ramp and off-ramp demand rising into congestion (a speed drop at the
//! downstream end of the study area makes the queue), written in both NGSIM
//! layouts in feet with front-centre positions, NGSIM lane numbers 1-8,
//! Preceding / Following / headways, and measurement noise: white position
//! noise plus rare spikes, like the raw video-tracking data. The ground truth
//! (centre positions in metres) goes to a separate file.
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::ngsim::cad::{from_network, read_centerlines, FOOT};
use sumo_gail::ngsim::records::{Layout, NgsimRow, NgsimWriter};
use sumo_gail::ngsim::us101::{ngsim_lane_of, PERIODS};
use sumo_gail::road::Polyline;

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Folder for the generated files.
    #[arg(long)]
    pub out: PathBuf,
    /// The US-101 network folder (us101.net.xml, geometry/).
    #[arg(long, default_value = "sumo_nets/us101")]
    pub network: PathBuf,
    /// Seconds to simulate from 07:50 (2700 fills the three periods).
    #[arg(long, default_value_t = 2700.0)]
    pub duration: f64,
    /// Seconds SUMO runs before 07:50 so the section is already full.
    #[arg(long, default_value_t = 120.0)]
    pub warmup: f64,
    /// Standard deviation of the position noise, feet.
    #[arg(long, default_value_t = 0.8)]
    pub noise_ft: f64,
    /// Probability per sample of a tracking spike (a jump of 15-25 ft).
    #[arg(long, default_value_t = 0.0005)]
    pub spike_rate: f64,
    /// Demand multiplier (1.0: about 7,500 veh/h on the mainline, 900 on the on-ramp).
    #[arg(long, default_value_t = 1.0)]
    pub demand: f64,
    /// Any whole number from 0 to 18446744073709551615.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

impl GenerateArgs {
    /// Every number finite and in its range (an infinite duration would never end).
    fn validate(&self) -> Result<()> {
        let checks = [
            ("--duration", self.duration, self.duration > 0.0 && self.duration <= 2700.0, "above 0 and at most 2700 (the three periods)"),
            ("--warmup", self.warmup, self.warmup >= 0.0 && self.warmup <= 3600.0, "from 0 to 3600"),
            ("--noise-ft", self.noise_ft, self.noise_ft >= 0.0 && self.noise_ft <= 100.0, "from 0 to 100"),
            ("--spike-rate", self.spike_rate, (0.0..=1.0).contains(&self.spike_rate), "from 0 to 1"),
            ("--demand", self.demand, self.demand > 0.0 && self.demand <= 10.0, "above 0 and at most 10"),
        ];
        for (flag, value, ok, range) in checks {
            if !(value.is_finite() && ok) {
                anyhow::bail!("{flag} {value}: must be {range}");
            }
        }
        Ok(())
    }
}

/// Vehicle types: four kinds of car driver plus trucks and motorcycles, each
/// with its own spread of desired speed, headway, acceleration and gaps.
const VTYPES: &str = r#"    <vTypeDistribution id="drivers">
        <vType id="calm" vClass="passenger" length="4.6" width="1.8" minGap="3.0" accel="1.8" decel="3.5" sigma="0.3" tau="1.6" speedFactor="normc(0.92,0.08,0.7,1.2)" lcCooperative="1.0" lcSpeedGain="0.5" probability="0.3"/>
        <vType id="normal" vClass="passenger" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.7,1.3)" probability="0.4"/>
        <vType id="brisk" vClass="passenger" length="4.5" width="1.8" minGap="1.8" accel="3.2" decel="5.0" sigma="0.6" tau="0.9" speedFactor="normc(1.08,0.1,0.8,1.4)" lcSpeedGain="2.0" lcAssertive="1.5" probability="0.2"/>
        <vType id="suv" vClass="passenger" length="5.3" width="2.0" minGap="2.5" accel="2.2" decel="4.5" sigma="0.5" tau="1.3" speedFactor="normc(1.0,0.08,0.7,1.3)" probability="0.04"/>
        <vType id="truck" vClass="truck" length="12.0" width="2.5" minGap="3.0" accel="1.1" decel="4.0" sigma="0.4" tau="1.8" maxSpeed="27" speedFactor="normc(0.9,0.05,0.7,1.0)" probability="0.05"/>
        <vType id="motorcycle" vClass="motorcycle" length="2.2" width="0.9" minGap="1.5" accel="4.0" decel="6.0" sigma="0.5" tau="0.8" speedFactor="normc(1.1,0.1,0.8,1.4)" probability="0.01"/>
    </vTypeDistribution>
"#;

fn write_scenario(dir: &Path, args: &GenerateArgs) -> Result<PathBuf> {
    let net = args.network.join("us101.net.xml").canonicalize().with_context(|| format!("{}/us101.net.xml", args.network.display()))?;
    let end = args.warmup + args.duration;
    let mut routes = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<routes>\n");
    routes.push_str(VTYPES);
    routes.push_str(
        r#"    <route id="main_through" edges="main_in weave main_out"/>
    <route id="main_exit" edges="main_in weave off_ramp"/>
    <route id="ramp_through" edges="on_ramp weave main_out"/>
    <route id="ramp_exit" edges="on_ramp weave off_ramp"/>
"#,
    );
    // Demand rises over the three periods, as the real morning peak does.
    let d = args.demand;
    for (k, (begin, stop, scale)) in [(0.0, args.warmup + 900.0, 0.85), (args.warmup + 900.0, args.warmup + 1800.0, 1.0), (args.warmup + 1800.0, end, 1.1)]
        .into_iter()
        .enumerate()
    {
        if begin >= end {
            break;
        }
        let stop = stop.min(end);
        for (route, vph) in [("main_through", 6800.0), ("main_exit", 700.0), ("ramp_through", 650.0), ("ramp_exit", 250.0)] {
            let _ = writeln!(
                routes,
                r#"    <flow id="{route}_{k}" type="drivers" route="{route}" begin="{begin:.1}" end="{stop:.1}" vehsPerHour="{:.0}" departLane="best" departSpeed="max"/>"#,
                vph * d * scale
            );
        }
    }
    routes.push_str("</routes>\n");
    std::fs::write(dir.join("generate.rou.xml"), routes)?;
    // The bottleneck: the last 100 m of main_out slow down once the warm-up is over.
    let additional = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <variableSpeedSign id="bottleneck" lanes="main_out_0 main_out_1 main_out_2 main_out_3 main_out_4">
        <step time="0" speed="29.06"/>
        <step time="{:.1}" speed="6.0"/>
    </variableSpeedSign>
</additional>
"#,
        args.warmup * 0.5
    );
    std::fs::write(dir.join("generate.add.xml"), additional)?;
    let cfg = dir.join("generate.sumocfg");
    std::fs::write(
        &cfg,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<configuration>
    <input>
        <net-file value="{}"/>
        <route-files value="generate.rou.xml"/>
        <additional-files value="generate.add.xml"/>
    </input>
    <time>
        <begin value="0"/>
        <end value="{end:.1}"/>
        <step-length value="0.1"/>
    </time>
    <processing>
        <time-to-teleport value="-1"/>
        <max-depart-delay value="30"/>
    </processing>
</configuration>
"#,
            net.display()
        ),
    )?;
    Ok(cfg)
}

/// A vehicle's rows, buffered until it leaves (Total_Frames is known then).
struct Pending {
    rows: Vec<NgsimRow>,
}

pub fn generate(args: GenerateArgs) -> Result<()> {
    args.validate()?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let cfg = write_scenario(&args.out, &args)?;
    let cad = read_centerlines(&args.network.join("geometry/centerlines101.txt"))?;
    let line = |name: &str| -> Result<Polyline> {
        let l = cad.iter().find(|l| l.name == name).with_context(|| format!("no {name} in the geometry"))?;
        Ok(Polyline::new(&l.points())?)
    };
    // Local_X is measured from the left edge of lane 1, Local_Y along the road.
    let (lane1, lane3) = (line("centerline1")?, line("centerline3")?);

    let mut config = EnvConfig::new(&cfg);
    config.seed = args.seed;
    config.selection = Selection::Ids(Vec::new());
    config.warmup = args.warmup;
    config.quiet_sumo = true;
    let (mut env, _) = Environment::open(config).context("starting SUMO on the US-101 network")?;

    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let noise = Normal::new(0.0, args.noise_ft.max(1e-9))?;
    let mut numbers: HashMap<i32, u32> = HashMap::new();
    let mut pending: BTreeMap<u32, Pending> = BTreeMap::new();
    let mut finished: Vec<Vec<NgsimRow>> = Vec::new();
    let mut truth = sumo_gail::output::AtomicFile::create(&args.out.join("truth.csv"))?;
    writeln!(truth, "vehicle,global_time,x,y,heading,speed,lane")?;
    let mut last_lane: HashMap<u32, u8> = HashMap::new();
    let steps = (args.duration / 0.1).round() as usize;
    let start_ms = PERIODS[0].1;
    let mut max_present = 0usize;
    for step in 0..steps {
        if step > 0 {
            env.step(&[])?;
        }
        let frame = step as u32 + 1;
        let global_time = start_ms + step as i64 * 100;
        let scene = env.scene().clone();
        max_present = max_present.max(scene.len());
        // leaders and followers
        let mut leader_of = vec![None; scene.len()];
        let mut follower_of = vec![None; scene.len()];
        for i in 0..scene.len() {
            if let Some(l) = scene.leader(env.road(), i, 150.0) {
                leader_of[i] = Some(l);
                if follower_of[l.index].map_or(true, |(_, d)| l.distance < d) {
                    follower_of[l.index] = Some((i, l.distance));
                }
            }
        }
        let mut present = Vec::with_capacity(scene.len());
        for v in scene.vehicles() {
            let next = numbers.len() as u32 + 1;
            let id = *numbers.entry(v.state.key.0).or_insert(next);
            present.push(id);
        }
        for (i, v) in scene.vehicles().iter().enumerate() {
            let s = &v.state;
            let id = present[i];
            let record = *env.record(i);
            // On a junction lane: the lane it leads into.
            let road = env.road();
            let lane = record
                .lane
                .and_then(|l| ngsim_lane_of(&road.lane(l).id).or_else(|| road.lane(l).successors.iter().find_map(|&n| ngsim_lane_of(&road.lane(n).id))))
                .unwrap_or_else(|| *last_lane.get(&id).unwrap_or(&0));
            if lane > 0 {
                last_lane.insert(id, lane);
            }
            let (fx, fy) = (s.x + 0.5 * s.length * s.heading.cos(), s.y + 0.5 * s.length * s.heading.sin());
            let (gx, gy) = from_network(fx, fy);
            let spike = if rng.gen_bool(args.spike_rate.clamp(0.0, 1.0)) {
                let a: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
                let r: f64 = rng.gen_range(15.0..25.0);
                (r * a.cos(), r * a.sin())
            } else {
                (0.0, 0.0)
            };
            let (nx, ny) = (noise.sample(&mut rng) + spike.0, noise.sample(&mut rng) + spike.1);
            let f1 = lane1.project(fx, fy, s.heading);
            let f3 = lane3.project(fx, fy, s.heading);
            let class = match env.vehicle_type(record.vtype)? {
                "truck" => 3,
                "motorcycle" => 1,
                _ => 2,
            };
            let (preceding, space_headway) =
                leader_of[i].map_or((0, 0.0), |l| (present[l.index], (l.distance + 0.5 * (scene.vehicles()[l.index].state.length - s.length)) / FOOT));
            let following = follower_of[i].map_or(0, |(f, _)| present[f]);
            let time_headway = if preceding == 0 { 0.0 } else if s.speed < 0.01 { 9999.99 } else { space_headway * FOOT / s.speed };
            pending.entry(id).or_insert_with(|| Pending { rows: Vec::new() }).rows.push(NgsimRow {
                vehicle_id: id,
                frame,
                total_frames: 0,
                global_time,
                local_x: Some((0.5 * env.road().lane(record.lane.unwrap_or(0)).width - f1.offset) / FOOT + 0.5 * nx),
                local_y: Some(f3.s / FOOT + 0.5 * ny),
                global_x: Some(gx + nx),
                global_y: Some(gy + ny),
                length: s.length / FOOT,
                width: s.width / FOOT,
                class,
                velocity: Some(s.speed / FOOT),
                acceleration: Some(s.accel / FOOT),
                lane: (lane > 0).then_some(lane),
                preceding,
                following,
                space_headway: Some(space_headway),
                time_headway: Some(time_headway),
                location: Some("us-101".into()),
            });
            writeln!(truth, "{id},{global_time},{:.4},{:.4},{:.5},{:.4},{}", s.x, s.y, s.heading, s.speed, env.road().lane(record.lane.unwrap_or(0)).id)?;
        }
        // vehicles that left
        let here: std::collections::HashSet<u32> = present.iter().copied().collect();
        let gone: Vec<u32> = pending.keys().copied().filter(|id| !here.contains(id)).collect();
        for id in gone {
            finished.push(pending.remove(&id).expect("pending vehicle").rows);
        }
    }
    finished.extend(pending.into_values().map(|p| p.rows));
    truth.commit()?;
    drop(env);

    // Both layouts: one raw file per period that has data (its vehicles by
    // entry time), one CSV export of everything.
    finished.sort_by_key(|rows| rows[0].vehicle_id);
    let period_of = |rows: &[NgsimRow]| sumo_gail::ngsim::us101::period_of(rows[0].global_time).unwrap_or(0);
    let mut raw: Vec<Option<NgsimWriter>> = (0..PERIODS.len()).map(|_| None).collect();
    for p in finished.iter().map(|rows| period_of(rows)) {
        if raw[p].is_none() {
            raw[p] = Some(NgsimWriter::create(&args.out.join(format!("trajectories-{}.txt", PERIODS[p].0)), Layout::Raw)?);
        }
    }
    let mut csv = NgsimWriter::create(&args.out.join("US101_generated.csv"), Layout::Csv)?;
    let mut rows_written = 0usize;
    for mut rows in finished {
        let total = rows.len() as u32;
        let writer = raw[period_of(&rows)].as_mut().expect("a writer for every period with data");
        for r in &mut rows {
            r.total_frames = total;
            writer.write(r)?;
            csv.write(r)?;
            rows_written += 1;
        }
    }
    let mut periods = Vec::new();
    for (p, w) in raw.into_iter().enumerate() {
        if let Some(w) = w {
            w.finish()?;
            periods.push(format!("trajectories-{}.txt", PERIODS[p].0));
        }
    }
    csv.finish()?;
    println!(
        "generated {:.0} s of NGSIM-format data (not real NGSIM): {} vehicles, {} rows per layout, up to {} vehicles at once -> {} ({} and US101_generated.csv)",
        args.duration,
        numbers.len(),
        rows_written,
        max_present,
        args.out.display(),
        periods.join(", ")
    );
    Ok(())
}
