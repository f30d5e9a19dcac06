//! The committed networks are what their committed netconvert commands make.
mod common;

use std::process::Command;

use common::{repo, scratch_dir};

/// The net file without netconvert's header comment (it carries the date and paths).
fn body(text: &str) -> String {
    let end = text.find("-->").map(|i| i + 3).unwrap_or(0);
    text[end..].to_string()
}

#[test]
fn committed_nets_regenerate_identically() {
    for (folder, cfg, net) in [
        ("synthetic", "synthetic.netccfg", "synthetic.net.xml"),
        ("us101_like", "us101_like.netccfg", "us101_like.net.xml"),
        ("us101", "us101.netccfg", "us101.net.xml"),
        ("highway_cases", "merge_end.netccfg", "merge_end.net.xml"),
        ("highway_cases", "offramp.netccfg", "offramp.net.xml"),
        ("highway_cases", "cloverleaf.netccfg", "cloverleaf.net.xml"),
        ("highway_cases", "lane_drop.netccfg", "lane_drop.net.xml"),
        ("oval", "oval.netccfg", "oval.net.xml"),
        ("urban_grid", "urban_grid.netgcfg", "urban_grid.net.xml"),
    ] {
        let src = repo().join("sumo_nets").join(folder);
        let out = scratch_dir(&format!("net_{folder}_{cfg}")).join(net);
        let tool = if cfg.ends_with(".netgcfg") { "netgenerate" } else { "netconvert" };
        let status = Command::new(tool)
            .current_dir(&src)
            .env("SUMO_HOME", "/usr/share/sumo")
            .args(["-c", cfg, "--output-file"])
            .arg(&out)
            .output()
            .expect("netconvert runs (apt-get install sumo)");
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
        let committed = std::fs::read_to_string(src.join(net)).unwrap();
        let fresh = std::fs::read_to_string(&out).unwrap();
        assert_eq!(body(&committed), body(&fresh), "{folder}/{net} is stale: run `make nets`");
    }
}
