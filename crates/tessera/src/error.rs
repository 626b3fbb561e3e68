//! Typed errors, split by who is at fault (the habit of the `image` crate).

use std::path::PathBuf;

/// Everything in tessera that can fail on outside data returns this.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read or written. The I/O error is part of the message (and so not
    /// also its `source()`, which would make a report of the chain say it twice).
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The file was read but its content is wrong: names the file, the element and the problem.
    #[error("{}: {element}: {problem}", path.display())]
    Invalid {
        path: PathBuf,
        element: String,
        problem: String,
    },
    /// The file uses something tessera does not read.
    #[error("{}: unsupported: {what}", path.display())]
    Unsupported { path: PathBuf, what: String },
    /// The file would make us allocate or compute more than the configured limit.
    #[error("{}: {what} exceeds the limit of {limit}", path.display())]
    Limit {
        path: PathBuf,
        what: String,
        limit: String,
    },
    /// A parameter given by the caller (CLI option, scene setting) is out of range.
    #[error("invalid parameter: {0}")]
    Parameter(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error,
        }
    }

    pub fn invalid(
        path: impl Into<PathBuf>,
        element: impl Into<String>,
        problem: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            path: path.into(),
            element: element.into(),
            problem: problem.into(),
        }
    }

    pub fn unsupported(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Error::Unsupported {
            path: path.into(),
            what: what.into(),
        }
    }

    pub fn limit(path: impl Into<PathBuf>, what: impl Into<String>, limit: impl ToString) -> Self {
        Error::Limit {
            path: path.into(),
            what: what.into(),
            limit: limit.to_string(),
        }
    }

    /// The file the error is about (None for a parameter).
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            Error::Io { path, .. }
            | Error::Invalid { path, .. }
            | Error::Unsupported { path, .. }
            | Error::Limit { path, .. } => Some(path),
            Error::Parameter(_) => None,
        }
    }

    /// The error of a file that `file`'s `element` names (a model or image a scene file
    /// refers to), said as `file`'s: which file and which element asked for it, then the
    /// error itself. An error already about `file` is returned as it is.
    pub fn named_by(self, file: &std::path::Path, element: &str) -> Error {
        if self.path() == Some(file) {
            return self;
        }
        Error::Invalid {
            path: file.to_path_buf(),
            element: element.to_string(),
            problem: self.to_string(),
        }
    }
}
