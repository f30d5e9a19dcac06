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
use sumo_gail::angle::wrap_angle;
use sumo_gail::env::{EnvConfig, Environment, Selection};
use sumo_gail::math;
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
    /// Standard deviation of a slowly wandering sideways tracking error, feet (0: none).
    /// Published analyses of NGSIM find errors correlated over time, not only white
    /// noise; this is an experiment's knob, off by default.
    #[arg(long, default_value_t = 0.0)]
    pub jitter_ft: f64,
    /// Correlation time of that sideways error, s (a first-order autoregressive process).
    #[arg(long, default_value_t = 1.0)]
    pub jitter_seconds: f64,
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
            ("--jitter-ft", self.jitter_ft, (0.0..=100.0).contains(&self.jitter_ft), "from 0 to 100"),
            ("--jitter-seconds", self.jitter_seconds, self.jitter_seconds > 0.0 && self.jitter_seconds <= 600.0, "above 0 and at most 600"),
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
/// Krauss's dawdling (`sigma`) is drawn once a second (`sigmaStep`), as in the
/// model's original 1 s step: drawn every 0.1 s it is white noise in the
/// acceleration, a 10 Hz jitter no driver has and no position data resolves.
const VTYPES: &str = r#"    <vTypeDistribution id="drivers">
        <vType id="calm" vClass="passenger" length="4.6" width="1.8" minGap="3.0" accel="1.8" decel="3.5" sigma="0.3" actionStepLength="0.5" tau="1.6" speedFactor="normc(0.92,0.08,0.7,1.2)" lcCooperative="1.0" lcSpeedGain="0.5" probability="0.3"/>
        <vType id="normal" vClass="passenger" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" actionStepLength="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.7,1.3)" probability="0.4"/>
        <vType id="brisk" vClass="passenger" length="4.5" width="1.8" minGap="1.8" accel="3.2" decel="5.0" sigma="0.6" actionStepLength="0.5" tau="0.9" speedFactor="normc(1.08,0.1,0.8,1.4)" lcSpeedGain="2.0" lcAssertive="1.5" probability="0.2"/>
        <vType id="suv" vClass="passenger" length="5.3" width="2.0" minGap="2.5" accel="2.2" decel="4.5" sigma="0.5" actionStepLength="0.5" tau="1.3" speedFactor="normc(1.0,0.08,0.7,1.3)" probability="0.04"/>
        <vType id="truck" vClass="truck" length="12.0" width="2.5" minGap="3.0" accel="1.1" decel="4.0" sigma="0.4" actionStepLength="0.5" tau="1.8" maxSpeed="27" speedFactor="normc(0.9,0.05,0.7,1.0)" probability="0.05"/>
        <vType id="motorcycle" vClass="motorcycle" length="2.2" width="0.9" minGap="1.5" accel="4.0" decel="6.0" sigma="0.5" actionStepLength="0.5" tau="0.8" speedFactor="normc(1.1,0.1,0.8,1.4)" probability="0.01"/>
    </vTypeDistribution>
"#;

/// How long SUMO's drivers take to change lanes, s. Without it SUMO moves a car
/// to the next lane in one step: a 3.5 m sideways jump no car makes (and the
/// ground truth would hold it with an unchanged heading). Real lane changes
/// take 5 to 6 s on average (Toledo and Zohar 2007, "Modeling duration of
/// lane changes", from video trajectories of naturalistic driving).
const LANE_CHANGE_SECONDS: f64 = 5.0;

fn write_scenario(dir: &Path, args: &GenerateArgs) -> Result<PathBuf> {
    let net = args.network.join("us101.net.xml").canonicalize().with_context(|| format!("{}/us101.net.xml", args.network.display()))?;
    // SUMO runs on past the recorded window so that tracks cut by its end are smoothed as they go on
    let end = args.warmup + args.duration + MARGIN_STEPS as f64 * 0.1;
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
        <lanechange.duration value="{LANE_CHANGE_SECONDS}"/>
        <step-method.ballistic value="true"/>
    </processing>
</configuration>
"#,
            net.display()
        ),
    )?;
    Ok(cfg)
}

/// One vehicle at one frame, as SUMO has it (positions are its centre, m).
#[derive(Debug, Clone)]
struct TrueSample {
    frame: u32,
    global_time: i64,
    x: f64,
    y: f64,
    heading: f64,
    speed: f64,
    length: f64,
    width: f64,
    class: u8,
    /// NGSIM lane number (0: none known) and the SUMO lane id and width.
    ngsim_lane: u8,
    lane_id: String,
    lane_width: f64,
    preceding: u32,
    following: u32,
    /// Front to front, feet, as NGSIM gives it.
    space_headway_ft: f64,
}

/// The measurement model: white noise and rare spikes on every position.
struct Measurement<'a> {
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    spike_rate: f64,
    /// The wandering sideways error: its standard deviation (ft) and its
    /// correlation from one sample to the next.
    jitter_ft: f64,
    jitter_rho: f64,
    lane1: &'a Polyline,
    lane3: &'a Polyline,
}

/// Rounds SUMO's lateral motion into a car's. SUMO moves a changing car
/// sideways at a constant rate that starts and stops within one step, so
/// the direction it moves in jumps (by 0.04-0.09 rad at 14 m/s, measured),
/// and its reported angle is a drawn one, not the direction of motion. The
/// track is smoothed with a Gaussian of `CAR_LIKE_SIGMA` (beyond its ends
/// the track is continued by point reflection, which keeps a straight drive
/// straight) and heading and speed are taken from it, so
/// that the truth is a path a car can drive: its heading is where it goes.
/// It stays within about 0.1 m of SUMO's positions.
fn car_like(samples: &mut [TrueSample]) {
    let n = samples.len();
    let reach = (3.0 * CAR_LIKE_SIGMA / 0.1).round() as usize;
    let weights: Vec<f64> = (0..=reach).map(|k| math::exp(-0.5 * (k as f64 * 0.1 / CAR_LIKE_SIGMA).powi(2))).collect();
    let smooth = |value: &dyn Fn(&TrueSample) -> f64| -> Vec<f64> {
        let raw: Vec<f64> = samples.iter().map(value).collect();
        // the value at index k of the track continued past its ends
        let at = |k: isize| -> f64 {
            let last = n as isize - 1;
            let reflect = |k: isize| k.clamp(0, last) as usize;
            if k < 0 {
                2.0 * raw[0] - raw[reflect(-k)]
            } else if k > last {
                2.0 * raw[n - 1] - raw[reflect(2 * last - k)]
            } else {
                raw[k as usize]
            }
        };
        (0..n as isize)
            .map(|i| {
                let (mut num, mut den) = (0.0, 0.0);
                for k in i - reach as isize..=i + reach as isize {
                    let w = weights[k.abs_diff(i)];
                    num += w * at(k);
                    den += w;
                }
                num / den
            })
            .collect()
    };
    let (xs, ys) = (smooth(&|s| s.x), smooth(&|s| s.y));
    let mut heading = samples.first().map_or(0.0, |s| s.heading);
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let (dx, dy) = (xs[b] - xs[a], ys[b] - ys[a]);
        let dist = math::hypot(dx, dy);
        // standing (under 1 cm per step): the heading is held; moving, it turns
        // towards the direction of motion no faster than the tightest curve a
        // car can steer allows over the distance it went. Where SUMO's lane
        // shapes do not meet (the diverge junction starts its lanes a metre off
        // the weaving section's ends) a creeping car is moved sideways faster
        // than forward: its direction of motion swings by up to 90 degrees, and a
        // truck's box with it across its neighbour's lane (measured: half of the
        // generated store's box overlaps, none of them in SUMO's truth). It starts
        // from SUMO's angle: the lane's direction where a car enters.
        if dist > 0.01 * (b - a) as f64 {
            let turn = wrap_angle(math::atan2(dy, dx) - heading);
            let most = MAX_CURVATURE * dist / (b - a) as f64;
            heading = wrap_angle(heading + turn.clamp(-most, most));
        }
        let s = &mut samples[i];
        s.speed = if b > a { dist / ((b - a) as f64 * 0.1) } else { s.speed };
        (s.x, s.y, s.heading) = (xs[i], ys[i], heading);
    }
}

/// The tightest curve a car's heading follows in the truth, 1/m (a turning
/// radius of 5 m, a small car's).
const MAX_CURVATURE: f64 = 0.2;

/// Width of the Gaussian that makes SUMO's tracks car-like, s.
const CAR_LIKE_SIGMA: f64 = 0.5;
/// Steps observed before and after the recorded window (3 sigmas), so that a
/// track the window cuts is made car-like from what SUMO did beyond the cut,
/// not from a guess.
const MARGIN_STEPS: usize = 15;

impl Measurement<'_> {
    /// The NGSIM rows of one vehicle's (car-like) track: front-centre
    /// positions in feet, with noise.
    fn rows(&mut self, id: u32, samples: &[TrueSample]) -> Vec<NgsimRow> {
        let mut jitter = 0.0;
        samples
            .iter()
            .enumerate()
            .map(|(i, s)| {
                // drawn only when asked for, so that the default data stay as they were
                if self.jitter_ft > 0.0 {
                    let fresh = self.jitter_ft * self.noise.sample(&mut self.rng) / self.noise.std_dev().max(1e-12);
                    jitter = if i == 0 { fresh } else { self.jitter_rho * jitter + (1.0 - self.jitter_rho * self.jitter_rho).sqrt() * fresh };
                }
                let (fx, fy) = (s.x + 0.5 * s.length * math::cos(s.heading), s.y + 0.5 * s.length * math::sin(s.heading));
                let (gx, gy) = from_network(fx, fy);
                let spike = if self.rng.gen_bool(self.spike_rate.clamp(0.0, 1.0)) {
                    let a: f64 = self.rng.gen_range(0.0..std::f64::consts::TAU);
                    let r: f64 = self.rng.gen_range(15.0..25.0);
                    (r * math::cos(a), r * math::sin(a))
                } else {
                    (0.0, 0.0)
                };
                // sideways of the heading (the CAD frame has the network's axes, in feet)
                let (side_x, side_y) = (-jitter * math::sin(s.heading), jitter * math::cos(s.heading));
                let (nx, ny) = (self.noise.sample(&mut self.rng) + spike.0 + side_x, self.noise.sample(&mut self.rng) + spike.1 + side_y);
                let (f1, f3) = (self.lane1.project(fx, fy, s.heading), self.lane3.project(fx, fy, s.heading));
                let accel = samples.get(i + 1).map_or(0.0, |next| (next.speed - s.speed) / 0.1);
                let time_headway = if s.preceding == 0 { 0.0 } else if s.speed < 0.01 { 9999.99 } else { s.space_headway_ft * FOOT / s.speed };
                NgsimRow {
                    vehicle_id: id,
                    frame: s.frame,
                    total_frames: samples.len() as u32,
                    global_time: s.global_time,
                    local_x: Some((0.5 * s.lane_width - f1.offset) / FOOT + 0.5 * nx),
                    local_y: Some(f3.s / FOOT + 0.5 * ny),
                    global_x: Some(gx + nx),
                    global_y: Some(gy + ny),
                    length: s.length / FOOT,
                    width: s.width / FOOT,
                    class: s.class,
                    velocity: Some(s.speed / FOOT),
                    acceleration: Some(accel / FOOT),
                    lane: (s.ngsim_lane > 0).then_some(s.ngsim_lane),
                    preceding: s.preceding,
                    following: s.following,
                    space_headway: Some(s.space_headway_ft),
                    time_headway: Some(time_headway),
                    location: Some("us-101".into()),
                }
            })
            .collect()
    }
}

/// Makes a vehicle's track car-like, keeps what lies in the recorded window
/// (`window`: first and last Global_Time), writes its truth lines, and
/// returns its rows (none when it was only seen in the margins).
fn finish_vehicle(id: u32, mut samples: Vec<TrueSample>, window: (i64, i64), measure: &mut Measurement, truth: &mut impl std::io::Write) -> Result<Vec<NgsimRow>> {
    car_like(&mut samples);
    samples.retain(|s| (window.0..=window.1).contains(&s.global_time));
    for s in &mut samples {
        s.frame = ((s.global_time - window.0) / 100) as u32 + 1;
    }
    for s in &samples {
        writeln!(truth, "{id},{},{:.4},{:.4},{:.5},{:.4},{}", s.global_time, s.x, s.y, s.heading, s.speed, s.lane_id)?;
    }
    Ok(measure.rows(id, &samples))
}

/// Every vehicle in the scene now, as SUMO has it, with NGSIM's numbering
/// (`numbers`) and lane (`last_lane` fills junction lanes).
fn observe(env: &mut Environment, global_time: i64, numbers: &mut HashMap<i32, u32>, last_lane: &mut HashMap<u32, u8>) -> Result<Vec<(u32, TrueSample)>> {
    let mut classes = Vec::with_capacity(env.scene().len());
    for i in 0..env.scene().len() {
        // SUMO drives every car of the generator: each has a record
        let vtype = env.record(i).expect("SUMO carries every vehicle").vtype;
        classes.push(match env.vehicle_type(vtype)? {
            "truck" => 3,
            "motorcycle" => 1,
            _ => 2,
        });
    }
    let (scene, road) = (env.scene(), env.road());
    // leaders and followers
    let mut leader_of = vec![None; scene.len()];
    let mut follower_of = vec![None; scene.len()];
    for i in 0..scene.len() {
        if let Some(l) = scene.leader(road, i, 150.0) {
            leader_of[i] = Some(l);
            if follower_of[l.index].map_or(true, |(_, d)| l.distance < d) {
                follower_of[l.index] = Some((i, l.distance));
            }
        }
    }
    let present: Vec<u32> = scene
        .vehicles()
        .iter()
        .map(|v| {
            let next = numbers.len() as u32 + 1;
            *numbers.entry(v.state.key.0).or_insert(next)
        })
        .collect();
    let mut out = Vec::with_capacity(scene.len());
    for (i, v) in scene.vehicles().iter().enumerate() {
        let s = &v.state;
        let id = present[i];
        let record = *env.record(i).expect("SUMO carries every vehicle");
        // On a junction lane: the lane it leads into.
        let lane = record
            .lane
            .and_then(|l| ngsim_lane_of(&road.lane(l).id).or_else(|| road.lane(l).successors.iter().find_map(|&n| ngsim_lane_of(&road.lane(n).id))))
            .unwrap_or_else(|| *last_lane.get(&id).unwrap_or(&0));
        if lane > 0 {
            last_lane.insert(id, lane);
        }
        let class = classes[i];
        let (preceding, space_headway_ft) =
            leader_of[i].map_or((0, 0.0), |l| (present[l.index], (l.distance + 0.5 * (scene.vehicles()[l.index].state.length - s.length)) / FOOT));
        let road_lane = road.lane(record.lane.unwrap_or(0));
        out.push((
            id,
            TrueSample {
                frame: 0,
                global_time,
                x: s.x,
                y: s.y,
                heading: s.heading,
                speed: s.speed,
                length: s.length,
                width: s.width,
                class,
                ngsim_lane: lane,
                lane_id: road_lane.id.clone(),
                lane_width: road_lane.width,
                preceding,
                following: follower_of[i].map_or(0, |(f, _)| present[f]),
                space_headway_ft,
            },
        ));
    }
    Ok(out)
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
    // the margin before the window comes out of the warm-up
    let lead = MARGIN_STEPS.min((args.warmup / 0.1).round() as usize);
    config.warmup = args.warmup - lead as f64 * 0.1;
    config.quiet_sumo = true;
    let (mut env, _) = Environment::open(config).context("starting SUMO on the US-101 network")?;

    let mut measure = Measurement {
        rng: ChaCha8Rng::seed_from_u64(args.seed),
        noise: Normal::new(0.0, args.noise_ft.max(1e-9))?,
        spike_rate: args.spike_rate,
        jitter_ft: args.jitter_ft,
        jitter_rho: math::exp(-0.1 / args.jitter_seconds),
        lane1: &lane1,
        lane3: &lane3,
    };
    let mut numbers: HashMap<i32, u32> = HashMap::new();
    let mut pending: BTreeMap<u32, Vec<TrueSample>> = BTreeMap::new();
    let mut finished: Vec<Vec<NgsimRow>> = Vec::new();
    let mut truth = sumo_gail::output::AtomicFile::create(&args.out.join("truth.csv"))?;
    writeln!(truth, "vehicle,global_time,x,y,heading,speed,lane")?;
    let mut last_lane: HashMap<u32, u8> = HashMap::new();
    let steps = (args.duration / 0.1).round() as usize;
    let start_ms = PERIODS[0].1;
    let window = (start_ms, start_ms + (steps as i64 - 1) * 100);
    let mut max_present = 0usize;
    for step in 0..lead + steps + MARGIN_STEPS {
        if step > 0 {
            env.step(&[])?;
        }
        let global_time = start_ms + (step as i64 - lead as i64) * 100;
        let seen = observe(&mut env, global_time, &mut numbers, &mut last_lane)?;
        if (window.0..=window.1).contains(&global_time) {
            max_present = max_present.max(seen.len());
        }
        let here: std::collections::HashSet<u32> = seen.iter().map(|(id, _)| *id).collect();
        for (id, sample) in seen {
            pending.entry(id).or_default().push(sample);
        }
        // vehicles that left
        let gone: Vec<u32> = pending.keys().copied().filter(|id| !here.contains(id)).collect();
        for id in gone {
            let samples = pending.remove(&id).expect("pending vehicle");
            finished.push(finish_vehicle(id, samples, window, &mut measure, &mut truth)?);
        }
    }
    for (id, samples) in std::mem::take(&mut pending) {
        finished.push(finish_vehicle(id, samples, window, &mut measure, &mut truth)?);
    }
    finished.retain(|rows| !rows.is_empty());
    let finished_vehicles = finished.len();
    truth.commit()?;
    drop(env);

    let (rows_written, periods) = write_layouts(&args.out, finished)?;
    say!(
        "generated {:.0} s of NGSIM-format data (not real NGSIM): {} vehicles, {} rows per layout, up to {} vehicles at once -> {} ({} and US101_generated.csv)",
        args.duration,
        finished_vehicles,
        rows_written,
        max_present,
        args.out.display(),
        periods.join(", ")
    );
    Ok(())
}

/// Writes both layouts into `out`: one raw file per period that has data
/// (its vehicles by entry time), one CSV export of everything. Returns the
/// rows written per layout and the raw files' names.
fn write_layouts(out: &Path, mut finished: Vec<Vec<NgsimRow>>) -> Result<(usize, Vec<String>)> {
    finished.sort_by_key(|rows| rows[0].vehicle_id);
    let period_of = |rows: &[NgsimRow]| sumo_gail::ngsim::us101::period_of(rows[0].global_time).unwrap_or(0);
    let mut raw: Vec<Option<NgsimWriter>> = (0..PERIODS.len()).map(|_| None).collect();
    for p in finished.iter().map(|rows| period_of(rows)) {
        if raw[p].is_none() {
            raw[p] = Some(NgsimWriter::create(&out.join(format!("trajectories-{}.txt", PERIODS[p].0)), Layout::Raw)?);
        }
    }
    let mut csv = NgsimWriter::create(&out.join("US101_generated.csv"), Layout::Csv)?;
    let mut rows_written = 0usize;
    for rows in finished {
        let writer = raw[period_of(&rows)].as_mut().expect("a writer for every period with data");
        for r in &rows {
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
    Ok((rows_written, periods))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: usize, x: f64, y: f64) -> TrueSample {
        TrueSample {
            frame: 0,
            global_time: t as i64 * 100,
            x,
            y,
            heading: 0.0,
            speed: 0.0,
            length: 4.5,
            width: 1.8,
            class: 2,
            ngsim_lane: 1,
            lane_id: "l_0".into(),
            lane_width: 3.6,
            preceding: 0,
            following: 0,
            space_headway_ft: 0.0,
        }
    }

    #[test]
    fn a_straight_drive_stays_as_it_is() {
        let mut track: Vec<TrueSample> = (0..40).map(|t| sample(t, 1.5 * t as f64, 0.5 * t as f64)).collect();
        // SUMO's angle: the lane's direction
        track.iter_mut().for_each(|s| s.heading = math::atan2(0.5f64, 1.5));
        let before = track.clone();
        car_like(&mut track);
        for (a, b) in track.iter().zip(&before) {
            assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9, "{} {}", a.x, b.x);
            assert!((a.heading - math::atan2(0.5f64, 1.5)).abs() < 1e-9);
            assert!((a.speed - math::hypot(1.5f64, 0.5) / 0.1).abs() < 1e-9);
        }
    }

    #[test]
    fn sumos_sideways_step_becomes_a_turn_a_car_can_drive() {
        // 10 m/s along x; from t = 2 s to 7 s SUMO moves the car 3.6 m sideways at a
        // constant rate, which starts and stops within one step
        let y = |t: f64| (3.6 * (t - 2.0) / 5.0).clamp(0.0, 3.6);
        let mut track: Vec<TrueSample> = (0..100).map(|k| sample(k, k as f64, y(k as f64 * 0.1))).collect();
        let raw_turn = math::atan(3.6f64 / 5.0 / 10.0) / 0.1;
        car_like(&mut track);
        let turn: Vec<f64> = track.windows(2).map(|w| (w[1].heading - w[0].heading) / 0.1).collect();
        let worst = turn.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        // SUMO's step turns 0.072 rad in one sample (0.72 rad/s); rounded over 0.5 s it is
        // within the action box's 0.15 rad/s, and the path stays within 0.2 m of SUMO's
        assert!(raw_turn > 0.7 && worst < 0.15, "{raw_turn} {worst}");
        for (k, s) in track.iter().enumerate() {
            assert!((s.y - y(k as f64 * 0.1)).abs() < 0.2, "{k}: {} {}", s.y, y(k as f64 * 0.1));
        }
    }

    #[test]
    fn a_creeping_car_moved_sideways_turns_no_tighter_than_a_car_can() {
        // standing 2 s along x, then SUMO moves it 1 m sideways while it creeps 0.5 m
        // forward (a junction whose lanes do not meet): its direction of motion
        // swings to 63 degrees, its heading by at most 0.2 rad per metre travelled
        let mut track: Vec<TrueSample> = (0..60).map(|k| sample(k, 0.0, 0.0)).collect();
        for (k, s) in track.iter_mut().enumerate().skip(20) {
            let f = ((k - 20) as f64 / 20.0).min(1.0);
            (s.x, s.y) = (0.5 * f, 1.0 * f);
        }
        for s in &mut track[..20] {
            s.heading = 0.0;
        }
        car_like(&mut track);
        let path: f64 = track.windows(2).map(|w| math::hypot(w[1].x - w[0].x, w[1].y - w[0].y)).sum();
        let most = track.iter().fold(0.0f64, |m, s| m.max(s.heading.abs()));
        assert!(most > 0.05 && most <= MAX_CURVATURE * path + 1e-9, "heading up to {most} over {path} m");
        // moving on, it turns as the road does again
        let mut turning: Vec<TrueSample> = (0..80).map(|k| sample(k, k as f64 * 1.5, 0.0)).collect();
        for (k, s) in turning.iter_mut().enumerate().skip(40) {
            s.y = (k - 40) as f64 * 0.3;
        }
        car_like(&mut turning);
        assert!((turning[75].heading - math::atan2(0.3f64, 1.5)).abs() < 1e-6, "{}", turning[75].heading);
    }
}
