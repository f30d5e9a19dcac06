//! NGSIM US-101 data: the CAD road geometry, the trajectory file layouts,
//! unit conversion and smoothing. Pure data code (no SUMO calls).
use std::path::{Path, PathBuf};

pub mod cad;
pub mod convert;
pub mod demand;
pub mod expert;
pub mod records;
pub mod rts;
pub mod smoothing;
pub mod us101;

#[derive(Debug, thiserror::Error)]
pub enum NgsimError {
    // the reason is in the message, not a source: a chain would say it twice
    #[error("{file}: {error}")]
    Io { file: PathBuf, error: std::io::Error },
    #[error("{file}, line {line}: {message}")]
    Malformed { file: PathBuf, line: usize, message: String },
    #[error("{file}: {message}")]
    Invalid { file: PathBuf, message: String },
}

impl NgsimError {
    pub fn io(file: &Path, source: std::io::Error) -> NgsimError {
        NgsimError::Io { file: file.to_path_buf(), error: source }
    }
}
