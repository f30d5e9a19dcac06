//! Helpers shared by the integration tests (all against the real SUMO).
#![allow(dead_code)]
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// libsumo holds one simulation per process: tests that open one take this
/// lock, so they also pass under plain `cargo test` (threads), not only nextest.
pub fn sumo_lock() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn synthetic_config() -> PathBuf {
    repo().join("sumo_nets/synthetic/synthetic.sumocfg")
}

/// A fresh directory under the target dir for one test's files.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = repo().join("target/test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating a scratch dir");
    dir
}

/// A copy of the synthetic scenario's config with another step length, in `dir`.
pub fn synthetic_config_with_step(dir: &Path, step: f64) -> PathBuf {
    let net = repo().join("sumo_nets/synthetic/synthetic.net.xml");
    let routes = repo().join("sumo_nets/synthetic/synthetic.rou.xml");
    let path = dir.join(format!("step_{step}.sumocfg"));
    std::fs::write(
        &path,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<configuration>
    <input>
        <net-file value="{}"/>
        <route-files value="{}"/>
    </input>
    <time>
        <begin value="0"/>
        <end value="300"/>
        <step-length value="{step}"/>
    </time>
</configuration>
"#,
            net.display(),
            routes.display()
        ),
    )
    .expect("writing a config");
    path
}
