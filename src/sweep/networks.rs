//! The networks check (`sumo-gail nets check`): drivers on generated highways
//! (`nets`) as a sweep plan (every network x demand x controlled share x
//! model, each cell a real SUMO run in its own process), and its tables: per
//! model and share, per demand level and per network element, the cars that
//! collided, went on no lane or off their routes, and speed and braking
//! against SUMO's own cars on the same runs.
use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::results::{CellRecord, Status};

/// One model of the check: its rows' name and its `--policy` spec.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckModel {
    pub name: String,
    pub driver: String,
}

/// A generated scenario of the check: its plan name, .sumocfg and elements.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckNetwork {
    pub name: String,
    pub sumocfg: std::path::PathBuf,
    pub demand: String,
    pub elements: Vec<String>,
}

/// The sweep plan of the check.
pub fn plan(name: &str, models: &[CheckModel], networks: &[CheckNetwork], fractions: &[f64], steps: usize) -> String {
    let mut s = format!("name = \"{name}\"\nseed = 1\ncell_timeout = 600\n");
    for m in models {
        let _ = write!(s, "[[models]]\nname = \"{}\"\ndriver = \"{}\"\n", m.name, m.driver);
    }
    for n in networks {
        let _ = write!(s, "[[scenarios]]\nname = \"{}\"\nsumocfg = \"{}\"\nsteps = {steps}\n", n.name, n.sumocfg.display());
    }
    let values: Vec<String> = fractions.iter().map(|f| format!("{f}")).collect();
    let _ = write!(s, "[parameters.control_fraction]\nvalues = [{}]\n[sampler]\nkind = \"grid\"\n[failure]\ncollision = true\n", values.join(", "));
    s
}

/// Sums over a group of cells.
#[derive(Debug, Clone, Default)]
struct Tally {
    cells: usize,
    not_run: usize,
    cars: usize,
    collided: usize,
    no_lane: usize,
    off_route: usize,
    inserted_onto: usize,
    agent_steps: usize,
    hard_brake: f64,
    background_hard_brake: f64,
    emergency_brake: f64,
    speed: f64,
    background_speed: f64,
    wobble: f64,
    /// Per envelope, outermost first: actions seen and changed.
    envelopes: Vec<(String, usize, usize)>,
}

impl Tally {
    fn add(&mut self, r: &CellRecord) {
        self.cells += 1;
        let Some(o) = r.outcome.as_ref().filter(|_| r.status != Status::Failed) else {
            self.not_run += 1;
            return;
        };
        let w = o.agent_steps as f64;
        self.cars += o.controlled_vehicles;
        self.collided += o.colliding_vehicles;
        self.no_lane += o.placed_on_no_lane;
        self.off_route += o.off_route;
        self.inserted_onto += o.insertion_overlaps;
        self.agent_steps += o.agent_steps;
        // weighted by the cell's agent-steps: a run that drove more counts more
        self.hard_brake += w * o.hard_brake_rate;
        self.background_hard_brake += w * o.background_hard_brake_rate;
        self.emergency_brake += w * o.emergency_brake_rate;
        self.speed += w * o.mean_speed;
        self.background_speed += w * o.background_mean_speed;
        self.wobble += w * o.lateral_speed_sd;
        for e in &o.envelopes {
            match self.envelopes.iter_mut().find(|(name, _, _)| *name == e.envelope) {
                Some(t) => (t.1, t.2) = (t.1 + e.actions, t.2 + e.changed),
                None => self.envelopes.push((e.envelope.clone(), e.actions, e.changed)),
            }
        }
    }

    fn row(&self) -> String {
        let w = self.agent_steps.max(1) as f64;
        let share = |k: usize| if self.cars == 0 { "-".to_string() } else { format!("{} ({:.2} %)", k, 100.0 * k as f64 / self.cars as f64) };
        format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.4} / {:.4} | {:.4} | {:.2} m/s | {:.1} / {:.1} m/s | {} |",
            self.cells,
            self.not_run,
            self.cars,
            share(self.collided),
            share(self.no_lane),
            share(self.off_route),
            self.inserted_onto,
            self.hard_brake / w,
            self.background_hard_brake / w,
            self.emergency_brake / w,
            self.wobble / w,
            self.speed / w,
            self.background_speed / w,
            if self.envelopes.is_empty() { "-".to_string() } else { self.envelopes.iter().map(|(n, a, c)| format!("{n} {:.1} %", 100.0 * *c as f64 / (*a).max(1) as f64)).collect::<Vec<_>>().join(", ") }
        )
    }
}

/// The columns of every table after its keys, and their alignment row.
const COLUMNS: &str = "| cells | could not run | cars | cars that collided | on no lane (removed) | drove off route | SUMO's insertions onto them | hard brakes / agent-step (SUMO's own) | emergency brakes / agent-step | lateral wobble | mean speed (SUMO's own) | actions the envelopes changed |";
const ALIGN: &str = "---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|";

fn fraction(r: &CellRecord) -> String {
    r.job.parameters.iter().find_map(|(_, v)| v.number()).map_or("-".into(), |f| format!("{:.0} %", 100.0 * f))
}

/// The check's report: by model and share, by demand, by element.
pub fn report(records: &BTreeMap<usize, CellRecord>, networks: &[CheckNetwork]) -> String {
    let by_name: BTreeMap<&str, &CheckNetwork> = networks.iter().map(|n| (n.name.as_str(), n)).collect();
    let mut s = String::new();
    let mut table = |title: &str, column: &str, key: &dyn Fn(&CellRecord) -> Vec<String>| {
        let mut groups: BTreeMap<Vec<String>, Tally> = BTreeMap::new();
        for r in records.values() {
            for k in key(r) {
                groups.entry(vec![r.job.model.name.clone(), fraction(r), k]).or_default().add(r);
            }
        }
        let _ = writeln!(s, "\n{title}\n\n| model | controlled | {column} {COLUMNS}\n|---|---|---|{ALIGN}");
        for (k, t) in groups {
            let _ = writeln!(s, "| {} | {} | {} {}", k[0], k[1], k[2], t.row());
        }
    };
    table("All networks, by model and controlled share:", "networks", &|_| vec!["all".into()]);
    table("By demand level:", "demand", &|r| vec![by_name.get(r.job.scenario.name.as_str()).map_or("?".into(), |n| n.demand.clone())]);
    table("By network element (a network counts under each element it has):", "element", &|r| by_name.get(r.job.scenario.name.as_str()).map_or(vec![], |n| n.elements.clone()));
    s
}
