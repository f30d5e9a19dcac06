//! `run --gui`: what the closed loop shows in sumo-gui. The controlled cars
//! are coloured by their controller, a collision or an off-road step flashes
//! for a second, a car handed back to SUMO turns grey; the view can follow one
//! car, and the loop can be slowed to real time.
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use sumo_gail::env::{Environment, StepResult};
use sumo_gail::episode::{EpisodeError, Observer, Step};
use sumo_gail::sumo::VehicleHandle;

/// Colours (RGBA).
const LEARNED: [u8; 4] = [30, 144, 255, 255];
const IDM_MOBIL: [u8; 4] = [50, 205, 50, 255];
const IDM: [u8; 4] = [255, 140, 0, 255];
const CONSTANT_VELOCITY: [u8; 4] = [160, 32, 240, 255];
const COLLISION: [u8; 4] = [255, 0, 0, 255];
const OFF_ROAD: [u8; 4] = [255, 0, 255, 255];
const HANDED_BACK: [u8; 4] = [150, 150, 150, 255];
/// How long an event's colour stays, policy steps.
const FLASH_STEPS: u32 = 10;
/// The view's zoom when it follows a car, percent.
const TRACK_ZOOM: f64 = 500.0;

/// The colour of a controlled car, by what drives it.
pub fn controller_colour(policy: &str) -> [u8; 4] {
    match policy {
        "idm-mobil" => IDM_MOBIL,
        "idm" => IDM,
        "constant-velocity" => CONSTANT_VELOCITY,
        _ => LEARNED,
    }
}

/// The legend, as printed on the terminal when the GUI opens.
pub fn legend(policy: &str) -> String {
    let name = |c: [u8; 4]| match c {
        LEARNED => "blue",
        IDM_MOBIL => "green",
        CONSTANT_VELOCITY => "purple",
        _ => "orange",
    };
    format!(
        "sumo-gui: controlled cars ({policy}) {}; a collision flashes red and an off-road step magenta for 1 s; \
         cars handed back to SUMO grey; SUMO's own drivers in SUMO's colours",
        name(controller_colour(policy))
    )
}

pub struct GuiView {
    colour: [u8; 4],
    /// The colour each controlled car shows now, and the steps its flash has left.
    shown: HashMap<i32, ([u8; 4], u32)>,
    track: Option<String>,
    tracking: bool,
    delay: Duration,
    last_step: Instant,
    /// Colour changes SUMO refused (a vehicle gone between read and write).
    refused: usize,
}

impl GuiView {
    pub fn new(policy: &str, track: Option<String>, delay_ms: u64) -> GuiView {
        GuiView {
            colour: controller_colour(policy),
            shown: HashMap::new(),
            track,
            tracking: false,
            delay: Duration::from_millis(delay_ms),
            last_step: Instant::now(),
            refused: 0,
        }
    }

    /// Recolours after a step, follows the tracked car once it is there, and
    /// waits out the rest of `--gui-delay`.
    pub fn show(&mut self, env: &mut Environment, step: &StepResult) -> Result<()> {
        for agent in &step.agents {
            let events = agent.events();
            if events.left_network {
                self.shown.remove(&agent.key.0);
                continue;
            }
            let (current, flash) = self.shown.get(&agent.key.0).copied().unwrap_or(([0; 4], 0));
            let (wanted, flash) = if events.collision {
                (COLLISION, FLASH_STEPS)
            } else if events.off_road {
                (OFF_ROAD, FLASH_STEPS)
            } else if flash > 0 {
                (current, flash - 1)
            } else if agent.done {
                (HANDED_BACK, 0)
            } else {
                (self.colour, 0)
            };
            if wanted != current && env.simulation().set_color(VehicleHandle(agent.key.0), wanted).is_err() {
                self.refused += 1;
            }
            self.shown.insert(agent.key.0, (wanted, flash));
        }
        if let (Some(id), false) = (&self.track, self.tracking) {
            if let Ok(handle) = env.simulation().vehicle_handle(id) {
                env.simulation().gui_track(handle).with_context(|| format!("--gui-track {id}"))?;
                env.simulation().gui_zoom(TRACK_ZOOM).context("--gui-track: zooming in")?;
                self.tracking = true;
            }
        }
        let elapsed = self.last_step.elapsed();
        if elapsed < self.delay {
            std::thread::sleep(self.delay - elapsed);
        }
        self.last_step = Instant::now();
        Ok(())
    }

    /// What the terminal should hear at the end.
    pub fn finish_notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if let (Some(id), false) = (&self.track, self.tracking) {
            notes.push(format!("warning: --gui-track '{id}' never appeared in the network"));
        }
        if self.refused > 0 {
            notes.push(format!("note: SUMO refused {} colour changes (vehicles that had just left)", self.refused));
        }
        notes
    }
}

/// Takes a screenshot of the GUI's view at the end of the run: sumo-gui
/// writes it while drawing the next step, so one more SUMO step runs after
/// every output is written, and the file is waited for.
pub fn screenshot(env: &mut Environment, file: &Path) -> Result<PathBuf> {
    let _ = std::fs::remove_file(file);
    env.simulation().gui_screenshot(file, None).with_context(|| format!("--gui-screenshot '{}'", file.display()))?;
    env.simulation().step().context("--gui-screenshot: the step that draws it")?;
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if std::fs::metadata(file).is_ok_and(|m| m.len() > 0) {
            // written whole: its size stops changing
            std::thread::sleep(Duration::from_millis(200));
            return Ok(file.to_path_buf());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    anyhow::bail!("--gui-screenshot '{}': sumo-gui did not write it within 20 s", file.display())
}

impl Observer for GuiView {
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.show(env, step.result).map_err(|e| EpisodeError::Observer(format!("{e:#}")))
    }
}
