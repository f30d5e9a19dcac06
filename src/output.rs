//! Output files that no reader ever sees half-written: each is written under a
//! temporary name in its own folder and renamed into place when complete (a
//! rename within a folder is atomic on POSIX file systems). An output that is
//! dropped without `commit` (an error, an abort) leaves the old file, or none.
//! That is for regular files and new paths; a symbolic link is followed (its
//! target is written so, the link stays), and a FIFO, a device or a socket
//! (`/dev/stdout`, `/dev/null`, a pipe) is written in place, streamed, never
//! replaced by a file.
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written; it appears at its path on `commit`.
pub struct AtomicFile {
    path: PathBuf,
    /// The temporary file renamed onto `path` at commit (None: a stream, written in place).
    temp: Option<PathBuf>,
    out: Option<BufWriter<File>>,
}

/// Where an output path's bytes go.
enum Target {
    /// A regular file or a new path (a symbolic link's target): temporary + rename.
    File(PathBuf),
    /// A FIFO, a device or a socket: written in place.
    Stream(PathBuf),
    /// This process's stdout (`-`, `/dev/stdout`) or stderr: written to the
    /// descriptor itself, so that a shell's `> file` or `| reader` gets it
    /// as it would any output of the command.
    Terminal(Channel),
}

#[derive(Clone, Copy, PartialEq)]
enum Channel {
    Stdout,
    Stderr,
}

impl Target {
    /// Opens a stream or the terminal's descriptor for writing in place.
    fn open_in_place(&self) -> io::Result<File> {
        use std::os::fd::AsFd;
        match self {
            Target::Stream(path) => std::fs::OpenOptions::new().write(true).open(path),
            Target::Terminal(Channel::Stdout) => {
                STDOUT_TAKEN.store(true, std::sync::atomic::Ordering::SeqCst);
                let _ = io::stdout().flush();
                Ok(File::from(io::stdout().as_fd().try_clone_to_owned()?))
            }
            Target::Terminal(Channel::Stderr) => Ok(File::from(io::stderr().as_fd().try_clone_to_owned()?)),
            Target::File(_) => unreachable!("a file is written by rename"),
        }
    }
}

/// Set once an output is written to stdout: `say!` goes to stderr from then
/// on, so that the summary never mixes with the data.
static STDOUT_TAKEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn target(path: &Path) -> io::Result<Target> {
    match path.to_str() {
        Some("-" | "/dev/stdout" | "/dev/fd/1" | "/proc/self/fd/1") => return Ok(Target::Terminal(Channel::Stdout)),
        Some("/dev/stderr" | "/dev/fd/2" | "/proc/self/fd/2") => return Ok(Target::Terminal(Channel::Stderr)),
        _ => {}
    }
    let mut p = path.to_path_buf();
    // links are followed as the kernel does, up to its own limit of 40
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)?;
                p = p.parent().unwrap_or(Path::new("")).join(link);
            }
            Ok(m) if m.is_dir() => return Err(io::Error::new(io::ErrorKind::InvalidInput, "is a directory")),
            Ok(m) if m.is_file() => return Ok(Target::File(p)),
            Ok(_) => return Ok(Target::Stream(p)),
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Target::File(p)),
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

/// Whether `path` names a FIFO, a device, a socket (through any links) or
/// the terminal's streams (`-`): an output written in place, beside which no
/// other file belongs.
pub fn is_stream(path: &Path) -> bool {
    matches!(target(path), Ok(Target::Stream(_) | Target::Terminal(_)))
}

/// The temporary name beside `path`: hidden, and unique to this process.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

impl AtomicFile {
    /// Starts the file: creates the temporary one now, so a folder that cannot
    /// be written to is found before any work is done.
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        match target(path)? {
            Target::File(path) => {
                let temp = temporary_path(&path);
                let file = File::create(&temp)?;
                Ok(AtomicFile { path, temp: Some(temp), out: Some(BufWriter::new(file)) })
            }
            stream => {
                let file = stream.open_in_place()?;
                Ok(AtomicFile { path: path.to_path_buf(), temp: None, out: Some(BufWriter::new(file)) })
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place (a stream: flushes).
    pub fn commit(mut self) -> io::Result<()> {
        let out = self.out.take().expect("an uncommitted file has its writer");
        let file = out.into_inner().map_err(|e| e.into_error())?;
        let Some(temp) = self.temp.take() else { return Ok(()) };
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, &self.path)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.out.as_mut().expect("an uncommitted file has its writer").write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.as_mut().expect("an uncommitted file has its writer").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let (Some(_), Some(temp)) = (self.out.take(), &self.temp) {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Writes a whole file at once, atomically.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// Lets `write_to` write the file at a temporary path (for writers that take
/// a path, like libtorch's), then renames it into place.
/// A stream gets the bytes written to a temporary file in the temporary folder.
pub fn write_with<E: From<io::Error>>(path: &Path, write_to: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
    let path = match target(path)? {
        Target::File(path) => path,
        stream => {
            let temp = std::env::temp_dir().join(format!("sumo-gail-stream-{}.tmp", std::process::id()));
            let written = write_to(&temp).and_then(|()| {
                let mut out = stream.open_in_place()?;
                io::copy(&mut File::open(&temp)?, &mut out)?;
                Ok(())
            });
            let _ = std::fs::remove_file(&temp);
            return written;
        }
    };
    let temp = temporary_path(&path);
    match write_to(&temp) {
        Ok(()) => std::fs::rename(&temp, &path).map_err(|e| {
            let _ = std::fs::remove_file(&temp);
            E::from(e)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

/// `println!` that a closed stdout (`| head`) cannot stop: the line is
/// dropped and the work goes on (Rust ignores SIGPIPE, so `println!` would
/// panic there). Every command prints through it and `say_err!`, `say_part!`.
#[macro_export]
macro_rules! say {
    () => { $crate::output::say_to(false, format_args!("\n")) };
    ($($t:tt)*) => { $crate::output::say_to(false, format_args!("{}\n", format_args!($($t)*))) };
}

/// `eprintln!` that a closed stderr cannot stop (see `say!`).
#[macro_export]
macro_rules! say_err {
    ($($t:tt)*) => { $crate::output::say_to(true, format_args!("{}\n", format_args!($($t)*))) };
}

/// `print!` that a closed stdout cannot stop (see `say!`).
#[macro_export]
macro_rules! say_part {
    ($($t:tt)*) => { $crate::output::say_to(false, format_args!($($t)*)) };
}

/// Writes to the terminal's stdout or stderr, ignoring a closed one.
/// Once an output has taken stdout, what would go there goes to stderr.
pub fn say_to(stderr: bool, text: std::fmt::Arguments) {
    let stderr = stderr || STDOUT_TAKEN.load(std::sync::atomic::Ordering::SeqCst);
    let _ = if stderr { io::stderr().lock().write_fmt(text) } else { io::stdout().lock().write_fmt(text) };
}

/// An exclusive hold on an output folder (or on one results file in it): two
/// runs writing the same files would each rewrite the other's lines away. It
/// is an advisory lock (flock) on a hidden file, released when the process
/// ends however it ends; the file, which names the holder, stays (removing it
/// would let a third run lock a new file while a second holds the old one).
pub struct FolderLock {
    _file: File,
}

/// Takes the lock `name` in `dir`, or says who holds it.
pub fn lock_folder(dir: &Path, name: &str) -> io::Result<FolderLock> {
    let path = dir.join(name);
    let mut file = std::fs::OpenOptions::new().create(true).truncate(false).read(true).write(true).open(&path)?;
    match file.try_lock() {
        Ok(()) => {
            let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
            file.set_len(0)?;
            writeln!(file, "pid {} on {}", std::process::id(), host.trim())?;
            Ok(FolderLock { _file: file })
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            let holder = if holder.trim().is_empty() { "another process".to_string() } else { holder.trim().to_string() };
            Err(io::Error::new(io::ErrorKind::WouldBlock, format!("'{}' is being written by another sumo-gail ({holder}; lock file '{}'): wait for it to end, or use another --out", dir.display(), path.display())))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// `path` made absolute without requiring it to exist (its folder must, for
/// an output): for comparing outputs with inputs and with each other.
pub fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match (parent.canonicalize(), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// The first output (flag, path) that is one of the inputs (what, path) or
/// an earlier output, however either is named (links followed): the message
/// that refuses it.
pub fn clashes(outputs: &[(&str, &Path)], inputs: &[(&str, &Path)]) -> Option<String> {
    let inputs: Vec<(&str, PathBuf)> = inputs.iter().map(|(what, p)| (*what, resolved(p))).collect();
    for (i, (flag, path)) in outputs.iter().enumerate() {
        let at = resolved(path);
        if let Some((what, _)) = inputs.iter().find(|(_, p)| *p == at) {
            return Some(format!("{flag} '{}' is {what}: writing there would overwrite an input", path.display()));
        }
        if let Some((other, _)) = outputs[..i].iter().find(|(_, p)| resolved(p) == at) {
            return Some(format!("{flag} and {other} are the same file '{}'", path.display()));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sg-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_file_appears_whole_on_commit_and_not_at_all_without() {
        let dir = scratch("commit");
        let path = dir.join("out.csv");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"a,b\n1,2\n").unwrap();
        assert!(!path.exists(), "nothing at the path before commit");
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n");

        let mut g = AtomicFile::create(&path).unwrap();
        g.write_all(b"half").unwrap();
        drop(g);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n", "an abandoned rewrite keeps the old file");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "and leaves no temporary file");
    }

    #[test]
    fn unwritable_places_fail_at_create() {
        let dir = scratch("unwritable");
        assert!(AtomicFile::create(&dir.join("no/such/dir/x.json")).is_err());
        assert!(AtomicFile::create(&dir).is_err(), "a directory is not a file");
    }

    #[test]
    fn a_symlink_is_followed_and_a_fifo_or_device_written_in_place() {
        let dir = scratch("kinds");
        // a link to a file: the target is rewritten, the link stays a link
        std::fs::write(dir.join("target.csv"), "old").unwrap();
        std::os::unix::fs::symlink("target.csv", dir.join("link.csv")).unwrap();
        write(&dir.join("link.csv"), b"new").unwrap();
        assert!(std::fs::symlink_metadata(dir.join("link.csv")).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(dir.join("target.csv")).unwrap(), "new");
        // a dangling link: its target is created
        std::os::unix::fs::symlink("fresh.csv", dir.join("dangling.csv")).unwrap();
        write_with(&dir.join("dangling.csv"), |temp| std::fs::write(temp, "made")).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("fresh.csv")).unwrap(), "made");
        // a device: written to, still a device, nothing left beside it
        write(Path::new("/dev/null"), b"gone").unwrap();
        assert!(is_stream(Path::new("/dev/null")) && !Path::new("/dev/null").is_file());
        assert!(write(Path::new("/dev/full"), &[b'x'; 100_000]).is_err(), "a full device's error is reported");
        // a FIFO: streamed to its reader, still a FIFO
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        let mut f = AtomicFile::create(&fifo).unwrap();
        f.write_all(b"a,b\n1,2\n").unwrap();
        f.commit().unwrap();
        assert_eq!(reader.join().unwrap(), "a,b\n1,2\n");
        assert!(is_stream(&fifo));
        let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    }

    #[test]
    fn an_output_that_is_an_input_or_another_output_is_named() {
        let dir = scratch("clashes");
        std::fs::write(dir.join("x.csv"), "").unwrap();
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let (x, net) = (dir.join("x.csv"), dir.join("n.net.xml"));
        let said = clashes(&[("--out", &dir.join("sub/../x.csv"))], &[("the FCD file", &x), ("the network", &net)]).unwrap();
        assert!(said.contains("--out") && said.contains("the FCD file"), "{said}");
        assert!(clashes(&[("--out", &dir.join("a.gif")), ("--csv", &dir.join("a.gif"))], &[("the FCD file", &x)]).unwrap().contains("the same file"));
        assert_eq!(clashes(&[("--out", &dir.join("a.gif"))], &[("the FCD file", &x)]), None);
    }

    #[test]
    fn a_locked_folder_is_refused_naming_its_holder_until_released() {
        let dir = scratch("lock");
        let held = lock_folder(&dir, ".lock").unwrap();
        // a second open file description conflicts as a second process would
        let err = lock_folder(&dir, ".lock").err().expect("the folder is held");
        assert!(err.to_string().contains(&format!("pid {}", std::process::id())) && err.to_string().contains(&dir.display().to_string()), "{err}");
        assert!(lock_folder(&dir, ".other.lock").is_ok(), "another lock of the folder is another hold");
        drop(held);
        assert!(lock_folder(&dir, ".lock").is_ok(), "released with its holder");
    }

    #[test]
    fn outputs_resolve_to_the_same_path_however_they_are_named() {
        let dir = scratch("resolve");
        std::fs::write(dir.join("in.sumocfg"), "").unwrap();
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let input = dir.canonicalize().unwrap().join("in.sumocfg");
        assert_eq!(resolved(&dir.join("in.sumocfg")), input);
        assert_eq!(resolved(&dir.join("sub/../in.sumocfg")), input);
        assert_eq!(resolved(&dir.join("sub/../new.csv")), dir.canonicalize().unwrap().join("new.csv"), "an output that does not exist yet");
    }
}
