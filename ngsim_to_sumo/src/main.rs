//! `ngsim_to_sumo`: placeholder until the NGSIM pipeline issue lands.
fn main() {
    eprintln!("ngsim_to_sumo: the NGSIM -> SUMO pipeline is not built yet (see the data issue)");
    std::process::exit(2);
}
