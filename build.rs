//! Builds the C++ shim over libsumo and generates its Rust bindings.
//!
//! Overrides (for a SUMO that is not Debian's):
//!   SUMO_INCLUDE_DIR  directory holding libsumo/libsumo.h  (default /usr/include)
//!   SUMO_LIB_DIR      directory holding libsumocpp.so       (default /usr/lib/x86_64-linux-gnu)
use std::env;
use std::path::{Path, PathBuf};

const SHIM_HEADER: &str = "src/ffi/sumo_shim.h";
const SHIM_SOURCE: &str = "src/ffi/sumo_shim.cpp";

fn main() {
    println!("cargo:rerun-if-changed={SHIM_HEADER}");
    println!("cargo:rerun-if-changed={SHIM_SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SUMO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=SUMO_LIB_DIR");

    let include_dir = PathBuf::from(env::var("SUMO_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into()));
    let lib_dir = PathBuf::from(
        env::var("SUMO_LIB_DIR").unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".into()),
    );

    let header = include_dir.join("libsumo/libsumo.h");
    if !header.exists() {
        fail(&format!(
            "libsumo's C++ headers were not found at {}.\n\
             On Debian/Ubuntu install them with:  apt-get install sumo sumo-tools libclang-dev\n\
             (the `sumo` package ships /usr/include/libsumo and libsumocpp.so).\n\
             For a SUMO built elsewhere set SUMO_INCLUDE_DIR (the folder that contains libsumo/) \
             and SUMO_LIB_DIR (the folder that contains libsumocpp.so).",
            header.display()
        ));
    }
    if !has_library(&lib_dir, "libsumocpp.so") {
        fail(&format!(
            "libsumocpp.so was not found in {}.\n\
             On Debian/Ubuntu: apt-get install sumo. Otherwise set SUMO_LIB_DIR.",
            lib_dir.display()
        ));
    }

    cc::Build::new()
        .cpp(true)
        .std("c++17")
        .file(SHIM_SOURCE)
        .include(&include_dir)
        .include("src/ffi")
        .flag_if_supported("-Wno-unused-parameter")
        .flag_if_supported("-Wno-deprecated-copy")
        .compile("sumo_shim");

    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=sumocpp");
    println!("cargo:rustc-link-lib=dylib=stdc++");

    let bindings = bindgen::Builder::default()
        .header(SHIM_HEADER)
        .allowlist_function("sg_.*")
        .allowlist_type("sg_.*")
        .rustified_enum("sg_status")
        .derive_default(true)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen could not read {SHIM_HEADER}: {e}\n\
                 bindgen needs libclang: apt-get install libclang-dev"
            ))
        });
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("sumo_shim_bindings.rs"))
        .expect("writing bindings into OUT_DIR");
}

fn has_library(dir: &Path, name: &str) -> bool {
    dir.join(name).exists()
}

fn fail(message: &str) -> ! {
    eprintln!("\nsumo-gail build error:\n{message}\n");
    std::process::exit(1);
}
