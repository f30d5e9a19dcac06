//! Runs a call with the process's stderr (fd 2) redirected to a temporary
//! file, then puts stderr back and returns what was written: SUMO prints why a
//! load failed there, and the caller puts it into its error (what SUMO says
//! while a load succeeds is in the simulation's log as well).
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::fd::AsRawFd;

pub fn run<T>(f: impl FnOnce() -> T) -> (T, String) {
    let Ok(mut file) = tempfile() else {
        return (f(), String::new());
    };
    // SAFETY: plain POSIX fd juggling on fds this function owns; fd 2 is restored before returning.
    let saved = unsafe { libc::dup(2) };
    if saved < 0 {
        return (f(), String::new());
    }
    let _ = std::io::stderr().flush();
    // SAFETY: both descriptors are open and owned here (see above).
    unsafe { libc::dup2(file.as_raw_fd(), 2) };
    let out = f();
    let _ = std::io::stderr().flush();
    // SAFETY: `saved` is the descriptor dup'ed above; restoring it and closing the copy.
    unsafe {
        libc::dup2(saved, 2);
        libc::close(saved);
    }
    let mut bytes = Vec::new();
    if file.seek(SeekFrom::Start(0)).is_ok() {
        let _ = file.read_to_end(&mut bytes);
    }
    (out, String::from_utf8_lossy(&bytes).into_owned())
}

fn tempfile() -> std::io::Result<std::fs::File> {
    let path = std::env::temp_dir().join(format!("sumo-gail-stderr-{}-{:?}", std::process::id(), std::thread::current().id()));
    let file = std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(true).open(&path)?;
    // Unlinked at once: the open descriptor keeps it alive, no file is left behind.
    std::fs::remove_file(&path)?;
    Ok(file)
}

/// SUMO's stderr while it steps: libsumo prints a step's errors (a vehicle
/// it cannot insert, retried every step) on stderr with no switch to stop it,
/// and they are in the simulation's log already (`--error-log`), counted at
/// close. Around each step fd 2 points at a file of its own; afterwards its
/// "Error: " and "Warning: " lines are dropped (or shown, `show`) and
/// anything else goes on to the terminal. Should SUMO abort inside a step
/// (an assertion), a SIGABRT handler writes what it printed to the real
/// stderr first: a fatal message is never lost.
pub struct StepStderr {
    file: std::fs::File,
    saved: libc::c_int,
    show: bool,
}

static SAVED_STDERR: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(-1);
static CAPTURING: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(-1);

extern "C" fn on_abort(signal: libc::c_int) {
    use std::sync::atomic::Ordering;
    let (saved, capture) = (SAVED_STDERR.load(Ordering::SeqCst), CAPTURING.load(Ordering::SeqCst));
    // SAFETY: only async-signal-safe calls (dup2, pread, write, signal, raise) on descriptors this module owns.
    unsafe {
        if saved >= 0 && capture >= 0 {
            libc::dup2(saved, 2);
            let mut buf = [0u8; 4096];
            let mut at = 0;
            loop {
                let n = libc::pread(capture, buf.as_mut_ptr().cast(), buf.len(), at);
                if n <= 0 {
                    break;
                }
                libc::write(2, buf.as_ptr().cast(), n as usize);
                at += n as libc::off_t;
            }
        }
        libc::signal(signal, libc::SIG_DFL);
        libc::raise(signal);
    }
}

impl StepStderr {
    /// None where fd 2 cannot be juggled (then SUMO prints as it always did).
    pub fn new(show: bool) -> Option<StepStderr> {
        static HANDLER: std::sync::Once = std::sync::Once::new();
        let file = tempfile().ok()?;
        // SAFETY: dup of the open fd 2; the copy is owned here and closed in Drop.
        let saved = unsafe { libc::dup(2) };
        if saved < 0 {
            return None;
        }
        SAVED_STDERR.store(saved, std::sync::atomic::Ordering::SeqCst);
        // SAFETY: installs a handler that only makes async-signal-safe calls,
        // where SIGABRT still has its default action (nobody else's is replaced).
        HANDLER.call_once(|| unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(libc::SIGABRT, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_DFL {
                libc::signal(libc::SIGABRT, on_abort as extern "C" fn(libc::c_int) as libc::sighandler_t);
            }
        });
        Some(StepStderr { file, saved, show })
    }

    /// `f` (a SUMO step) with its stderr taken in, then sorted out.
    pub fn around<T>(&mut self, f: impl FnOnce() -> T) -> T {
        use std::sync::atomic::Ordering;
        let _ = std::io::stderr().flush();
        CAPTURING.store(self.file.as_raw_fd(), Ordering::SeqCst);
        // SAFETY: both descriptors are open and owned here; fd 2 is restored below.
        unsafe { libc::dup2(self.file.as_raw_fd(), 2) };
        let out = f();
        // SAFETY: as above.
        unsafe { libc::dup2(self.saved, 2) };
        CAPTURING.store(-1, Ordering::SeqCst);
        if self.file.stream_position().is_ok_and(|p| p > 0) {
            let mut bytes = Vec::new();
            let _ = self.file.seek(SeekFrom::Start(0)).and_then(|_| self.file.read_to_end(&mut bytes));
            let _ = self.file.set_len(0).and_then(|_| self.file.seek(SeekFrom::Start(0)));
            let text = String::from_utf8_lossy(&bytes);
            let shown: String = text.split_inclusive('\n').filter(|l| self.show || !(l.starts_with("Error: ") || l.starts_with("Warning: "))).collect();
            let _ = std::io::stderr().write_all(shown.as_bytes());
        }
        out
    }
}

impl Drop for StepStderr {
    fn drop(&mut self) {
        SAVED_STDERR.store(-1, std::sync::atomic::Ordering::SeqCst);
        // SAFETY: `saved` was dup'ed in `new` and is closed once, here.
        unsafe { libc::close(self.saved) };
    }
}
