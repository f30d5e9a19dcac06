//! Trajectories as CSV with the columns of SUMO's FCD output converted by
//! SUMO's xml2csv (`;`-separated, SUMO's own frame: front-bumper x/y and
//! degrees clockwise from north), plus a `vehicle_controlled` flag, the
//! vehicle's size and a controlled vehicle's event of the step (`collision`,
//! `emergency_brake`, `insertion_overlap`, `off_road`, or empty), which `sumo-gail render` draws. The file appears at
//! its path when the run ends (written whole, see `output`).
use std::path::Path;

use anyhow::{Context, Result};
use sumo_gail::env::{Environment, StepResult};
use sumo_gail::episode::{EpisodeError, Observer, Step};
use sumo_gail::output::AtomicFile;
use sumo_gail::sumo::{front_from_centre, sumo_angle_from_heading};

pub struct FcdWriter {
    out: csv::Writer<AtomicFile>,
    path: std::path::PathBuf,
}

impl FcdWriter {
    pub fn create(path: &Path) -> Result<FcdWriter> {
        let file = AtomicFile::create(path).with_context(|| format!("creating FCD output '{}'", path.display()))?;
        let mut out = csv::WriterBuilder::new().delimiter(b';').from_writer(file);
        out.write_record([
            "timestep_time",
            "vehicle_angle",
            "vehicle_id",
            "vehicle_lane",
            "vehicle_pos",
            "vehicle_slope",
            "vehicle_speed",
            "vehicle_type",
            "vehicle_x",
            "vehicle_y",
            "vehicle_controlled",
            "vehicle_length",
            "vehicle_width",
            "vehicle_event",
        ])?;
        Ok(FcdWriter { out, path: path.to_path_buf() })
    }

    /// Writes one row per vehicle in the environment's current scene, with
    /// the events of `step` (the step that led to it).
    pub fn write_scene(&mut self, env: &mut Environment, step: &StepResult) -> Result<()> {
        let time = format!("{:.2}", env.time());
        let events: std::collections::HashMap<_, _> = step.agents.iter().map(|a| (a.key, a.events())).collect();
        let controlled: std::collections::HashSet<_> = env.agents().iter().map(|a| a.key).collect();
        for i in 0..env.scene().len() {
            let s = env.scene().vehicles()[i].state;
            let record = *env.record(i).context("a vehicle SUMO does not carry has no FCD row (run places none)")?;
            let controlled = controlled.contains(&s.key);
            let lane = record.lane.map(|l| env.road().lane(l).id.clone()).unwrap_or_default();
            let id = env.vehicle_id(s.key)?.to_string();
            let vtype = env.vehicle_type(record.vtype)?.to_string();
            let (fx, fy) = front_from_centre(s.x, s.y, s.heading, s.length);
            self.out.write_record([
                time.clone(),
                format!("{:.2}", sumo_angle_from_heading(s.heading)),
                id,
                lane,
                format!("{:.2}", record.lane_pos),
                "0.00".to_string(),
                format!("{:.2}", s.speed),
                vtype,
                format!("{:.2}", fx),
                format!("{:.2}", fy),
                (controlled as u8).to_string(),
                format!("{:.2}", s.length),
                format!("{:.2}", s.width),
                match events.get(&s.key) {
                    Some(e) if e.collision => "collision",
                    Some(e) if e.emergency_brake => "emergency_brake",
                    Some(e) if e.insertion_overlap => "insertion_overlap",
                    Some(e) if e.off_road => "off_road",
                    _ => "",
                }
                .to_string(),
            ])?;
        }
        Ok(())
    }

    pub fn finish(self) -> Result<()> {
        let file = self.out.into_inner().map_err(|e| anyhow::anyhow!("writing the FCD output: {}", e.error()))?;
        let path = file.path().to_path_buf();
        file.commit().with_context(|| format!("writing FCD output '{}'", path.display()))
    }
}

impl FcdWriter {
    /// An error of writing a scene, naming the output (a full disk, a closed pipe).
    fn failed(&self, e: anyhow::Error) -> EpisodeError {
        EpisodeError::Observer(format!("writing FCD output '{}': {e:#}", self.path.display()))
    }
}

/// Every scene of the episode, the first one included.
impl Observer for FcdWriter {
    fn start(&mut self, env: &mut Environment, first: &StepResult) -> Result<(), EpisodeError> {
        self.write_scene(env, first).map_err(|e| self.failed(e))
    }
    fn step(&mut self, env: &mut Environment, step: &Step) -> Result<(), EpisodeError> {
        self.write_scene(env, step.result).map_err(|e| self.failed(e))
    }
}
