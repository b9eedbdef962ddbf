//! One error type for the library. Every message names what was wrong and where (file, line or byte
//! offset, cell or point index) so the CLI can print it as a single actionable line.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in an input file a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    Line(usize),
    Byte(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Byte(n) => write!(f, "byte {n}"),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The message already carries the OS error, so it is not chained as a source (the CLI prints chains).
    #[error("{}: {error}", path.display())]
    Io { path: PathBuf, error: std::io::Error },

    /// The file does not follow its format.
    #[error("{}{}: {message}", path.display(), at.map(|l| format!(":{l}")).unwrap_or_default())]
    Format { path: PathBuf, at: Option<Location>, message: String },

    /// The file parses but describes a mesh tetvr cannot use as is (bad indices, NaN, non-manifold faces...).
    #[error("{}{message}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Mesh { path: Option<PathBuf>, message: String },

    /// No usable GPU, or the GPU refused a request.
    #[error("GPU: {0}")]
    Gpu(String),

    /// A request that does not fit the mesh or the options (unknown field name, bad option value).
    #[error("{0}")]
    Usage(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn mesh(message: impl Into<String>) -> Self {
        Error::Mesh { path: None, message: message.into() }
    }

    pub fn format(path: &Path, at: Option<Location>, message: impl Into<String>) -> Self {
        Error::Format { path: path.to_path_buf(), at, message: message.into() }
    }

    pub fn io(path: &Path, error: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), error }
    }

    /// Attach the file a mesh error came from, so the user knows which input to fix.
    pub fn in_file(self, file: &Path) -> Self {
        match self {
            Error::Mesh { path: None, message } => Error::Mesh { path: Some(file.to_path_buf()), message },
            other => other,
        }
    }
}
