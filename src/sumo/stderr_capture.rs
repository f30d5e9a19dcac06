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
