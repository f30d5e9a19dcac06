//! Command-line front end (binary only): argument parsing and the commands.
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod bench_train;
mod eval;
mod eval_styles;
mod fcd;
mod gui;
mod interrupt;
mod nets;
mod render;
mod run;
mod styles;
mod sweep;
mod train;

#[derive(Parser)]
#[command(name = "sumo-gail", version, about = "Learned human drivers inside SUMO: drop them into a scenario, benchmark the coupling")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Show errors in full (libtorch's C++ stack frames included), and SUMO's warnings and statistics as they come.
    #[arg(long, global = true)]
    verbose: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Run a SUMO scenario closed-loop with some or all vehicles driven by a controller.
    Run(run::RunArgs),
    /// Evaluate models against the log (RMSE by horizon, emergent metrics) on the same scenes.
    Eval(eval::EvalArgs),
    /// Draw a run's trajectories (--fcd-out) as a top-down animated GIF.
    Render(render::RenderArgs),
    /// Measure coupled agent-steps per second against SUMO stepping alone, in one run.
    Bench(bench::BenchArgs),
    /// Train a driving policy from demonstrations (see configs/).
    Train(train::TrainArgs),
    /// Batch safety-validation sweep of a plan (models x scenarios x parameters), crash-isolated and resumable; `sweep merge|report|replay` on its results.
    Sweep(sweep::SweepArgs),
    /// Generate scenarios: `nets random` writes random highways (network, demand, .sumocfg).
    Nets(nets::NetsArgs),
    /// The driving-styles experiment on the oval track: `styles demos` writes its demonstrations.
    Styles(styles::StylesArgs),
    /// Draw learning curves from training logs (train_log.csv; the phases of one run in order).
    Curves(train::CurvesArgs),
    /// An evaluation worker process of `eval --workers N` (started by eval, not by hand).
    #[command(hide = true)]
    EvalWorker,
    /// One cell of a sweep (started by `sweep`, not by hand).
    #[command(hide = true)]
    SweepCell {
        #[arg(long)]
        sumo_log: std::path::PathBuf,
    },
    /// A rollout worker process of `train --workers N` (started by the trainer, not by hand).
    #[command(hide = true)]
    RolloutWorker {
        #[arg(long)]
        config: std::path::PathBuf,
        #[arg(long = "set")]
        overrides: Vec<String>,
    },
}

pub fn main() -> ExitCode {
    sumo_gail::compute::configure();
    let cli = Cli::parse();
    let gui = match &cli.command {
        Command::Run(args) => args.gui,
        Command::Sweep(args) => args.uses_gui(),
        _ => false,
    };
    let result = match cli.command {
        Command::Run(args) => run::run(args, cli.verbose).map(|o| match o {
            run::Outcome::Finished => 0,
            run::Outcome::Interrupted(signal) => signal.exit_code(),
        }),
        Command::Render(args) => render::render(args).map(|_| 0),
        Command::Eval(args) => eval::eval(args),
        Command::EvalWorker => eval::worker().map(|_| 0),
        Command::Bench(args) => bench::bench(args).map(|_| 0),
        Command::Train(args) => train::train(args),
        Command::Curves(args) => train::curves(args).map(|_| 0),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Styles(args) => styles::styles(args).map(|_| 0),
        Command::Nets(args) => nets::nets(args).map(|_| 0),
        Command::SweepCell { sumo_log } => sweep::cell_worker(sumo_log).map(|_| 0),
        Command::RolloutWorker { config, overrides } => train::rollout_worker(config, &overrides).map(|_| 0),
    };
    let code = result.unwrap_or_else(|e| {
        let text = format!("{e:#}");
        say_err!("error: {}", if cli.verbose { text } else { without_libtorch_frames(&text) });
        1
    });
    if gui {
        // every output is written by now; closing sumo-gui could abort or hang
        sumo_gail::sumo::gui::exit_without_closing(code.into());
    }
    ExitCode::from(code)
}

/// libtorch's exceptions carry its C++ stack: "Exception raised from ..." and
/// dozens of "frame #N: ..." lines after the one line that says what is wrong.
/// They are kept for --verbose.
pub(crate) fn without_libtorch_frames(text: &str) -> String {
    let mut kept: Vec<String> = Vec::new();
    let mut hidden = 0;
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("Exception raised from ") || (t.starts_with("frame #") && t[7..].starts_with(|c: char| c.is_ascii_digit())) {
            hidden += 1;
        } else if let Some(last) = kept.last_mut().filter(|_| t.starts_with(')') && hidden > 0) {
            // the rest of the sentence the stack interrupted
            last.push_str(t);
        } else {
            kept.push(line.to_string());
        }
    }
    let mut out = kept.join("\n").trim_end().to_string();
    if hidden > 0 {
        out.push_str(&format!("\n({hidden} lines of libtorch's C++ stack hidden: --verbose shows them)"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::without_libtorch_frames;

    #[test]
    fn libtorch_stack_frames_are_hidden() {
        let text = "loading --policy: policy file 'x.pt': not a sumo-gail policy file (Internal torch error: PytorchStreamReader failed reading zip archive: failed finding central directory\nException raised from valid at ../caffe2/serialize/inline_container.cc:184 (most recent call first):\nframe #0: c10::Error::Error(c10::SourceLocation, std::string) + 0x6c (0x7f in /lib/libc10.so)\nframe #1: <unknown function> + 0x2 (0x7f in /lib/libtorch_cpu.so)\n)";
        let short = without_libtorch_frames(text);
        assert!(short.starts_with("loading --policy: policy file 'x.pt'"), "{short}");
        assert!(!short.contains("frame #"), "{short}");
        assert!(short.contains("3 lines of libtorch's C++ stack hidden"), "{short}");
        assert!(short.lines().next().unwrap().ends_with("central directory)"), "the sentence is whole again: {short}");
        assert_eq!(without_libtorch_frames("plain error"), "plain error");
    }
}
