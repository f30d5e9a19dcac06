//! Output files that no reader ever sees half-written: each is written under a
//! temporary name in its own folder and renamed into place when complete (a
//! rename within a folder is atomic on POSIX file systems). An output that is
//! dropped without `commit` (an error, an abort) leaves the old file, or none.
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written; it appears at its path on `commit`.
pub struct AtomicFile {
    path: PathBuf,
    temp: PathBuf,
    out: Option<BufWriter<File>>,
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
        if path.is_dir() {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "is a directory"));
        }
        let temp = temporary_path(path);
        let file = File::create(&temp)?;
        Ok(AtomicFile { path: path.to_path_buf(), temp, out: Some(BufWriter::new(file)) })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> io::Result<()> {
        let out = self.out.take().expect("an uncommitted file has its writer");
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.temp, &self.path)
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
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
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
pub fn write_with<E: From<io::Error>>(path: &Path, write_to: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
    if path.is_dir() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "is a directory").into());
    }
    let temp = temporary_path(path);
    match write_to(&temp) {
        Ok(()) => std::fs::rename(&temp, path).map_err(|e| {
            let _ = std::fs::remove_file(&temp);
            E::from(e)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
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
