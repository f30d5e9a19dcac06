//! Ctrl-C and SIGTERM for long commands: the first signal asks the command to
//! stop at the next safe point (after the current step or iteration), so it
//! still writes whole outputs and its summary; a second one ends the process
//! at once with the shell's code for the signal (130 for SIGINT, 143 for SIGTERM).
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM};

#[derive(Clone)]
pub struct Interrupt {
    /// The first signal received (0: none yet).
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers for this process.
    pub fn install() -> Result<Interrupt> {
        let signal = Arc::new(AtomicUsize::new(0));
        for sig in [SIGINT, SIGTERM] {
            let first = Arc::clone(&signal);
            // One compare-exchange decides which signal came first, even when two
            // arrive at once in two threads (a flag set by one handler and read by
            // another could be missed by both); any later one ends the process.
            // SAFETY: the action only does an atomic compare-exchange and, for a
            // later signal, `_exit`, both async-signal-safe.
            unsafe {
                signal_hook::low_level::register(sig, move || {
                    if first.compare_exchange(0, sig as usize, Ordering::SeqCst, Ordering::SeqCst).is_err() {
                        signal_hook::low_level::exit(128 + sig);
                    }
                })
            }
            .context("installing a signal handler")?;
        }
        Ok(Interrupt { signal })
    }

    /// Keeps the default reaction away from a child process that its parent
    /// stops (a rollout worker): the signal Ctrl-C sends the whole process group
    /// is noted here and otherwise ignored.
    pub fn ignore() -> Result<()> {
        for sig in [SIGINT, SIGTERM] {
            signal_hook::flag::register(sig, Arc::new(AtomicBool::new(false))).context("installing a signal handler")?;
        }
        Ok(())
    }

    /// The signal that asked to stop, if one did.
    pub fn requested(&self) -> Option<Signal> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s if s == SIGTERM as usize => Some(Signal::Term),
            _ => Some(Signal::Int),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Int,
    Term,
}

impl Signal {
    pub fn name(self) -> &'static str {
        match self {
            Signal::Int => "SIGINT",
            Signal::Term => "SIGTERM",
        }
    }

    /// The exit code a shell gives a process this signal ended.
    pub fn exit_code(self) -> u8 {
        match self {
            Signal::Int => 130,
            Signal::Term => 143,
        }
    }
}
