//! The safe SUMO wrapper: one `Simulation` handle over the libsumo shim.
//!
//! * At most one live simulation per process (libsumo's own limit): a second
//!   `open` returns [`SumoError::AlreadyOpen`].
//! * The handle is neither `Send` nor `Sync`: libsumo's state is global and not
//!   thread-safe, so it stays on the thread that opened it.
//! * `Drop` closes it; `close` returns the handle back on failure.
//! * Every `unsafe` block says why it is sound (`// SAFETY:`, enforced below).
//! * This is the boundary where SUMO's frame becomes the project's: vehicle
//!   positions come out as box centres and headings as radians counter-clockwise
//!   from +x, and go back in as SUMO's front bumper and degrees from north.
#![deny(clippy::undocumented_unsafe_blocks)]

use std::ffi::{CStr, CString};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::ffi;

mod frame;
pub mod gui;
mod report;
mod stderr_capture;
pub use report::{parse_log, DroppedVehicle, SumoReport};
pub use frame::{centre_from_front, front_from_centre, heading_from_sumo_angle, sumo_angle_from_heading};

/// Errors of the SUMO layer. Each names the file, id or call it is about.
#[derive(Debug, thiserror::Error)]
pub enum SumoError {
    #[error("a SUMO simulation is already open in this process (libsumo holds one per process): close it first, or run the second one in another process")]
    AlreadyOpen,
    #[error("SUMO config '{0}' does not exist")]
    ConfigMissing(PathBuf),
    #[error("'{path}' is not a SUMO config (.sumocfg): {message}")]
    NotAConfig { path: PathBuf, message: String },
    #[error("SUMO could not load '{path}': {message}")]
    Load { path: PathBuf, message: String },
    #[error("the SUMO simulation is closed")]
    Closed,
    #[error("unknown vehicle id '{0}' (not in the network now)")]
    UnknownVehicle(String),
    #[error("unknown lane id '{0}'")]
    UnknownLane(String),
    #[error("SUMO refused {call}: {message}")]
    Call { call: &'static str, message: String },
    #[error("SUMO failed fatally in {call}: {message}; the simulation cannot go on")]
    Fatal { call: &'static str, message: String },
}

pub type Result<T> = std::result::Result<T, SumoError>;

/// A vehicle's handle: stable for the life of one loaded simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VehicleHandle(pub i32);

/// Index of a lane in the table SUMO reported at load time.
pub type LaneIndex = usize;

/// One vehicle as read from SUMO, in the project's frame and SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleRecord {
    pub handle: VehicleHandle,
    pub lane: Option<LaneIndex>,
    pub vclass: usize,
    pub vtype: usize,
    /// Centre of the bounding box, metres.
    pub x: f64,
    pub y: f64,
    /// Radians counter-clockwise from +x.
    pub heading: f64,
    pub speed: f64,
    pub accel: f64,
    pub length: f64,
    pub width: f64,
    /// SUMO's own lane position (of the front bumper) and lateral offset.
    pub lane_pos: f64,
    pub lateral: f64,
    /// The lane change the turn signal shows (SUMO's driver wants it or
    /// makes it): +1 left, -1 right, 0 none.
    pub blinker: i8,
}

/// One lane as SUMO reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneRecord {
    pub id: String,
    pub edge: String,
    /// 0 = rightmost lane of the edge.
    pub index_in_edge: usize,
    pub width: f64,
    pub length: f64,
    pub max_speed: f64,
    pub internal: bool,
    /// Its end is an urban junction (a traffic light, right before left, a stop).
    pub urban: bool,
    pub shape: Vec<[f64; 2]>,
    pub successors: Vec<LaneIndex>,
}

/// One lane of a vehicle's current edge as its route sees it (SUMO's best lanes).
#[derive(Debug, Clone, PartialEq)]
pub struct BestLane {
    pub lane: LaneIndex,
    /// How far the lane carries the vehicle along its route without a lane
    /// change, measured from the lane's start, m.
    pub length: f64,
    /// Lane changes to the best lane: positive to the left.
    pub offset: i32,
    pub allows_continuation: bool,
    /// The first normal lanes after this one along the route.
    pub next: Vec<LaneIndex>,
}

/// Where a controlled vehicle must be after this step (centre pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlCommand {
    pub handle: VehicleHandle,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub length: f64,
    /// A lane of the edge the vehicle is on and where on it (SUMO's lane
    /// position, m) its front starts the step: then SUMO moves it there and it
    /// drives `speed` through the step (no map matching of the pose; SUMO keeps
    /// the lateral offset it had on the lane). Otherwise the pose.
    pub on_lane: Option<(LaneIndex, f64)>,
    /// Otherwise, the lane the pose is on as the caller locates it: SUMO's
    /// map matching prefers it (it weighs a lane named in moveToXY above
    /// distance and angle), so that SUMO does not put a car on a ramp that
    /// passes close by for a step, nor onto its route.
    pub lane_hint: Option<LaneIndex>,
}

/// A command SUMO refused (for example: no lane within reach of the pose).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlFailure {
    pub handle: VehicleHandle,
    pub message: String,
}

/// How to start SUMO on a config.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    pub config: PathBuf,
    /// Any u64; SUMO gets `seed::sumo(seed)`, a number in its 31-bit range.
    pub seed: Option<u64>,
    /// Extra command-line options passed to SUMO as they are.
    pub extra_args: Vec<String>,
    /// Silence SUMO's duration statistics at the end.
    pub quiet: bool,
    /// Show SUMO's warnings, and the errors it prints while it steps, on the
    /// terminal as they come (both are in the log either way).
    pub live_warnings: bool,
    /// Run inside sumo-gui (in process) instead of headless.
    pub gui: Option<GuiLaunch>,
}

/// How to open sumo-gui.
#[derive(Debug, Clone, PartialEq)]
pub struct GuiLaunch {
    /// The sumo-gui program (see `find_sumo_gui`).
    pub binary: PathBuf,
    /// Window size, pixels. Always given (an abort was reported without it;
    /// the heap corruption seen here came from the argument count, which the
    /// shim makes even: see `sg_start_gui`).
    pub window: (u32, u32),
}

impl LaunchOptions {
    pub fn new(config: impl Into<PathBuf>) -> Self {
        LaunchOptions { config: config.into(), seed: None, extra_args: Vec::new(), quiet: false, live_warnings: false, gui: None }
    }
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }
    pub fn quiet(mut self, quiet: bool) -> Self {
        self.quiet = quiet;
        self
    }

    /// The full argument list. SUMO's collisions are warnings in its log, never resolved by
    /// teleporting or removing a vehicle, and a gap below minGap is not a
    /// collision: sumo-gail decides what a collision is (box overlap).
    /// Warnings go to the simulation's log file only: `--no-warnings` takes
    /// them off the terminal, and `--error-log`, set up after it, still
    /// receives them (errors go to stderr as well).
    fn args(&self, log: &Path) -> std::result::Result<Vec<String>, String> {
        // SUMO refuses an option given twice on its command line
        let user_sets = |names: &[&str]| self.extra_args.iter().any(|a| names.contains(&a.split('=').next().unwrap_or_default()));
        if user_sets(&["--error-log"]) {
            return Err("sumo-gail reads SUMO's warnings from its own --error-log: pass --sumo-log FILE to `run` to keep them instead".into());
        }
        let mut a: Vec<String> = vec![
            "-c".into(),
            self.config.display().to_string(),
            "--collision.action".into(),
            "warn".into(),
            "--collision.mingap-factor".into(),
            "0".into(),
            "--collision.check-junctions".into(),
            "true".into(),
            "--no-step-log".into(),
            "true".into(),
            "--error-log".into(),
            log.display().to_string(),
        ];
        if !self.live_warnings && !user_sets(&["--no-warnings", "-W"]) {
            a.push("--no-warnings".into());
            a.push("true".into());
        }
        if self.quiet {
            for arg in ["--duration-log.disable", "true", "--duration-log.statistics", "false"] {
                a.push(arg.into());
            }
        }
        if let Some(seed) = self.seed {
            a.push("--seed".into());
            a.push(crate::seed::sumo(seed).to_string());
        }
        if let Some(gui) = &self.gui {
            // (the shim adds --start: how depends on the count of all arguments)
            a.push("--window-size".into());
            a.push(format!("{},{}", gui.window.0, gui.window.1));
        }
        a.extend(self.extra_args.iter().cloned());
        Ok(a)
    }
}

static LIVE: AtomicBool = AtomicBool::new(false);
/// Numbers the temporary log files of this process.
static LOGS: AtomicUsize = AtomicUsize::new(0);

/// The live SUMO simulation of this process.
///
/// It must stay on the thread that opened it:
/// ```compile_fail
/// fn needs_send<T: Send>() {}
/// needs_send::<sumo_gail::sumo::Simulation>();
/// ```
/// ```compile_fail
/// fn needs_sync<T: Sync>() {}
/// needs_sync::<sumo_gail::sumo::Simulation>();
/// ```
pub struct Simulation {
    config: PathBuf,
    /// Running inside sumo-gui: never closed (see `close_inner`).
    gui: bool,
    /// Set when SUMO failed fatally: every later call returns `Closed`.
    broken: bool,
    /// Set once closed: closing again (Drop after `close`) does nothing.
    closed: bool,
    buffer: Vec<ffi::sg_vehicle_state>,
    /// SUMO's log file (temporary: its text goes into the report at close).
    log: PathBuf,
    departures: report::Departures,
    /// Where a step's stderr goes (see `StepStderr`).
    step_stderr: Option<stderr_capture::StepStderr>,
    /// libsumo is global, single-threaded state: keep the handle on its thread.
    _not_send_sync: PhantomData<*const ()>,
}

fn last_error() -> String {
    // SAFETY: the shim returns a pointer to its own NUL-terminated string, valid until the next call.
    unsafe { CStr::from_ptr(ffi::sg_last_error()) }.to_string_lossy().into_owned()
}

/// The text of a C string the shim returned.
///
/// # Safety
/// `p` must be a non-null pointer to a NUL-terminated string the shim just
/// returned with `SG_OK` (it stays valid until the shim's next call).
unsafe fn copy_str(p: *const std::os::raw::c_char) -> String {
    // SAFETY: the caller guarantees a valid NUL-terminated string.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

impl Simulation {
    /// Loads a SUMO config in this process.
    pub fn open(options: &LaunchOptions) -> Result<Simulation> {
        if LIVE.swap(true, Ordering::SeqCst) {
            return Err(SumoError::AlreadyOpen);
        }
        match Self::load(options) {
            Ok(sim) => Ok(sim),
            Err(e) => {
                LIVE.store(false, Ordering::SeqCst);
                Err(e)
            }
        }
    }

    fn load(options: &LaunchOptions) -> Result<Simulation> {
        let config = options.config.clone();
        check_config_file(&config)?;
        let log = std::env::temp_dir().join(format!("sumo-gail-{}-{}.log", std::process::id(), LOGS.fetch_add(1, Ordering::SeqCst)));
        let all_args = options.args(&log).map_err(|message| SumoError::Load { path: config.clone(), message })?;
        let args: Vec<CString> = all_args
            .into_iter()
            .map(|a| CString::new(a).map_err(|_| SumoError::Load { path: config.clone(), message: "an argument contains a NUL byte".into() }))
            .collect::<Result<_>>()?;
        let ptrs: Vec<*const std::os::raw::c_char> = args.iter().map(|a| a.as_ptr()).collect();
        // SUMO prints why a load failed on stderr and throws a generic message
        // ("Process Error"); capturing stderr lets the error carry the reason.
        let gui_binary = match &options.gui {
            Some(gui) => Some(CString::new(gui.binary.as_os_str().as_encoded_bytes()).map_err(|_| SumoError::Load { path: config.clone(), message: "the sumo-gui path contains a NUL byte".into() })?),
            None => None,
        };
        let (status, logged) = stderr_capture::run(|| match &gui_binary {
            // SAFETY: both the program name and ptrs (ptrs.len() valid C strings) outlive the call.
            Some(binary) => unsafe { ffi::sg_start_gui(binary.as_ptr(), ptrs.as_ptr(), ptrs.len() as i32) },
            // SAFETY: as above.
            None => unsafe { ffi::sg_load(ptrs.as_ptr(), ptrs.len() as i32) },
        });
        if status != ffi::sg_status::SG_OK {
            let reasons = report::error_messages(&logged);
            let mut message = last_error();
            if !reasons.is_empty() {
                message = format!("{} ({message})", reasons.join("; "));
            } else if !logged.trim().is_empty() {
                // not in SUMO's "Error: ..." form: all of it, so that nothing is lost
                message = format!("{} ({message})", logged.trim());
            }
            // A failed load may leave libsumo half-initialised; closing is harmless either way.
            // SAFETY: plain call into the shim; it catches every exception.
            unsafe { ffi::sg_close() };
            let _ = std::fs::remove_file(&log);
            return Err(SumoError::Load { path: config, message });
        }
        let mut sim = Simulation {
            config,
            gui: options.gui.is_some(),
            broken: false,
            closed: false,
            buffer: Vec::new(),
            log,
            departures: report::Departures::default(),
            step_stderr: stderr_capture::StepStderr::new(options.live_warnings),
            _not_send_sync: PhantomData,
        };
        // the vehicles SUMO built while loading wait in its insertion queue
        let queued = sim.id_list("getPendingVehicles", ffi::sg_pending)?;
        sim.departures.record(queued.lines(), std::iter::empty());
        Ok(sim)
    }

    pub fn config(&self) -> &Path {
        &self.config
    }

    /// Closes the simulation and reports what SUMO did with the demand and
    /// what it said (its log is complete only once it is closed). On failure
    /// the handle comes back with the error, so the caller can retry or drop
    /// it (Drop tries once more, silently).
    pub fn close(mut self) -> std::result::Result<SumoReport, (Simulation, SumoError)> {
        let undeparted: Vec<String> = self.departures.undeparted().map(String::from).collect();
        let held: Vec<&String> = if self.broken { Vec::new() } else { undeparted.iter().filter(|id| self.holds(id)).collect() };
        match self.close_inner() {
            Ok(()) => {
                let log = std::fs::read(&self.log).map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default();
                let _ = std::fs::remove_file(&self.log);
                let departures = std::mem::take(&mut self.departures);
                let mut report = departures.report(&held.iter().map(|s| s.as_str()).collect(), &log);
                report.log = log;
                Ok(report)
            }
            Err(e) => Err((self, e)),
        }
    }

    /// Whether SUMO still holds a vehicle (on the road or waiting to depart).
    fn holds(&mut self, id: &str) -> bool {
        let Ok(c) = CString::new(id) else { return false };
        let mut known = 0;
        // SAFETY: a valid C string for the duration of the call; the shim catches every exception.
        let s = unsafe { ffi::sg_vehicle_known(c.as_ptr(), &mut known) };
        s == ffi::sg_status::SG_OK && known == 1
    }

    /// A newline-separated id list the shim returns.
    fn id_list(&mut self, call: &'static str, f: unsafe extern "C" fn(*mut *const std::os::raw::c_char) -> ffi::sg_status) -> Result<String> {
        self.ensure_open()?;
        let mut p = std::ptr::null();
        // SAFETY: the shim writes a pointer to its own string, valid until its next call.
        let s = unsafe { f(&mut p) };
        self.check(call, s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) })
    }

    /// Every vType id SUMO knows now.
    pub fn vtype_ids(&mut self) -> Result<Vec<String>> {
        Ok(self.id_list("VehicleType.getIDList", ffi::sg_vtype_ids)?.lines().map(String::from).collect())
    }

    /// Sets driver parameter `param` ("tau", "sigma", "speedFactor",
    /// "speedDev", "accel", "decel", "minGap") of vType `vtype` for the
    /// vehicles SUMO creates from it from now on.
    pub fn set_vtype_parameter(&mut self, vtype: &str, param: &str, value: f64) -> Result<()> {
        self.ensure_open()?;
        let call = "VehicleType.set";
        let (t, p) = match (CString::new(vtype), CString::new(param)) {
            (Ok(t), Ok(p)) => (t, p),
            _ => return Err(SumoError::Call { call, message: "NUL in a vType or parameter name".into() }),
        };
        // SAFETY: both C strings outlive the call; the shim catches every exception.
        let s = unsafe { ffi::sg_vtype_set(t.as_ptr(), p.as_ptr(), value) };
        self.check(call, s)
    }

    /// SUMO's version ("SUMO 1.15.0" on Debian bookworm).
    pub fn version(&mut self) -> Result<String> {
        self.ensure_open()?;
        let mut p = std::ptr::null();
        // SAFETY: the out-pointer points to a live local; the shim catches every exception.
        let s = unsafe { ffi::sg_version(&mut p) };
        self.check("getVersion", s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) })
    }

    /// Closes libsumo's simulation once; later calls (Drop after `close`) do nothing.
    fn close_inner(&mut self) -> Result<()> {
        if self.closed {
            return Ok(());
        }
        if self.gui {
            // libsumo's close in GUI mode aborted or hung in 5 of 6 tries: the
            // simulation is left loaded (so no other opens in this process),
            // and the process ends without closing it (`exit_without_closing`)
            self.closed = true;
            return Ok(());
        }
        // SAFETY: plain call into the shim; it catches every exception.
        let status = unsafe { ffi::sg_close() };
        if status != ffi::sg_status::SG_OK && !self.broken {
            return Err(SumoError::Call { call: "close", message: last_error() });
        }
        self.closed = true;
        LIVE.store(false, Ordering::SeqCst);
        Ok(())
    }

    fn check(&mut self, call: &'static str, status: ffi::sg_status) -> Result<()> {
        match status {
            ffi::sg_status::SG_OK => Ok(()),
            ffi::sg_status::SG_FATAL_ERROR => {
                self.broken = true;
                Err(SumoError::Fatal { call, message: last_error() })
            }
            _ => Err(SumoError::Call { call, message: last_error() }),
        }
    }

    fn ensure_open(&self) -> Result<()> {
        if self.broken {
            Err(SumoError::Closed)
        } else {
            Ok(())
        }
    }

    /// A SUMO option's value as SUMO holds it (e.g. "lateral-resolution").
    pub fn option(&mut self, name: &str) -> Result<String> {
        self.ensure_open()?;
        let c = CString::new(name).map_err(|_| SumoError::Call { call: "getOption", message: "NUL in option name".into() })?;
        let mut p = std::ptr::null();
        // SAFETY: the C string outlives the call and the out-pointer points to a live local; the shim catches every exception.
        let s = unsafe { ffi::sg_option(c.as_ptr(), &mut p) };
        self.check("getOption", s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) })
    }

    /// Advances SUMO by one of its own steps.
    pub fn step(&mut self) -> Result<()> {
        self.ensure_open()?;
        // SAFETY: plain call into the shim; it catches every exception.
        let step = || unsafe { ffi::sg_step() };
        let s = match &mut self.step_stderr {
            Some(muffle) => muffle.around(step),
            None => step(),
        };
        self.check("simulationStep", s)?;
        let (mut loaded, mut departed) = (std::ptr::null(), std::ptr::null());
        // SAFETY: the shim writes two pointers to its own strings, valid until its next call.
        let s = unsafe { ffi::sg_departures(&mut loaded, &mut departed) };
        self.check("getLoadedIDList / getDepartedIDList", s)?;
        // SAFETY: the shim returned SG_OK and two pointers to its own strings.
        let (loaded, departed) = unsafe { (copy_str(loaded), copy_str(departed)) };
        self.departures.record(loaded.lines(), departed.lines());
        Ok(())
    }

    fn get_f64(&mut self, call: &'static str, f: unsafe extern "C" fn(*mut f64) -> ffi::sg_status) -> Result<f64> {
        self.ensure_open()?;
        let mut v = 0.0;
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { f(&mut v) };
        self.check(call, s)?;
        Ok(v)
    }

    /// A vehicle's colour (RGBA) in the GUI.
    pub fn set_color(&mut self, handle: VehicleHandle, rgba: [u8; 4]) -> Result<()> {
        self.ensure_open()?;
        // SAFETY: plain call into the shim; it checks the handle and catches every exception.
        let s = unsafe { ffi::sg_set_color(handle.0, rgba[0], rgba[1], rgba[2], rgba[3]) };
        self.check("setColor", s)
    }

    /// The GUI's view follows this vehicle (GUI mode only).
    pub fn gui_track(&mut self, handle: VehicleHandle) -> Result<()> {
        self.ensure_gui("trackVehicle")?;
        // SAFETY: plain call into the shim; it checks the handle and catches every exception.
        let s = unsafe { ffi::sg_gui_track(handle.0) };
        self.check("trackVehicle", s)
    }

    /// The GUI's zoom, percent (GUI mode only).
    pub fn gui_zoom(&mut self, zoom: f64) -> Result<()> {
        self.ensure_gui("setZoom")?;
        // SAFETY: plain call into the shim; it catches every exception.
        let s = unsafe { ffi::sg_gui_zoom(zoom) };
        self.check("setZoom", s)
    }

    /// Asks sumo-gui for a PNG of its view, written at the end of the next step
    /// (GUI mode only); `size` None: the view's own.
    pub fn gui_screenshot(&mut self, file: &Path, size: Option<(u32, u32)>) -> Result<()> {
        self.ensure_gui("screenshot")?;
        let c = CString::new(file.as_os_str().as_encoded_bytes()).map_err(|_| SumoError::Call { call: "screenshot", message: "NUL in the file name".into() })?;
        let (w, h) = size.map_or((-1, -1), |(w, h)| (w as i32, h as i32));
        // SAFETY: the C string outlives the call; the shim catches every exception.
        let s = unsafe { ffi::sg_gui_screenshot(c.as_ptr(), w, h) };
        self.check("screenshot", s)
    }

    /// Whether this simulation runs inside sumo-gui.
    pub fn is_gui(&self) -> bool {
        self.gui
    }

    fn ensure_gui(&self, call: &'static str) -> Result<()> {
        self.ensure_open()?;
        if self.gui {
            Ok(())
        } else {
            Err(SumoError::Call { call, message: "SUMO runs without its GUI".into() })
        }
    }

    /// Simulated time, seconds.
    pub fn time(&mut self) -> Result<f64> {
        self.get_f64("getTime", ffi::sg_time)
    }

    /// SUMO's step length, seconds.
    pub fn step_length(&mut self) -> Result<f64> {
        self.get_f64("getDeltaT", ffi::sg_delta_t)
    }

    /// The config's end time (negative when it has none).
    pub fn end_time(&mut self) -> Result<f64> {
        self.get_f64("getEndTime", ffi::sg_end_time)
    }

    /// Vehicles in the network or still waiting to enter it.
    pub fn expected_vehicles(&mut self) -> Result<usize> {
        self.ensure_open()?;
        let mut n = 0;
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { ffi::sg_min_expected(&mut n) };
        self.check("getMinExpectedNumber", s)?;
        Ok(n.max(0) as usize)
    }

    /// Reads every vehicle in the network into `out` (cleared first), in one call.
    pub fn read_vehicles(&mut self, out: &mut Vec<VehicleRecord>) -> Result<()> {
        self.ensure_open()?;
        out.clear();
        loop {
            let mut n = 0;
            let cap = self.buffer.len() as i32;
            // SAFETY: the buffer holds as many elements as the capacity passed; the shim writes no more (it reports a larger need instead).
            let s = unsafe { ffi::sg_read_vehicles(self.buffer.as_mut_ptr(), cap, &mut n) };
            if s == ffi::sg_status::SG_BAD_ARGUMENT && n > cap {
                self.buffer.resize(n as usize + 64, ffi::sg_vehicle_state::default());
                continue;
            }
            self.check("read vehicles", s)?;
            out.extend(self.buffer[..n as usize].iter().map(record_from_raw));
            return Ok(());
        }
    }

    /// The SUMO id of a vehicle handle.
    pub fn vehicle_id(&mut self, handle: VehicleHandle) -> Result<String> {
        self.ensure_open()?;
        let mut p = std::ptr::null();
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { ffi::sg_vehicle_id(handle.0, &mut p) };
        self.check("vehicle id", s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) })
    }

    /// The handle of a vehicle in the network, by SUMO id.
    pub fn vehicle_handle(&mut self, id: &str) -> Result<VehicleHandle> {
        self.ensure_open()?;
        let c = CString::new(id).map_err(|_| SumoError::UnknownVehicle(id.into()))?;
        let mut h = -1;
        // SAFETY: the C string outlives the call and the out-pointer points to a live local; the shim catches every exception.
        let s = unsafe { ffi::sg_vehicle_handle(c.as_ptr(), &mut h) };
        match s {
            ffi::sg_status::SG_OK => Ok(VehicleHandle(h)),
            ffi::sg_status::SG_TRACI_ERROR => Err(SumoError::UnknownVehicle(id.into())),
            other => self.check("vehicle handle", other).map(|_| VehicleHandle(h)),
        }
    }

    /// The handle a vehicle id has, or will have when SUMO holds a vehicle of
    /// that id, whether or not it holds one now: a stable key for a vehicle
    /// that goes in and out of SUMO (see `Environment::place`).
    pub fn vehicle_key(&mut self, id: &str) -> Result<VehicleHandle> {
        self.ensure_open()?;
        let c = CString::new(id).map_err(|_| SumoError::UnknownVehicle(id.into()))?;
        let mut h = -1;
        // SAFETY: the C string outlives the call and the out-pointer points to a live local; the shim catches every exception.
        let s = unsafe { ffi::sg_vehicle_key(c.as_ptr(), &mut h) };
        self.check("vehicle key", s).map(|_| VehicleHandle(h))
    }

    fn vehicle_call(&mut self, call: &'static str, handle: VehicleHandle, f: unsafe extern "C" fn(i32) -> ffi::sg_status) -> Result<()> {
        self.ensure_open()?;
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { f(handle.0) };
        self.check(call, s)
    }

    /// Switches SUMO's own speed and lane-change control off for a vehicle.
    pub fn take_over(&mut self, handle: VehicleHandle) -> Result<()> {
        self.vehicle_call("take over (setSpeedMode / setLaneChangeMode)", handle, ffi::sg_take_over)
    }

    /// Gives a vehicle back to SUMO's driver models.
    pub fn release(&mut self, handle: VehicleHandle) -> Result<()> {
        self.vehicle_call("release", handle, ffi::sg_release)
    }

    /// Removes a vehicle from the simulation (it does not count as dropped by SUMO).
    pub fn remove(&mut self, handle: VehicleHandle) -> Result<()> {
        self.vehicle_call("remove", handle, ffi::sg_remove)?;
        if let Ok(id) = self.vehicle_id(handle) {
            self.departures.forget(&id);
        }
        Ok(())
    }

    /// Adds a vehicle with its own length, width and SUMO vClass on `route`,
    /// departing now. `depart: None` leaves it for the next `control` to place
    /// (a replayed log); `Some((lane index, front position))` lets SUMO insert
    /// and drive it.
    pub fn add_vehicle(&mut self, id: &str, route: &[String], shape: (f64, f64), vclass: &str, depart: Option<(usize, f64)>, speed: f64) -> Result<VehicleHandle> {
        self.ensure_open()?;
        let bad = |what: &str| SumoError::Call { call: "add vehicle", message: format!("{what} contains a NUL byte") };
        let cid = CString::new(id).map_err(|_| bad("id"))?;
        let cclass = CString::new(vclass).map_err(|_| bad("vClass"))?;
        let edges: Vec<CString> = route.iter().map(|e| CString::new(e.as_str()).map_err(|_| bad("an edge id"))).collect::<Result<_>>()?;
        let ptrs: Vec<*const std::os::raw::c_char> = edges.iter().map(|e| e.as_ptr()).collect();
        let (lane, pos) = depart.map_or((-1, -1.0), |(l, p)| (l as i32, p));
        let mut h = -1;
        // SAFETY: the C strings and the pointer array outlive the call, the out-pointer points to a live local; the shim copies what it keeps.
        let s = unsafe { ffi::sg_add_vehicle(cid.as_ptr(), ptrs.as_ptr(), ptrs.len() as i32, shape.0, shape.1, cclass.as_ptr(), lane, pos, speed, &mut h) };
        self.check("add vehicle", s)?;
        Ok(VehicleHandle(h))
    }

    /// The edges of a vehicle's route.
    pub fn route(&mut self, handle: VehicleHandle) -> Result<Vec<String>> {
        self.ensure_open()?;
        let mut p = std::ptr::null();
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { ffi::sg_vehicle_route(handle.0, &mut p) };
        self.check("getRoute", s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) }.lines().map(String::from).collect())
    }

    /// The hardest the vehicle can brake, m/s², positive: its vType's
    /// `emergencyDecel` (SUMO's default 9).
    pub fn emergency_decel(&mut self, handle: VehicleHandle) -> Result<f64> {
        self.ensure_open()?;
        let mut decel = 0.0;
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { ffi::sg_vehicle_emergency_decel(handle.0, &mut decel) };
        self.check("getEmergencyDecel", s)?;
        Ok(decel)
    }

    /// Routes a vehicle from where it is to edge `target` (SUMO's router).
    pub fn change_target(&mut self, handle: VehicleHandle, target: &str) -> Result<()> {
        self.ensure_open()?;
        let c = CString::new(target).map_err(|_| SumoError::Call { call: "changeTarget", message: "NUL in an edge id".into() })?;
        // SAFETY: the C string outlives the call; the shim catches every exception.
        let s = unsafe { ffi::sg_change_target(handle.0, c.as_ptr()) };
        self.check("changeTarget", s)
    }

    /// The lanes of the vehicle's current edge as its route sees them.
    pub fn best_lanes(&mut self, handle: VehicleHandle) -> Result<Vec<BestLane>> {
        self.ensure_open()?;
        let mut buf = vec![ffi::sg_best_lane::default(); 8];
        loop {
            let mut n = 0;
            // SAFETY: the buffer holds as many elements as the capacity passed; the shim writes no more (it reports a larger need instead).
            let s = unsafe { ffi::sg_best_lanes(handle.0, buf.as_mut_ptr(), buf.len() as i32, &mut n) };
            if s == ffi::sg_status::SG_BAD_ARGUMENT && n as usize > buf.len() {
                buf.resize(n as usize, ffi::sg_best_lane::default());
                continue;
            }
            self.check("getBestLanes", s)?;
            return Ok(buf[..n as usize]
                .iter()
                .filter(|b| b.lane >= 0)
                .map(|b| BestLane {
                    lane: b.lane as usize,
                    length: b.length,
                    offset: b.offset,
                    allows_continuation: b.allows_continuation != 0,
                    next: b.next[..b.n_next.clamp(0, b.next.len() as i32) as usize].iter().map(|&l| l as usize).collect(),
                })
                .collect());
        }
    }

    /// Replaces a vehicle's route; it must start with the edge the vehicle is on.
    pub fn set_route(&mut self, handle: VehicleHandle, route: &[String]) -> Result<()> {
        self.ensure_open()?;
        let edges: Vec<CString> = route
            .iter()
            .map(|e| CString::new(e.as_str()).map_err(|_| SumoError::Call { call: "setRoute", message: "an edge id contains a NUL byte".into() }))
            .collect::<Result<_>>()?;
        let ptrs: Vec<*const std::os::raw::c_char> = edges.iter().map(|e| e.as_ptr()).collect();
        // SAFETY: the C strings and the pointer array outlive the call, the out-pointer points to a live local; the shim copies what it keeps.
        let s = unsafe { ffi::sg_set_route(handle.0, ptrs.as_ptr(), ptrs.len() as i32) };
        self.check("setRoute", s)
    }

    /// Moves controlled vehicles to their new poses (moveToXY, keepRoute 2) and
    /// speeds. Every command is tried; the ones SUMO refused come back.
    pub fn control(&mut self, commands: &[ControlCommand]) -> Result<Vec<ControlFailure>> {
        self.ensure_open()?;
        let n = commands.len();
        let mut handles = Vec::with_capacity(n);
        let (mut xs, mut ys, mut angles, mut speeds) =
            (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut lanes, mut lane_pos) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for c in commands {
            let (fx, fy) = front_from_centre(c.x, c.y, c.heading, c.length);
            handles.push(c.handle.0);
            xs.push(fx);
            ys.push(fy);
            angles.push(sumo_angle_from_heading(c.heading));
            speeds.push(c.speed.max(0.0));
            let (lane, pos) = c.on_lane.map_or((c.lane_hint.map_or(-1, |l| l as i32), -1.0), |(l, p)| (l as i32, p));
            lanes.push(lane);
            lane_pos.push(pos);
        }
        let mut failed = vec![0u8; n];
        let mut n_failed = 0;
        // SAFETY: every array holds n elements (or the lane-info out-pointers point to live locals); the shim catches every exception.
        let s = unsafe {
            ffi::sg_control(
                handles.as_ptr(),
                xs.as_ptr(),
                ys.as_ptr(),
                angles.as_ptr(),
                speeds.as_ptr(),
                lanes.as_ptr(),
                lane_pos.as_ptr(),
                n as i32,
                failed.as_mut_ptr(),
                &mut n_failed,
            )
        };
        self.check("moveToXY / setSpeed", s)?;
        Ok(failed
            .iter()
            .enumerate()
            .filter(|(_, f)| **f != 0)
            // SAFETY: an index the shim just reported as failed; it returns its own string (empty, never null, otherwise).
            .map(|(i, _)| ControlFailure { handle: commands[i].handle, message: unsafe { copy_str(ffi::sg_control_error(i as i32)) } })
            .collect())
    }

    /// Every lane of the network (internal junction lanes included), indexed by `LaneIndex`.
    pub fn lanes(&mut self) -> Result<Vec<LaneRecord>> {
        self.ensure_open()?;
        // SAFETY: plain call into the shim, no arguments.
        let count = unsafe { ffi::sg_lane_count() }.max(0) as usize;
        let mut lanes = Vec::with_capacity(count);
        let mut succ = vec![0i32; 64];
        for i in 0..count as i32 {
            let mut p = std::ptr::null();
            // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
            let s = unsafe { ffi::sg_lane_id(i, &mut p) };
            self.check("lane id", s)?;
            // SAFETY: the shim returned SG_OK and a pointer to its own string.
            let id = unsafe { copy_str(p) };
            let (mut edge, mut index, mut internal, mut urban, mut points) = (0, 0, 0, 0, 0);
            let (mut width, mut length, mut max_speed) = (0.0, 0.0, 0.0);
            // SAFETY: every array holds n elements (or the lane-info out-pointers point to live locals); the shim catches every exception.
            let s = unsafe {
                ffi::sg_lane_info(i, &mut edge, &mut index, &mut width, &mut length, &mut max_speed, &mut internal, &mut urban, &mut points)
            };
            self.check("lane info", s)?;
            let mut xy = vec![0.0; 2 * points.max(0) as usize];
            // SAFETY: the buffer holds as many elements as the capacity passed; the shim writes no more (it reports a larger need instead).
            let s = unsafe { ffi::sg_lane_shape(i, xy.as_mut_ptr(), points) };
            self.check("lane shape", s)?;
            let mut n = 0;
            // SAFETY: the buffer holds as many elements as the capacity passed; the shim writes no more (it reports a larger need instead).
            let s = unsafe { ffi::sg_lane_successors(i, succ.as_mut_ptr(), succ.len() as i32, &mut n) };
            if s == ffi::sg_status::SG_BAD_ARGUMENT && n as usize > succ.len() {
                succ.resize(n as usize, 0);
                // SAFETY: the buffer holds as many elements as the capacity passed; the shim writes no more (it reports a larger need instead).
                let s = unsafe { ffi::sg_lane_successors(i, succ.as_mut_ptr(), succ.len() as i32, &mut n) };
                self.check("lane successors", s)?;
            } else {
                self.check("lane successors", s)?;
            }
            let mut ep = std::ptr::null();
            // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
            let s = unsafe { ffi::sg_edge_id(edge, &mut ep) };
            self.check("edge id", s)?;
            lanes.push(LaneRecord {
                id,
                // SAFETY: the shim returned SG_OK and a pointer to its own string.
                edge: unsafe { copy_str(ep) },
                index_in_edge: index.max(0) as usize,
                width,
                length,
                max_speed,
                internal: internal != 0,
                urban: urban != 0,
                shape: xy.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
                successors: succ[..n as usize].iter().map(|&l| l as usize).collect(),
            });
        }
        Ok(lanes)
    }

    /// The index of a lane by SUMO id.
    pub fn lane_index(&mut self, id: &str) -> Result<LaneIndex> {
        self.ensure_open()?;
        let c = CString::new(id).map_err(|_| SumoError::UnknownLane(id.into()))?;
        let mut i = -1;
        // SAFETY: the C string outlives the call and the out-pointer points to a live local; the shim catches every exception.
        match unsafe { ffi::sg_lane_index_of(c.as_ptr(), &mut i) } {
            ffi::sg_status::SG_OK => Ok(i as usize),
            _ => Err(SumoError::UnknownLane(id.into())),
        }
    }

    /// Name of a vehicle class index found in a `VehicleRecord`.
    pub fn vclass_name(&mut self, vclass: usize) -> Result<String> {
        self.name_of("vehicle class", vclass, ffi::sg_vclass_name)
    }

    /// Name of a vehicle type index found in a `VehicleRecord`.
    pub fn vtype_name(&mut self, vtype: usize) -> Result<String> {
        self.name_of("vehicle type", vtype, ffi::sg_vtype_name)
    }

    fn name_of(
        &mut self,
        call: &'static str,
        i: usize,
        f: unsafe extern "C" fn(i32, *mut *const std::os::raw::c_char) -> ffi::sg_status,
    ) -> Result<String> {
        self.ensure_open()?;
        let mut p = std::ptr::null();
        // SAFETY: the shim writes only through the out-pointer, which points to a live local; it catches every exception.
        let s = unsafe { f(i as i32, &mut p) };
        self.check(call, s)?;
        // SAFETY: the shim returned SG_OK and a pointer to its own string.
        Ok(unsafe { copy_str(p) })
    }
}

/// Refuses, with a message that says what to pass, what is not a SUMO
/// config: a folder, a missing file, or another SUMO file (a network, routes).
fn check_config_file(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(SumoError::NotAConfig { path: path.into(), message: "it is a folder; pass the .sumocfg file in it".into() });
    }
    if !path.is_file() {
        return Err(SumoError::ConfigMissing(path.into()));
    }
    let mut head = vec![0u8; 4096];
    let n = std::fs::File::open(path).and_then(|mut f| std::io::Read::read(&mut f, &mut head)).unwrap_or(0);
    let text = String::from_utf8_lossy(&head[..n]);
    let what = match root_element(&text).as_deref() {
        Some("net") => "it is a SUMO network (.net.xml)",
        Some("routes") => "it is a SUMO route file (.rou.xml)",
        Some("additional") => "it is a SUMO additional file (.add.xml)",
        _ => return Ok(()),
    };
    Err(SumoError::NotAConfig {
        path: path.into(),
        message: format!(
            "{what}. Pass the .sumocfg that names the network and its route files, or write one: \
             <configuration><input><net-file value=\"NET.net.xml\"/><route-files value=\"ROUTES.rou.xml\"/></input></configuration>"
        ),
    })
}

/// The name of the first element of an XML text (after the declaration and comments).
fn root_element(text: &str) -> Option<String> {
    let mut rest = text;
    loop {
        let start = rest.find('<')?;
        rest = &rest[start..];
        if let Some(after) = rest.strip_prefix("<!--") {
            rest = &after[after.find("-->")? + 3..];
        } else if rest.starts_with("<?") || rest.starts_with("<!") {
            rest = &rest[rest.find('>')? + 1..];
        } else {
            let name: String = rest[1..].chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-' || *c == ':').collect();
            return Some(name);
        }
    }
}

impl Drop for Simulation {
    fn drop(&mut self) {
        if !self.closed {
            let _ = self.close_inner();
            // the handle is gone either way: a new simulation may open
            LIVE.store(false, Ordering::SeqCst);
        }
        let _ = std::fs::remove_file(&self.log);
    }
}

#[cfg(test)]
mod tests {
    use super::root_element;

    #[test]
    fn the_root_element_tells_a_network_from_a_config() {
        let net = "<?xml version=\"1.0\"?>\n<!-- generated on ... <net> -->\n<net version=\"1.9\">";
        assert_eq!(root_element(net).as_deref(), Some("net"));
        assert_eq!(root_element("<configuration>").as_deref(), Some("configuration"));
        assert_eq!(root_element("<!DOCTYPE x><sumoConfiguration/>").as_deref(), Some("sumoConfiguration"));
        assert_eq!(root_element("no xml here"), None);
    }
}

/// SUMO's signal bits (VEH_SIGNAL_BLINKER_RIGHT = 1, _LEFT = 2; both at
/// once are the hazard lights, no lane change) as a lane-change direction.
fn blinker_from_sumo_signals(bits: i32) -> i8 {
    match bits & 3 {
        1 => -1,
        2 => 1,
        _ => 0,
    }
}

fn record_from_raw(s: &ffi::sg_vehicle_state) -> VehicleRecord {
    let heading = heading_from_sumo_angle(s.angle_deg);
    let (x, y) = centre_from_front(s.x, s.y, heading, s.length);
    VehicleRecord {
        handle: VehicleHandle(s.handle),
        lane: (s.lane >= 0).then_some(s.lane as usize),
        vclass: s.vclass.max(0) as usize,
        vtype: s.vtype.max(0) as usize,
        x,
        y,
        heading,
        speed: s.speed,
        accel: s.accel,
        length: s.length,
        width: s.width,
        lane_pos: s.lane_pos,
        lateral: s.lateral,
        blinker: blinker_from_sumo_signals(s.signals),
    }
}
