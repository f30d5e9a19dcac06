//! What running inside sumo-gui needs besides the calls themselves: finding
//! the program, telling whether there is a display before FOX finds out (it
//! ends the process when it cannot open one), and ending the process without
//! closing libsumo (its close aborted or hung in GUI mode).
use std::path::{Path, PathBuf};

use super::GuiLaunch;

/// Why the GUI cannot be opened.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GuiError {
    #[error("--gui needs a display, and DISPLAY is not set (on a machine without one, run under `xvfb-run -a`, or use `sumo-gail render` on the FCD output)")]
    NoDisplay,
    #[error("--gui: the display DISPLAY={0} does not answer (no X server listens on {1}); run under `xvfb-run -a`, or use `sumo-gail render`")]
    DisplayDown(String, PathBuf),
    #[error("--gui needs sumo-gui, found neither on PATH nor in $SUMO_HOME/bin (Debian: apt-get install sumo)")]
    NoProgram,
}

/// Opens sumo-gui with a window of `window` pixels, when there is a display and a sumo-gui.
pub fn launch(window: (u32, u32)) -> Result<GuiLaunch, GuiError> {
    check_display(std::env::var("DISPLAY").ok().as_deref())?;
    let path = std::env::var_os("PATH").unwrap_or_default();
    let home = std::env::var_os("SUMO_HOME").map(PathBuf::from);
    let binary = find_sumo_gui(&path, home.as_deref()).ok_or(GuiError::NoProgram)?;
    Ok(GuiLaunch { binary, window })
}

/// sumo-gui on PATH, else in $SUMO_HOME/bin.
pub fn find_sumo_gui(path: &std::ffi::OsStr, sumo_home: Option<&Path>) -> Option<PathBuf> {
    let on_path = std::env::split_paths(path).map(|dir| dir.join("sumo-gui"));
    on_path.chain(sumo_home.map(|home| home.join("bin/sumo-gui"))).find(|p| p.is_file())
}

/// A local X display (`:N` or `:N.S`) must have its server's socket answering;
/// a remote one (`host:N`) is left to the GUI.
pub fn check_display(display: Option<&str>) -> Result<(), GuiError> {
    let display = display.filter(|d| !d.trim().is_empty()).ok_or(GuiError::NoDisplay)?;
    let Some(number) = display.strip_prefix(':').map(|rest| rest.split('.').next().unwrap_or_default()) else {
        return Ok(());
    };
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
    if std::os::unix::net::UnixStream::connect(&socket).is_ok() || listens_abstract(&socket) {
        Ok(())
    } else {
        Err(GuiError::DisplayDown(display.to_string(), socket))
    }
}

/// Whether an X server listens on the abstract-namespace twin of `socket`
/// (Linux X servers may offer only that one).
fn listens_abstract(socket: &Path) -> bool {
    use std::os::linux::net::SocketAddrExt;
    let name = socket.as_os_str().as_encoded_bytes();
    std::os::unix::net::SocketAddr::from_abstract_name(name).and_then(|addr| std::os::unix::net::UnixStream::connect_addr(&addr)).is_ok()
}

/// Ends the process with `code` after flushing the terminal, without
/// running destructors: libsumo's GUI is never closed (see
/// `Simulation::close`), and C++ static destructors of a live GUI may abort.
/// Every output must be written (committed) before this is called.
pub fn exit_without_closing(code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit takes no pointers and never returns; what it skips (Rust
    // destructors, atexit handlers, libsumo's static state) holds nothing
    // that is not already on disk, since the callers commit their outputs first.
    unsafe { libc::_exit(code) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_display_and_a_dead_display_are_told_apart() {
        assert_eq!(check_display(None), Err(GuiError::NoDisplay));
        assert_eq!(check_display(Some("")), Err(GuiError::NoDisplay));
        // display numbers this high have no server
        assert!(matches!(check_display(Some(":987.0")), Err(GuiError::DisplayDown(d, _)) if d == ":987.0"));
        assert_eq!(check_display(Some("somehost:0")), Ok(()));
    }

    #[test]
    fn sumo_gui_is_found_on_path_before_sumo_home() {
        let dir = std::env::temp_dir().join(format!("sumo-gail-gui-find-{}", std::process::id()));
        let (a, home) = (dir.join("a"), dir.join("home"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(home.join("bin")).unwrap();
        std::fs::write(home.join("bin/sumo-gui"), "").unwrap();
        let path = std::env::join_paths([&a]).unwrap();
        assert_eq!(find_sumo_gui(&path, Some(&home)), Some(home.join("bin/sumo-gui")));
        std::fs::write(a.join("sumo-gui"), "").unwrap();
        assert_eq!(find_sumo_gui(&path, Some(&home)), Some(a.join("sumo-gui")));
        assert_eq!(find_sumo_gui(&std::env::join_paths([dir.join("none")]).unwrap(), None), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
