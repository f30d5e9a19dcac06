//! Runs a call with the process's stderr (fd 2) redirected to a temporary
//! file, then puts stderr back and replays what was written, so nothing SUMO
//! printed is lost and the caller also gets it as text.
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
    unsafe { libc::dup2(file.as_raw_fd(), 2) };
    let out = f();
    let _ = std::io::stderr().flush();
    unsafe {
        libc::dup2(saved, 2);
        libc::close(saved);
    }
    let mut text = String::new();
    if file.seek(SeekFrom::Start(0)).is_ok() {
        let _ = file.read_to_string(&mut text);
    }
    if !text.is_empty() {
        let _ = std::io::stderr().write_all(text.as_bytes());
    }
    (out, text)
}

fn tempfile() -> std::io::Result<std::fs::File> {
    let path = std::env::temp_dir().join(format!("sumo-gail-stderr-{}-{:?}", std::process::id(), std::thread::current().id()));
    let file = std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(true).open(&path)?;
    // Unlinked at once: the open descriptor keeps it alive, no file is left behind.
    std::fs::remove_file(&path)?;
    Ok(file)
}
