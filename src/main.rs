//! The `sumo-gail` command line.
// the terminal's printing macros (`say!`, `say_err!`): a closed pipe stops no command
#[macro_use]
extern crate sumo_gail;

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
