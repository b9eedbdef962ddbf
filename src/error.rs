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

    /// One rank of a distributed run failed; every rank ends with this (`distributed`).
    #[error("rank {rank}: {message}")]
    Rank { rank: u32, message: String },

    /// The caller stopped a render (`Progress::cancelled`).
    #[error("cancelled")]
    Cancelled,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Longest message a file error carries: what a reader quotes from the file, or a parser crate's own
/// report, is cut here.
const MESSAGE_CHARS: usize = 300;

/// A message as one line: runs of whitespace with a line break or a control character in them become
/// one space (a quoted token may hold them, a parser crate's report often does), cut at
/// `MESSAGE_CHARS`.
fn one_line(message: String) -> String {
    if !message.chars().any(char::is_control) && message.len() <= MESSAGE_CHARS {
        return message;
    }
    let mut out = String::with_capacity(message.len().min(MESSAGE_CHARS + 3));
    let (mut gap, mut kept) = (false, 0);
    for c in message.chars() {
        if c.is_control() || (gap && c.is_whitespace()) {
            gap = true;
            continue;
        }
        if gap && !out.ends_with(' ') {
            out.push(' ');
        }
        gap = false;
        if kept >= MESSAGE_CHARS {
            out.push_str("...");
            break;
        }
        out.push(c);
        kept += 1;
    }
    out
}

impl Error {
    pub fn mesh(message: impl Into<String>) -> Self {
        Error::Mesh { path: None, message: one_line(message.into()) }
    }

    pub fn format(path: &Path, at: Option<Location>, message: impl Into<String>) -> Self {
        Error::Format { path: path.to_path_buf(), at, message: one_line(message.into()) }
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
