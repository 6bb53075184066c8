//! Errors and parsing of skillmem's TOML configuration files.
//!
//! Each process has a file type that mirrors the file (`Raw…Config`, unknown
//! fields rejected) and a validated type; both share this error, which names
//! the file and the field or the line. Reading the file is the caller's (this
//! crate does no I/O).

use serde::de::DeserializeOwned;
use thiserror::Error;

/// A configuration that could not be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax, or an unknown or mistyped field (the message has the line and column).
    #[error("{path}: {message}")]
    Parse {
        /// File.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A field has an invalid value.
    #[error("{path}: field `{field}`: {message}")]
    Field {
        /// File.
        path: String,
        /// Field, dotted (`plant.arm.control_hz`).
        field: String,
        /// Why.
        message: String,
    },
}

/// Parses TOML `text` of the file `path` into `T`.
pub fn parse_toml<T: DeserializeOwned>(text: &str, path: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: path.to_string(),
        message: e.to_string(),
    })
}

/// A `Field` error for `path`.
#[must_use]
pub fn field_error(
    path: &str,
    field: impl Into<String>,
    message: impl Into<String>,
) -> ConfigError {
    ConfigError::Field {
        path: path.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// Wraps an I/O error of reading `path`.
#[must_use]
pub fn read_error(path: &str, source: std::io::Error) -> ConfigError {
    ConfigError::Read {
        path: path.to_string(),
        source,
    }
}
