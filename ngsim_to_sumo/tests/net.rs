//! `ngsim_to_sumo net` regenerates the committed plain-XML sources of the US-101 network.
use std::path::PathBuf;
use std::process::Command;

#[test]
fn net_sources_regenerate_identically() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = repo.join("target/test-scratch/us101_plain_xml");
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_ngsim_to_sumo"))
        .args(["net", "--geometry"])
        .arg(repo.join("sumo_nets/us101/geometry"))
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    for name in ["us101.nod.xml", "us101.edg.xml", "us101.con.xml", "us101.netccfg"] {
        let committed = std::fs::read_to_string(repo.join("sumo_nets/us101").join(name)).unwrap();
        let fresh = std::fs::read_to_string(out.join(name)).unwrap();
        assert_eq!(committed, fresh, "{name} is stale: run `make nets`");
    }
}
