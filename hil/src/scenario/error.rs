//! Why a scenario was refused: one error type whose first line names the
//! file, line, column and key at fault.
//!
//! What it must not know: how the CLI prints chains or maps exit codes
//! (every variant here is "bad input" except [`ScenarioError::Io`]).
//!
//! Invariants: `Display` is one line, `origin[:line:col]: key: message`;
//! the hint and the cause are kept apart ([`ScenarioError::hint`],
//! `source()`), so a printer can show "caused by:" lines and end with the
//! `hint:`.

use core::fmt;

/// Where in a scenario file something is: the file, and the 1-based line
/// and column when the document has a span for it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// File name (or another origin such as a recording) for messages.
    pub origin: String,
    /// 1-based line and column (in characters), if known.
    pub line_col: Option<(usize, usize)>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line_col {
            Some((line, col)) => write!(f, "{}:{line}:{col}", self.origin),
            None => f.write_str(&self.origin),
        }
    }
}

/// The cause kept under a [`ScenarioError`].
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A value in a scenario that is wrong: where, which key, what, and how
/// to fix it.
#[derive(Debug, thiserror::Error)]
#[error("{at}: {key}: {message}")]
pub struct InvalidValue {
    /// Where.
    pub at: Location,
    /// Dotted key path at fault (`run.tick_hz`, `perturbations[2].id`).
    pub key: String,
    /// What is wrong, naming valid values where there is a list.
    pub message: String,
    /// What to change, as a `hint: ...` line would say it.
    pub hint: Option<String>,
    /// The underlying error (TOML parser, rule grammar), if any.
    #[source]
    pub source: Option<Cause>,
}

/// A scenario that cannot be read or used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read the scenario file")]
    Io {
        /// The path given.
        path: String,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// The file was read but a value in it is wrong: a TOML syntax error,
    /// an unknown key, a value out of range, an unknown name, a rule that
    /// does not parse, or a body that does not fit the build. Boxed so a
    /// `Result<_, ScenarioError>` stays small.
    #[error(transparent)]
    Invalid(Box<InvalidValue>),
}

impl From<InvalidValue> for ScenarioError {
    fn from(v: InvalidValue) -> Self {
        ScenarioError::Invalid(Box::new(v))
    }
}

impl ScenarioError {
    /// The fix to suggest, if one is known (without the `hint: ` prefix).
    pub fn hint(&self) -> Option<&str> {
        match self {
            ScenarioError::Io { .. } => {
                Some("check the path; scenarios ship in the `scenarios/` folder")
            }
            ScenarioError::Invalid(v) => v.hint.as_deref(),
        }
    }

    /// The key path at fault, if the error is about a value.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Invalid(v) => Some(&v.key),
        }
    }

    /// Where the error is, if it is about a value.
    pub fn location(&self) -> Option<&Location> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Invalid(v) => Some(&v.at),
        }
    }

    /// The same error with `hint` as its hint.
    pub(crate) fn with_hint(mut self, text: impl Into<String>) -> Self {
        if let ScenarioError::Invalid(v) = &mut self {
            v.hint = Some(text.into());
        }
        self
    }

    /// The same error with `cause` as its source.
    pub(crate) fn with_source(mut self, cause: Cause) -> Self {
        if let ScenarioError::Invalid(v) = &mut self {
            v.source = Some(cause);
        }
        self
    }
}

/// `names` as a comma-separated list for "valid: ..." messages.
pub(crate) fn list<S: AsRef<str>>(names: &[S]) -> String {
    names
        .iter()
        .map(|n| n.as_ref())
        .collect::<Vec<_>>()
        .join(", ")
}
