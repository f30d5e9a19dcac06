//! `sumo-gail run`: closed loop on a SUMO config.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use sumo_gail::control::Controller;
use sumo_gail::env::{BackgroundMetrics, EnvConfig, Environment, NonFiniteActions, RunMetrics, Selection};
use sumo_gail::episode::{self, Background, Ended, EpisodeError, Limits, Observer, Step};
use sumo_gail::output::{self, AtomicFile};
use sumo_gail::policy::{load_controller, ControllerOptions};
use sumo_gail::sumo::SumoReport;

use super::fcd::FcdWriter;
use super::gui;
use super::interrupt::{Interrupt, Signal};

#[derive(Args, Debug)]
#[command(after_help = "Without a --control-* flag every vehicle is controlled. \
Vehicles that enter later are taken over too (a --control-count is topped up) unless --initial-only is given.\n\n\
Ctrl-C (or SIGTERM) stops after the current step: the outputs are written whole, the metrics say \
\"interrupted\": true, the summary is printed, and the exit code is 130 (143). A second signal stops at once.\n\n\
SUMO's own warnings and errors do not go to the terminal: the summary counts them (and every vehicle \
SUMO dropped), and --sumo-log keeps them.")]
pub struct RunArgs {
    /// The SUMO scenario (.sumocfg). A step length other than 0.1 s divided by a whole number runs at 0.1 s.
    pub config: PathBuf,

    /// What drives the chosen vehicles: `idm-mobil` (IDM speed, MOBIL and route lane changes, the
    /// curve law), `idm` (the same without lane changes), or a policy file (`sumo-gail train`
    /// writes them; TorchScript modules work too); `safe:` before any of them adds the safe-speed
    /// envelope, `lateral:` the lateral one, `route:` the route one (they nest; the shipped
    /// driver is `route:safe:lateral:configs/policies/us101_rail_reactive.pt`; README,
    /// "Controllers").
    #[arg(long, default_value = "idm-mobil")]
    pub policy: String,

    /// Parameters of the rule-based drivers: a TOML file with [idm] and [mobil] tables (every key
    /// optional; README, "Controllers").
    #[arg(long)]
    pub driver_params: Option<PathBuf>,

    /// Sample actions from the policy's Gaussian instead of acting with its mean (seeded by --seed).
    #[arg(long)]
    pub stochastic: bool,

    /// Number of 0.1 s policy steps to run (default: until the config's end time or the last vehicle leaves).
    #[arg(long)]
    pub steps: Option<usize>,

    /// Seed for SUMO and for choosing vehicles: any whole number from 0 to 18446744073709551615
    /// (SUMO gets a number in its own 31-bit range derived from it). The same seed gives the
    /// same run, bit for bit.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,

    /// Control this many vehicles, chosen at random among those on the road.
    #[arg(long, group = "selection")]
    pub control_count: Option<usize>,

    /// Control each vehicle with this probability (0..1).
    #[arg(long, group = "selection")]
    pub control_fraction: Option<f64>,

    /// Control exactly these vehicle ids (comma separated).
    #[arg(long, group = "selection", value_delimiter = ',')]
    pub control_ids: Option<Vec<String>>,

    /// Control every vehicle of this SUMO vType id.
    #[arg(long, group = "selection")]
    pub control_type: Option<String>,

    /// Only take over vehicles present when control starts, none that enter later.
    #[arg(long)]
    pub initial_only: bool,

    /// Seconds SUMO runs on its own before control starts (0 or more, within the config's time).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub warmup: f64,

    /// Give a vehicle back to SUMO when it collides.
    #[arg(long)]
    pub end_on_collision: bool,

    /// Give a vehicle back to SUMO when it goes off road.
    #[arg(long)]
    pub end_on_off_road: bool,

    /// What a non-finite action (NaN, infinite) from the controller does: stop the run with an
    /// error naming the vehicle and step, or give that vehicle back to SUMO (counted in the summary).
    #[arg(long, value_enum, default_value_t = OnNonFinite::Fail)]
    pub on_non_finite_action: OnNonFinite,

    /// Write every vehicle's trajectory as CSV with SUMO's FCD columns (`;`-separated, as xml2csv writes them).
    #[arg(long)]
    pub fcd_out: Option<PathBuf>,

    /// Write the run's metrics as JSON (controlled_vehicles, collisions, off_road, hard_brakes, mean_speed, rates,
    /// what SUMO dropped, ...).
    #[arg(long)]
    pub metrics_out: Option<PathBuf>,

    /// Where SUMO's own warnings and errors go (default: next to --metrics-out or --fcd-out, as
    /// NAME.sumo.log; without either, sumo-gail-last-run.sumo.log in the temporary folder).
    /// --verbose also shows them live.
    #[arg(long)]
    pub sumo_log: Option<PathBuf>,

    /// Extra option passed to SUMO as is (repeatable), e.g. --sumo-arg=--time-to-teleport --sumo-arg=-1.
    #[arg(long = "sumo-arg", allow_hyphen_values = true)]
    pub sumo_args: Vec<String>,

    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,

    /// Run inside sumo-gui (needs a display; `xvfb-run -a` gives one): controlled cars coloured
    /// by their controller, events flashing, the legend on the terminal. Metrics, FCD and
    /// determinism are as without it.
    #[arg(long)]
    pub gui: bool,

    /// With --gui: the view follows this vehicle (from when it enters the network).
    #[arg(long, requires = "gui")]
    pub gui_track: Option<String>,

    /// With --gui: at least this many milliseconds per 0.1 s step (100: real time).
    #[arg(long, requires = "gui", default_value_t = 0)]
    pub gui_delay: u64,

    /// With --gui: a PNG of the view after the last step.
    #[arg(long, requires = "gui")]
    pub gui_screenshot: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnNonFinite {
    Fail,
    HandBack,
}

impl RunArgs {
    fn selection(&self) -> Result<Selection> {
        Ok(if let Some(n) = self.control_count {
            if n == 0 {
                say_err!("note: --control-count 0 controls no vehicle: SUMO drives them all");
            }
            Selection::Count(n)
        } else if let Some(f) = self.control_fraction {
            if !(0.0..=1.0).contains(&f) {
                bail!("--control-fraction {f} is not within [0, 1]");
            }
            Selection::Fraction(f)
        } else if let Some(ids) = &self.control_ids {
            Selection::Ids(ids.clone())
        } else if let Some(t) = &self.control_type {
            Selection::VehicleType(t.clone())
        } else {
            Selection::All
        })
    }

    /// Where SUMO's log goes: --sumo-log, else beside the first output, else the temporary folder.
    fn sumo_log(&self) -> PathBuf {
        if let Some(p) = &self.sumo_log {
            return p.clone();
        }
        // never beside a device or a pipe (`/dev/stdout.sumo.log`)
        match self.metrics_out.as_ref().or(self.fcd_out.as_ref()).filter(|out| !output::is_stream(out)) {
            Some(out) => out.with_extension("sumo.log"),
            // one file, replaced by every such run, so that runs do not pile up logs
            None => std::env::temp_dir().join("sumo-gail-last-run.sumo.log"),
        }
    }

    fn env_config(&self) -> Result<EnvConfig> {
        if !(self.warmup.is_finite() && self.warmup >= 0.0) {
            bail!("--warmup {} is not a number of seconds of 0 or more", self.warmup);
        }
        let mut config = EnvConfig::new(&self.config);
        config.seed = self.seed;
        config.selection = self.selection()?;
        config.takeover_departing = !self.initial_only;
        config.warmup = self.warmup;
        config.end_on_collision = self.end_on_collision;
        config.end_on_off_road = self.end_on_off_road;
        config.non_finite_actions = match self.on_non_finite_action {
            OnNonFinite::Fail => NonFiniteActions::Fail,
            OnNonFinite::HandBack => NonFiniteActions::HandBack,
        };
        config.sumo_args = self.sumo_args.clone();
        if self.gui {
            config.gui = Some(sumo_gail::sumo::gui::launch(GUI_WINDOW)?);
        }
        Ok(config)
    }

    /// The outputs, each with its flag.
    fn outputs(&self, sumo_log: &Path) -> Vec<(&'static str, PathBuf)> {
        let mut out: Vec<(&'static str, PathBuf)> = [("--fcd-out", &self.fcd_out), ("--metrics-out", &self.metrics_out), ("--gui-screenshot", &self.gui_screenshot)]
            .into_iter().filter_map(|(flag, p)| p.clone().map(|p| (flag, p))).collect();
        out.push(("--sumo-log", sumo_log.to_path_buf()));
        out
    }
}

/// The sumo-gui window, pixels.
const GUI_WINDOW: (u32, u32) = (1280, 800);

/// How a run ended.
pub enum Outcome {
    Finished,
    Interrupted(Signal),
}

pub fn run(args: RunArgs, verbose: bool) -> Result<Outcome> {
    let mut config = args.env_config()?;
    config.live_sumo_warnings = verbose;
    // SUMO's loading lines and duration statistics (which a config may ask for) would
    // interleave with the progress bar; the summary says what they say
    config.quiet_sumo = !verbose;
    let sumo_log = args.sumo_log();
    let mut controller = controller(&args)?;
    config.driving_context = controller.wants_context();
    config.feature_layout = controller.feature_layout();
    let interrupt = Interrupt::install()?;
    let started = Instant::now();
    let (mut env, first) = Environment::open(config).with_context(|| format!("starting '{}'", args.config.display()))?;
    if let Some(step) = env.config_step_length() {
        say_err!("note: '{}' has a step length of {step} s; SUMO runs at the policy's 0.1 s instead (--step-length 0.1)", args.config.display());
    }
    check_outputs(&args, &sumo_log, &mut env)?;
    warn_unknown_type(&args, &mut env)?;
    let mut fcd = args.fcd_out.as_deref().map(FcdWriter::create).transpose()?;
    let metrics_file = args.metrics_out.as_deref().map(|p| AtomicFile::create(p).with_context(|| format!("--metrics-out '{}' cannot be written", p.display()))).transpose()?;
    controller.reset(args.seed);
    let mut gui = args.gui.then(|| {
        say_err!("{}", gui::legend(&args.policy));
        gui::GuiView::new(&args.policy, args.gui_track.clone(), args.gui_delay)
    });
    let mut metrics = RunMetrics::default();
    let mut background = BackgroundMetrics::default();

    let total = match args.steps {
        Some(n) => Some(n as u64),
        None => env.end_time()?.map(|end| ((end - env.time()) / 0.1).round().max(0.0) as u64),
    };
    let mut progress = Progress(progress_bar(total, args.quiet));
    let stop = || interrupt.requested().is_some();
    let limits = Limits { steps: args.steps, without_agents: false, stop: Some(&stop) };
    let mut observers: Vec<&mut dyn Observer> = vec![&mut metrics, &mut background];
    if let Some(f) = fcd.as_mut() {
        observers.push(f);
    }
    if let Some(view) = gui.as_mut() {
        observers.push(view);
    }
    observers.push(&mut progress);
    let (ended, _) = episode::drive(&mut env, Background::Sumo, controller.as_mut(), first, &limits, &mut observers).map_err(|e| match e {
        // an output's error names the output; the controller is not at fault
        EpisodeError::Observer(message) => anyhow::anyhow!(message),
        other => anyhow::Error::new(other).context(format!("controller '{}'", controller.name())),
    })?;
    progress.0.finish_and_clear();
    let interrupted = (ended == Ended::Stopped).then(|| interrupt.requested()).flatten();
    if let Some(signal) = interrupted {
        say_err!("{}: stopped after step {}; the outputs and the summary follow (a second signal stops at once)", signal.name(), metrics.steps);
    }
    if let Some(f) = fcd {
        f.finish()?;
    }
    let (unmatched, unmatched_type) = unmatched(&args, &env, &metrics);
    for note in gui.iter().flat_map(gui::GuiView::finish_notes) {
        say_err!("{note}");
    }
    let end_time = env.time();
    let steps = (env.sumo_step_length(), env.config_step_length());
    let shot = match &args.gui_screenshot {
        Some(file) => Some(gui::screenshot(&mut env, file)?),
        None => None,
    };
    let report = env.close().context("closing SUMO")?;
    output::write(&sumo_log, report.log.as_bytes()).with_context(|| format!("writing SUMO's log to '{}'", sumo_log.display()))?;
    if let Some(file) = metrics_file {
        let summary = RunSummary { args: &args, controller: controller.as_ref(), metrics: &metrics, background: &background, report: &report, unmatched, unmatched_type, interrupted, steps };
        write_metrics(file, &summary)?;
    }
    print_summary(&metrics, &background, &report, end_time, started.elapsed().as_secs_f64(), controller.as_ref(), &sumo_log);
    if let Some(shot) = shot {
        say!("  screenshot            {}", shot.display());
    }
    Ok(match interrupted {
        Some(signal) => Outcome::Interrupted(signal),
        None => Outcome::Finished,
    })
}

/// The --control-ids that never appeared and a --control-type that matched
/// nothing, each said on the terminal.
fn unmatched(args: &RunArgs, env: &Environment, metrics: &RunMetrics) -> (Vec<String>, Option<String>) {
    let ids = env.unmatched_ids();
    if !ids.is_empty() {
        say_err!("warning: these --control-ids never appeared in the network: {}", ids.join(", "));
    }
    let vtype = args.control_type.clone().filter(|_| metrics.controlled_vehicles == 0);
    if let Some(t) = &vtype {
        say_err!("warning: --control-type '{t}' matched no vehicle");
    }
    (ids, vtype)
}

/// Outputs may not overwrite an input (the config, the policy, the files the
/// config names) or each other.
fn check_outputs(args: &RunArgs, sumo_log: &Path, env: &mut Environment) -> Result<()> {
    let mut inputs: Vec<(String, PathBuf)> = vec![("the config".into(), output::resolved(&args.config))];
    if Path::new(&args.policy).is_file() {
        inputs.push(("the --policy file".into(), output::resolved(Path::new(&args.policy))));
    }
    let dir = args.config.parent().unwrap_or(Path::new("")).to_path_buf();
    for option in ["net-file", "route-files", "additional-files"] {
        let value = env.simulation().option(option).unwrap_or_default();
        for file in value.split(',').map(str::trim).filter(|f| !f.is_empty()) {
            // SUMO may hold the path as written in the config (relative to it) or resolved
            for candidate in [PathBuf::from(file), dir.join(file)] {
                inputs.push((format!("the config's {option}"), output::resolved(&candidate)));
            }
        }
    }
    let outputs = args.outputs(sumo_log);
    for (i, (flag, path)) in outputs.iter().enumerate() {
        let resolved = output::resolved(path);
        if let Some((what, _)) = inputs.iter().find(|(_, p)| *p == resolved) {
            bail!("{flag} '{}' is {what}: writing there would overwrite an input", path.display());
        }
        if let Some((other, _)) = outputs[..i].iter().find(|(_, p)| output::resolved(p) == resolved) {
            bail!("{flag} and {other} are the same file '{}'", path.display());
        }
    }
    Ok(())
}

/// `--control-type` of a vType the scenario does not define: said at once.
fn warn_unknown_type(args: &RunArgs, env: &mut Environment) -> Result<()> {
    if let Some(t) = &args.control_type {
        let types = env.simulation().vtype_ids()?;
        if !types.iter().any(|k| k == t) {
            let listed: Vec<&str> = types.iter().map(String::as_str).filter(|k| !k.starts_with("DEFAULT_")).collect();
            say_err!("warning: --control-type '{t}': the scenario defines no such vType so far (it has: {})", listed.join(", "));
        }
    }
    Ok(())
}

/// `--policy`, resolved as evaluation and sweeps resolve it.
fn controller(args: &RunArgs) -> Result<Box<dyn Controller>> {
    let options = ControllerOptions { stochastic: args.stochastic, driver_params: args.driver_params.clone() };
    load_controller(&args.policy, &options).context("choosing the controller (--policy)")
}

/// The progress bar as an observer.
struct Progress(ProgressBar);

impl Observer for Progress {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.0.inc(1);
        if (step.index + 1) % 50 == 0 {
            self.0.set_message(format!("{} controlled, t = {:.0} s", env.agents().len(), env.time()));
        }
        Ok(())
    }
}

fn progress_bar(total: Option<u64>, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    match total {
        Some(n) => {
            let bar = ProgressBar::new(n);
            bar.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
                    .expect("valid template"),
            );
            bar
        }
        None => ProgressBar::new_spinner(),
    }
}

/// Everything the metrics file says about a run.
struct RunSummary<'a> {
    args: &'a RunArgs,
    controller: &'a dyn Controller,
    metrics: &'a RunMetrics,
    background: &'a BackgroundMetrics,
    report: &'a SumoReport,
    unmatched: Vec<String>,
    unmatched_type: Option<String>,
    interrupted: Option<Signal>,
    /// SUMO's step length, and the config's when SUMO ran at another.
    steps: (f64, Option<f64>),
}

fn write_metrics(mut file: AtomicFile, s: &RunSummary) -> Result<()> {
    use std::io::Write;
    let mut json = serde_json::to_value(s.metrics)?;
    json["config"] = serde_json::Value::String(s.args.config.display().to_string());
    json["policy"] = serde_json::Value::String(s.controller.name().to_string());
    json["seed"] = serde_json::Value::from(s.args.seed);
    json["unmatched_ids"] = serde_json::Value::from(s.unmatched.clone());
    json["unmatched_type"] = serde_json::to_value(&s.unmatched_type)?;
    json["interrupted"] = serde_json::Value::Bool(s.interrupted.is_some());
    json["interrupted_by"] = serde_json::to_value(s.interrupted.map(|i| i.name()))?;
    json["sumo"] = serde_json::to_value(s.report)?;
    json["background"] = serde_json::to_value(s.background)?;
    json["envelopes"] = serde_json::to_value(s.controller.envelopes())?;
    json["sumo_step_length"] = serde_json::Value::from(s.steps.0);
    json["config_step_length"] = serde_json::to_value(s.steps.1)?;
    let path = file.path().to_path_buf();
    let text = serde_json::to_string_pretty(&json)? + "\n";
    file.write_all(text.as_bytes()).and_then(|_| file.commit()).with_context(|| format!("writing metrics to '{}'", path.display()))
}

fn print_summary(m: &RunMetrics, background: &BackgroundMetrics, report: &SumoReport, end: f64, wall: f64, controller: &dyn Controller, sumo_log: &Path) {
    say!("sumo-gail run: {} steps ({:.1} s simulated, until t = {:.1} s) in {:.2} s wall", m.steps, m.simulated_seconds, end, wall);
    say!("  controller            {}", controller.name());
    say!("  vehicles controlled   {}", m.controlled_vehicles);
    say!("  agent steps           {}", m.agent_steps);
    say!("  collisions            {} ({:.4} of agent steps; {} of the cars collided)", m.collisions, m.collision_rate, m.colliding_vehicles);
    say!("  off-road              {} ({:.4} of agent steps)", m.off_road, m.off_road_rate);
    say!("  hard brakes           {} ({:.4} of agent steps)", m.hard_brakes, m.hard_brake_rate);
    say!("  emergency brakes      {} ({:.4} of agent steps: beyond the action box, where it could not have kept the car off its leader)", m.emergency_brakes, m.emergency_brake_rate);
    if m.insertion_overlaps > 0 {
        say!("  insertion overlaps    {} (SUMO inserted a car onto a controlled car's box: not counted as collisions)", m.insertion_overlaps);
    }
    say!("  left the network      {}", m.left_network);
    if m.off_route > 0 {
        say!("  off route             {} drove off their routes (SUMO's routes follow them)", m.off_route);
    }
    if m.junction_handovers > 0 {
        say!("  junctions             {} hand-overs to SUMO before an urban junction, {} taken back after", m.junction_handovers, m.junction_returns);
    }
    if m.stranded > 0 {
        say!("  STRANDED              {} stood at the end of a lane that ends and went back to SUMO", m.stranded);
    }
    if m.placed_on_no_lane > 0 {
        say!("  ON NO LANE            {} of them: SUMO placed them on no lane after a move (removed)", m.placed_on_no_lane);
    }
    if m.non_finite_actions > 0 {
        say!("  non-finite actions    {} vehicles handed back to SUMO", m.non_finite_actions);
    }
    say!("  mean speed            {:.2} m/s (lateral wobble: lane-offset rate sd {:.3} m/s)", m.mean_speed, m.lateral_speed_sd);
    if background.vehicle_steps > 0 {
        say!("  SUMO's own cars       mean speed {:.2} m/s, hard brakes {:.4} of their vehicle-steps", background.mean_speed, background.hard_brake_rate);
    }
    for e in controller.envelopes() {
        say!("  envelope              {}", e.describe());
    }
    print_sumo_report(report, sumo_log);
}

fn print_sumo_report(r: &SumoReport, log: &Path) {
    say!(
        "  SUMO                  {} vehicles loaded, {} entered, {} had not entered yet when the run ended, {} teleported",
        r.vehicles_loaded, r.vehicles_departed, r.vehicles_waiting, r.teleports
    );
    say!("  SUMO's messages       {} warnings, {} errors, in {}", r.warnings, r.errors, log.display());
    if r.vehicles_dropped > 0 {
        say!("  DROPPED BY SUMO       {} vehicles never drove:", r.vehicles_dropped);
        for d in r.dropped.iter().take(5) {
            say!("                          '{}': {}", d.id, d.reason);
        }
        if r.vehicles_dropped > 5 {
            say!("                          ... and {} more (all in the metrics, --metrics-out)", r.vehicles_dropped - 5);
        }
    }
    if r.other_ignored > 0 {
        say!("  ignored by SUMO       {} other things, e.g. \"{}\"", r.other_ignored, r.other_ignored_messages[0]);
    }
}
