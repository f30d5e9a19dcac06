//! Random highway scenarios (`sumo-gail nets random`): a layout drawn from a
//! seed (`layout`: sections and the elements between them), written as
//! SUMO's plain XML (`plain`) and built by netconvert, with a demand
//! (`demand`) and a .sumocfg of a random step length. They are the roads
//! nobody here tuned on: the drivers are judged on them.
pub mod demand;
pub mod layout;
pub mod plain;

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use demand::DemandLevel;
use layout::Layout;

#[derive(Debug, thiserror::Error)]
pub enum NetsError {
    #[error("'{file}': {message}")]
    Io { file: PathBuf, message: String },
    #[error("netconvert on '{file}': {message}")]
    Netconvert { file: PathBuf, message: String },
}

/// The step lengths a generated .sumocfg may ask for (the run steps at 0.1 s).
const STEP_LENGTHS: [f64; 6] = [0.05, 0.1, 0.2, 0.25, 0.5, 1.0];

/// What one generated scenario is, for its summary.json.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Generated {
    pub seed: u64,
    pub sumocfg: PathBuf,
    pub length_m: f64,
    pub elements: Vec<&'static str>,
    pub internal_links: bool,
    pub step_length: f64,
    pub demand: demand::DemandSummary,
}

/// Writes scenario `seed` at `level` into `dir` (`random-SEED.*`) and builds
/// its network with netconvert.
pub fn generate(seed: u64, level: DemandLevel, dir: &Path) -> Result<Generated, NetsError> {
    let layout = Layout::random(seed);
    let xml = plain::plain(&layout);
    let (routes, demand) = demand::routes(&layout, &xml.ramps, level, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::derive(seed, 0xcf9));
    let internal_links = rng.gen_bool(0.7);
    let step_length = STEP_LENGTHS[rng.gen_range(0..STEP_LENGTHS.len())];
    let name = format!("random-{seed}");
    std::fs::create_dir_all(dir).map_err(|e| NetsError::Io { file: dir.to_path_buf(), message: e.to_string() })?;
    let file = |ext: &str| dir.join(format!("{name}.{ext}"));
    let write = |ext: &str, text: &str| crate::output::write(&file(ext), text.as_bytes()).map_err(|e| NetsError::Io { file: file(ext), message: e.to_string() });
    write("nod.xml", &xml.nodes)?;
    write("edg.xml", &xml.edges)?;
    write("con.xml", &xml.connections)?;
    write("rou.xml", &routes)?;
    write("netccfg", &netccfg(&name, internal_links))?;
    write("sumocfg", &sumocfg(&name, step_length, seed))?;
    netconvert(&file("netccfg"))?;
    let mut elements: Vec<&'static str> = layout.sections.iter().map(|s| s.element.name()).filter(|n| *n != "plain").collect();
    elements.sort_unstable();
    elements.dedup();
    Ok(Generated { seed, sumocfg: file("sumocfg"), length_m: layout.sections.iter().map(|s| s.length).sum(), elements, internal_links, step_length, demand })
}

fn netccfg(name: &str, internal_links: bool) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- made by sumo-gail nets random -->\n<configuration>\n    <input>\n        <node-files value=\"{name}.nod.xml\"/>\n        <edge-files value=\"{name}.edg.xml\"/>\n        <connection-files value=\"{name}.con.xml\"/>\n    </input>\n    <output>\n        <output-file value=\"{name}.net.xml\"/>\n    </output>\n    <processing>\n        <no-turnarounds value=\"true\"/>\n        <geometry.min-radius.fix value=\"false\"/>\n        <no-internal-links value=\"{}\"/>\n    </processing>\n    <report>\n        <no-warnings value=\"true\"/>\n    </report>\n</configuration>\n",
        !internal_links
    )
}

fn sumocfg(name: &str, step_length: f64, seed: u64) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- made by sumo-gail nets random -->\n<configuration>\n    <input>\n        <net-file value=\"{name}.net.xml\"/>\n        <route-files value=\"{name}.rou.xml\"/>\n    </input>\n    <time>\n        <begin value=\"0\"/>\n        <end value=\"3600\"/>\n        <step-length value=\"{step_length}\"/>\n    </time>\n    <random_number>\n        <seed value=\"{}\"/>\n    </random_number>\n</configuration>\n",
        seed % 1_000_000
    )
}

/// Runs netconvert on a .netccfg in its folder; its messages are the error.
fn netconvert(netccfg: &Path) -> Result<(), NetsError> {
    let dir = netccfg.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let out = std::process::Command::new("netconvert")
        .current_dir(dir)
        .arg("-c")
        .arg(netccfg.file_name().expect("a file"))
        .output()
        .map_err(|e| NetsError::Netconvert { file: netccfg.to_path_buf(), message: format!("cannot run netconvert ({e}): apt-get install sumo") })?;
    if !out.status.success() {
        let said = String::from_utf8_lossy(&out.stderr);
        return Err(NetsError::Netconvert { file: netccfg.to_path_buf(), message: said.lines().filter(|l| !l.trim().is_empty()).take(5).collect::<Vec<_>>().join(" | ") });
    }
    Ok(())
}
