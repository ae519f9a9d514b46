//! Errors of the lamina core.
//!
//! One enum for the whole core: each variant says what went wrong and, where it
//! comes from a file, which file and which line (or byte offset). The binding
//! crate maps these to Python exceptions; nothing here knows about Python.

use std::path::PathBuf;

/// Everything that can go wrong in the core.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A text or binary file does not follow its format.
    #[error("{file}:{line}: {msg}")]
    Parse { file: String, line: usize, msg: String },
    /// A binary file is malformed at a byte offset.
    #[error("{file}: byte {offset}: {msg}")]
    ParseBinary { file: String, offset: u64, msg: String },
    /// The file does not exist.
    #[error("{0}: no such file")]
    NotFound(PathBuf),
    /// Reading or writing failed at the operating-system level.
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// A parameter or an input value is out of its domain.
    #[error("{0}")]
    Invalid(String),
    /// A configuration (TOML) file is wrong.
    #[error("{file}: {msg}")]
    Config { file: String, msg: String },
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A TOML file that serde could not read into its type, in one line: the file, the
    /// line, the key on that line (when the error points into one) and what is wrong.
    /// A refused key reads "unknown key 'k' (expected …)"; the field adapters' messages
    /// (`must be …`, `config.rs`) read after the key: "line 3: `position` must be 2 numbers".
    pub fn toml(file: &str, text: &str, e: &toml::de::Error) -> Self {
        let what = Self::toml_message(e);
        let msg = match e.span() {
            Some(sp) => {
                let start = sp.start.min(text.len());
                let line = text[..start].matches('\n').count() + 1;
                let src = text.lines().nth(line - 1).unwrap_or("");
                let key = src.split_once('=').map(|(k, _)| k.trim()).filter(|k| !k.is_empty());
                match key {
                    Some(k) if what.starts_with("must ") => format!("line {line}: `{k}` {what}"),
                    Some(k) if !what.starts_with("unknown key") => format!("line {line}, key `{k}`: {what}"),
                    _ => format!("line {line}: {what}"),
                }
            }
            None => what,
        };
        Error::Config {
            file: file.to_string(),
            msg,
        }
    }

    /// serde's message on one line, a refused key in lamina's words.
    pub(crate) fn toml_message(e: &toml::de::Error) -> String {
        let what = e.message().trim().replace('\n', "; ");
        match what.strip_prefix("unknown field `").and_then(|r| r.split_once('`')) {
            Some((k, rest)) => match rest.trim_start_matches(',').trim() {
                "" => format!("unknown key '{k}'"),
                known => format!("unknown key '{k}' ({known})"),
            },
            None => what,
        }
    }

    pub fn parse(file: impl Into<String>, line: usize, msg: impl Into<String>) -> Self {
        Error::Parse {
            file: file.into(),
            line,
            msg: msg.into(),
        }
    }
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }
    /// Wraps an OS error with its path; a missing file becomes `NotFound`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        let path = path.into();
        if source.kind() == std::io::ErrorKind::NotFound {
            Error::NotFound(path)
        } else {
            Error::Io { path, source }
        }
    }
}
