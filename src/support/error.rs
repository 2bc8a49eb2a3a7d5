//! The crate's error type: every user-facing failure is one line naming the
//! file, the field or line, and what was expected.

use std::path::{Path, PathBuf};

/// A user-facing error. `Display` gives the one-line message the CLI prints.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is not what was expected.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    /// A value or setting is out of range or malformed.
    #[error("{0}")]
    Invalid(String),
    /// A setting of a config is out of range: names the field as the config
    /// spells it (`resolution`, `pairs.count`). [`Error::in_file`] puts it
    /// in the context of a config file, [`Error::for_flags`] renames it to
    /// the command-line flag that set it.
    #[error("`{field}` {message}")]
    Field { field: String, message: String },
}

/// Shorthand result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// A content error in `path`.
    pub fn format(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }

    /// An invalid argument or setting.
    pub fn invalid(message: impl Into<String>) -> Self {
        Error::Invalid(message.into())
    }

    /// A config field out of range, e.g. `Error::field("pairs.count", "must be at least 1")`.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Field {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The error as it arose while loading the config file `path`.
    pub fn in_file(self, path: impl AsRef<Path>) -> Self {
        match self {
            Error::Field { .. } | Error::Invalid(_) => Error::format(path, self.to_string()),
            other => other,
        }
    }

    /// A field error of a nested table: `max_range_m` within `sonar` is
    /// `sonar.max_range_m`.
    pub fn within(self, table: &str) -> Self {
        match self {
            Error::Field { field, message } => Error::Field {
                field: format!("{table}.{field}"),
                message,
            },
            other => other,
        }
    }

    /// Renames a field error to the flag that set the field: `flags` pairs
    /// field names with flags, e.g. `[("resolution", "--resolution")]`.
    pub fn for_flags(self, flags: &[(&str, &str)]) -> Self {
        match self {
            Error::Field { field, message } => match flags.iter().find(|(f, _)| *f == field) {
                Some((_, flag)) => Error::Invalid(format!("{flag} {message}")),
                None => Error::Field { field, message },
            },
            other => other,
        }
    }
}

/// Checks that a config value is finite and not negative.
pub fn require_non_negative(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::field(field, format!("must be >= 0, got {value}")))
    }
}

/// Checks that a config value is finite and positive.
pub fn require_positive(field: &str, value: f64, unit: &str) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::field(
            field,
            format!("must be a positive number{unit}, got {value}"),
        ))
    }
}
