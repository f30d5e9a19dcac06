//! Golden digests: the commands of tests/golden/cases.toml, run in order in
//! one folder, must give outputs with the SHA-256 digests of
//! tests/golden/SHA256SUMS, recorded on one machine: the same seed gives the
//! same bits on every x86-64 machine (`make check-golden` runs just this).
//! `GOLDEN_RECORD=1` (`make record-golden`) writes SHA256SUMS from this
//! machine's outputs instead.
mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{repo, scratch};

#[derive(serde::Deserialize)]
struct Cases {
    case: Vec<Case>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    tool: String,
    args: Vec<String>,
    outputs: Vec<String>,
}

fn tool_path(tool: &str) -> PathBuf {
    let converter = Path::new(env!("CARGO_BIN_EXE_ngsim_to_sumo"));
    match tool {
        "ngsim_to_sumo" => converter.to_path_buf(),
        "sumo-gail" => converter.with_file_name("sumo-gail"),
        other => panic!("cases.toml: unknown tool '{other}'"),
    }
}

/// SHA256SUMS as `sha256sum` writes it: "HEX  FILE" per line.
fn read_sums(path: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines().filter(|l| !l.trim().is_empty()).map(|l| {
        let (hash, file) = l.split_once("  ").unwrap_or_else(|| panic!("{}: the line '{l}' is not 'HEX  FILE'", path.display()));
        (file.to_string(), hash.to_string())
    }).collect()
}

#[test]
fn the_golden_commands_give_the_recorded_digests() {
    check_golden("golden", &[], std::env::var_os("GOLDEN_RECORD").is_some());
}

/// The learned drivers' SSE2 kernel, what a processor without AVX2 runs,
/// gives the same digests.
#[test]
fn without_avx2_the_golden_commands_give_the_same_digests() {
    if std::env::var_os("GOLDEN_RECORD").is_none() {
        check_golden("golden_no_avx2", &[("SUMO_GAIL_NO_AVX2", "1")], false);
    }
}

/// Runs every case in the scratch folder `name` with `env` set; records
/// SHA256SUMS (`record`) or compares with it.
fn check_golden(name: &str, env: &[(&str, &str)], record: bool) {
    let dir = repo().join("tests/golden");
    let cases: Cases = toml::from_str(&std::fs::read_to_string(dir.join("cases.toml")).unwrap()).expect("tests/golden/cases.toml");
    let work = scratch(name);
    let sumo_gail = tool_path("sumo-gail");
    assert!(sumo_gail.is_file(), "the workspace builds sumo-gail beside ngsim_to_sumo: {}", sumo_gail.display());
    let mut got = BTreeMap::new();
    for case in &cases.case {
        let args: Vec<String> = case.args.iter().map(|a| a.replace("{work}", work.to_str().unwrap())).collect();
        let out = Command::new(tool_path(&case.tool)).current_dir(repo()).args(&args).envs(env.iter().copied()).output().unwrap();
        assert!(out.status.success(), "{}: {} {}\n{}{}", case.name, case.tool, args.join(" "), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        for file in &case.outputs {
            let bytes = std::fs::read(work.join(file)).unwrap_or_else(|e| panic!("{}: its output {file}: {e}", case.name));
            got.insert(file.clone(), sumo_gail::sweep::results::sha256_hex(&bytes));
        }
    }
    let sums = dir.join("SHA256SUMS");
    if record {
        let text: String = got.iter().map(|(file, hash)| format!("{hash}  {file}\n")).collect();
        sumo_gail::output::write(&sums, text.as_bytes()).unwrap();
        eprintln!("recorded {} digests in {}", got.len(), sums.display());
        return;
    }
    let want = read_sums(&sums);
    let differ: Vec<String> = got.iter().filter(|(f, h)| want.get(*f) != Some(h)).map(|(f, h)| format!("{f}: {h}, recorded {}", want.get(f).map_or("nothing", String::as_str))).collect();
    assert!(differ.is_empty(), "outputs whose digests are not the recorded ones (their files are in {}):\n{}", work.display(), differ.join("\n"));
    assert_eq!(want.len(), got.len(), "SHA256SUMS lists files no case writes: {:?}", want.keys().filter(|k| !got.contains_key(*k)).collect::<Vec<_>>());
}
