//! The one TrueType font the project draws text with (the animations' time
//! stamp, the evaluation figures' axes): Debian's DejaVu Sans, found at run
//! time rather than embedded, so the binary stays small.
use std::path::Path;

/// Where the font may be (Debian's fonts-dejavu-core).
pub const FILES: [&str; 2] = ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"];

/// The first of `FILES` that exists: its path and bytes; the error says which
/// files were looked for and the package that has them.
pub fn read() -> Result<(&'static str, Vec<u8>), String> {
    let path = FILES.iter().find(|p| Path::new(p).is_file()).ok_or_else(|| format!("none of {} exists (Debian: apt-get install fonts-dejavu-core)", FILES.join(", ")))?;
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    Ok((path, bytes))
}
