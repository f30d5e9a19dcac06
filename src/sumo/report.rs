//! What SUMO did with a scenario's demand and what it said about it.
//!
//! SUMO drops vehicles in ways a run would otherwise never show: a route file
//! that is not sorted by departure time loses every vehicle that comes too
//! late (a warning), `ignore-route-errors` drops vehicles without a valid route
//! (no message at all), `max-depart-delay` discards vehicles that waited too
//! long to enter (no message either). So the wrapper keeps two records per
//! loaded simulation: the ids SUMO built and inserted, step by step, and
//! SUMO's own warnings and errors, which it writes to a log file rather than
//! the terminal. Closing the simulation turns both into a [`SumoReport`].
use std::collections::HashSet;

use serde::Serialize;

/// Messages of each kind kept word for word; the counts are complete.
const KEPT_MESSAGES: usize = 100;

/// One vehicle SUMO never drove, and why (SUMO's words where it gave any).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct DroppedVehicle {
    pub id: String,
    pub reason: String,
}

/// SUMO's account of one or more loaded simulations.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SumoReport {
    /// Vehicles SUMO built from the demand (or that were added at run time).
    pub vehicles_loaded: usize,
    /// Vehicles that entered the network.
    pub vehicles_departed: usize,
    /// Loaded vehicles still waiting to enter when the simulation closed (not
    /// due yet, or the network was full): not lost, but never driven.
    pub vehicles_waiting: usize,
    /// Vehicles SUMO dropped: ignored while reading the demand, or loaded and
    /// removed without ever entering.
    pub vehicles_dropped: usize,
    /// The first of them, with SUMO's reason.
    pub dropped: Vec<DroppedVehicle>,
    pub warnings: usize,
    pub errors: usize,
    /// Vehicles SUMO teleported (jams, collisions).
    pub teleports: usize,
    /// Other warnings that say SUMO ignored something (an attribute, a stop, a
    /// route element), as SUMO wrote them.
    pub other_ignored: usize,
    pub other_ignored_messages: Vec<String>,
    /// SUMO's log as it wrote it, of the last simulation merged in (so a long
    /// training run does not hoard text).
    #[serde(skip)]
    pub log: String,
}

impl SumoReport {
    /// Adds another simulation's report (a training run reloads SUMO per episode).
    pub fn merge(&mut self, other: SumoReport) {
        self.vehicles_loaded += other.vehicles_loaded;
        self.vehicles_departed += other.vehicles_departed;
        self.vehicles_waiting += other.vehicles_waiting;
        self.vehicles_dropped += other.vehicles_dropped;
        self.warnings += other.warnings;
        self.errors += other.errors;
        self.teleports += other.teleports;
        self.other_ignored += other.other_ignored;
        keep(&mut self.dropped, other.dropped);
        keep(&mut self.other_ignored_messages, other.other_ignored_messages);
        self.log = other.log;
    }

    /// True when SUMO lost nothing and ignored nothing.
    pub fn is_clean(&self) -> bool {
        self.vehicles_dropped == 0 && self.other_ignored == 0 && self.errors == 0
    }
}

fn keep<T>(into: &mut Vec<T>, more: Vec<T>) {
    let room = KEPT_MESSAGES.saturating_sub(into.len());
    into.extend(more.into_iter().take(room));
}

/// The ids SUMO built and inserted while a simulation ran.
#[derive(Debug, Default)]
pub(crate) struct Departures {
    /// Every id seen loaded or departed (SUMO builds the first vehicles while
    /// loading, before it reports any: those are first seen queued or departing).
    known: HashSet<String>,
    departed: usize,
    /// Loaded, not departed yet, and not removed by this program.
    waiting: HashSet<String>,
}

impl Departures {
    /// Accounts for one SUMO step: ids built (or found queued) and ids inserted in it.
    pub fn record<'a>(&mut self, loaded: impl Iterator<Item = &'a str>, departed: impl Iterator<Item = &'a str>) {
        for id in loaded {
            if self.known.insert(id.to_string()) {
                self.waiting.insert(id.to_string());
            }
        }
        for id in departed {
            self.known.insert(id.to_string());
            self.departed += 1;
            self.waiting.remove(id);
        }
    }

    /// A vehicle this program removed: whatever happens to it is not SUMO's doing.
    pub fn forget(&mut self, id: &str) {
        self.waiting.remove(id);
    }

    /// Vehicles that never departed, to be asked about before SUMO closes.
    pub fn undeparted(&self) -> impl Iterator<Item = &str> {
        self.waiting.iter().map(String::as_str)
    }

    /// The report, given which undeparted vehicles SUMO still holds (waiting
    /// to enter) and SUMO's log.
    pub fn report(self, still_held: &HashSet<&str>, log: &str) -> SumoReport {
        let mut report = parse_log(log);
        let ignored: HashSet<String> = report.dropped.iter().map(|d| d.id.clone()).collect();
        let mut silent: Vec<&String> = self.waiting.iter().filter(|id| !still_held.contains(id.as_str()) && !ignored.contains(*id)).collect();
        silent.sort();
        report.vehicles_dropped += silent.len();
        // the first message that names a vehicle is the best reason there is
        let mut said: std::collections::HashMap<&str, &str> = std::collections::HashMap::new();
        let all = messages(log);
        for (_, m) in &all {
            for quoted in m.split('\'').skip(1).step_by(2) {
                said.entry(quoted).or_insert(m.as_str());
            }
        }
        let silently = "loaded but removed before it entered the network (no valid route, or waited longer than max-depart-delay)";
        let named = silent.into_iter().map(|id| DroppedVehicle {
            id: id.clone(),
            reason: said.get(id.as_str()).map_or(silently.to_string(), |m| format!("never entered the network; SUMO said: {m}")),
        });
        keep(&mut report.dropped, named.collect());
        report.vehicles_loaded = self.known.len();
        report.vehicles_departed = self.departed;
        report.vehicles_waiting = self.waiting.iter().filter(|id| still_held.contains(id.as_str())).count();
        report
    }
}

/// SUMO's messages, one per "Warning: " / "Error: " line with the indented
/// lines that continue it.
fn messages(log: &str) -> Vec<(bool, String)> {
    let mut out: Vec<(bool, String)> = Vec::new();
    for line in log.lines() {
        if let Some(m) = line.strip_prefix("Warning: ") {
            out.push((false, m.trim().to_string()));
        } else if let Some(m) = line.strip_prefix("Error: ") {
            out.push((true, m.trim().to_string()));
        } else if let Some((_, last)) = out.last_mut().filter(|_| !line.trim().is_empty()) {
            last.push(' ');
            last.push_str(line.trim());
        }
    }
    out
}

/// The errors in a text SUMO printed, each with its continuation lines.
pub(crate) fn error_messages(text: &str) -> Vec<String> {
    messages(text).into_iter().filter(|(error, m)| *error && !m.is_empty()).map(|(_, m)| m).collect()
}

/// The quoted id after `prefix` at the start of `message`.
fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = message.strip_prefix(prefix)?;
    rest.split_once('\'').map(|(id, _)| id)
}

/// A message that says SUMO will never drive a vehicle: (id, reason).
fn dropped_vehicle(message: &str) -> Option<(String, String)> {
    if let Some(rest) = message.strip_prefix("Route file should be sorted by departure time, ignoring '") {
        let id = rest.split_once('\'')?.0;
        return Some((id.into(), "the route file is not sorted by departure time: SUMO ignored it".into()));
    }
    for prefix in ["Vehicle '", "Removing vehicle '"] {
        if let Some(id) = quoted_after(message, prefix) {
            if message.contains("has no valid route") {
                return Some((id.into(), message.into()));
            }
            if message.contains("is not allowed to depart on its first edge") {
                return Some((id.into(), message.into()));
            }
        }
    }
    None
}

/// Counts and classifies the messages of SUMO's log.
pub fn parse_log(log: &str) -> SumoReport {
    let mut report = SumoReport::default();
    let mut seen: HashSet<String> = HashSet::new();
    for (error, message) in messages(log) {
        if error {
            report.errors += 1;
        } else {
            report.warnings += 1;
        }
        if let Some((id, reason)) = dropped_vehicle(&message) {
            // "Vehicle 'x' has no valid route" is followed by "Removing vehicle 'x' ..."
            if seen.insert(id.clone()) {
                report.vehicles_dropped += 1;
                keep(&mut report.dropped, vec![DroppedVehicle { id, reason }]);
            }
        } else if message.starts_with("Teleporting vehicle '") {
            report.teleports += 1;
        } else if message.to_ascii_lowercase().contains("ignor") {
            report.other_ignored += 1;
            keep(&mut report.other_ignored_messages, vec![message]);
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "Warning: Route file should be sorted by departure time, ignoring 'p2_2053'!
Warning: Choosing new speed factor 1.27 for vehicle 'p2_1988' to match departure speed 25.31 (max 20.95).
Error: Vehicle 'broken' has no valid route. No connection between edge 'up' and edge 'ramp'.
Warning: Removing vehicle 'broken' which has no valid route.
Warning: Teleporting vehicle 'slow'; waited too long (jam), lane='up_0', time=310.00.
Warning: Ids of internal routes are ignored (vehicle 'v3').
Error: The edge 'nosuch' within the route for vehicle 'x' is not known.
 The route can not be build.
";

    #[test]
    fn the_log_names_every_dropped_vehicle_once() {
        let r = parse_log(LOG);
        assert_eq!((r.warnings, r.errors), (5, 2));
        assert_eq!(r.vehicles_dropped, 2);
        assert_eq!(r.dropped[0].id, "p2_2053");
        assert!(r.dropped[0].reason.contains("not sorted"));
        assert_eq!(r.dropped[1].id, "broken");
        assert_eq!(r.teleports, 1);
        assert_eq!(r.other_ignored, 1);
        assert!(r.other_ignored_messages[0].contains("'v3'"));
        assert!(!r.is_clean());
        assert!(parse_log("").is_clean());
    }

    #[test]
    fn continuation_lines_belong_to_their_message() {
        let m = messages(LOG);
        assert_eq!(m.last().unwrap().1, "The edge 'nosuch' within the route for vehicle 'x' is not known. The route can not be build.");
    }

    #[test]
    fn vehicles_that_never_departed_are_dropped_unless_still_held_or_removed_here() {
        let mut d = Departures::default();
        d.record(["a", "b", "c", "d", "e"].into_iter(), ["a"].into_iter());
        // seen again (queued at load, then reported loaded): counted once
        d.record(["c"].into_iter(), ["b"].into_iter());
        d.forget("e");
        let held: HashSet<&str> = ["c"].into_iter().collect();
        let r = d.report(&held, "");
        assert_eq!((r.vehicles_loaded, r.vehicles_departed, r.vehicles_waiting, r.vehicles_dropped), (5, 2, 1, 1));
        assert_eq!(r.dropped[0].id, "d");
        assert!(r.dropped[0].reason.contains("max-depart-delay"), "{:?}", r.dropped);
        // a warning that names it gives the reason
        let mut d = Departures::default();
        d.record(["x"].into_iter(), std::iter::empty());
        let r = d.report(&HashSet::new(), "Warning: Invalid departlane definition for vehicle 'x'.\n");
        assert!(r.dropped[0].reason.contains("Invalid departlane"), "{:?}", r.dropped);
    }

    #[test]
    fn reports_add_up_and_keep_a_bounded_list() {
        let mut total = SumoReport::default();
        for _ in 0..3 {
            let mut r = parse_log(&"Warning: Route file should be sorted by departure time, ignoring 'v'!\n".repeat(1));
            r.dropped = (0..60).map(|i| DroppedVehicle { id: i.to_string(), reason: String::new() }).collect();
            r.vehicles_dropped = 60;
            total.merge(r);
        }
        assert_eq!(total.vehicles_dropped, 180);
        assert_eq!(total.dropped.len(), KEPT_MESSAGES);
        assert_eq!(total.warnings, 3);
    }
}
