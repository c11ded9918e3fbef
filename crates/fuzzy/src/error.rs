//! Errors of the fuzzy engine: building an engine and reading FLL/TOML.

use std::fmt;

/// A problem found while building an engine or parsing its description.
///
/// `line`/`column` are 1-based positions in the source text when the problem comes from
/// a file (0 when the engine was built in code); [`FuzzyError::with_file`] adds the path so
/// the message reads `file:line:column: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct FuzzyError {
    /// Path of the source file, when known.
    pub file: Option<String>,
    /// 1-based line (0 = no position).
    pub line: usize,
    /// 1-based column (0 = no position).
    pub column: usize,
    /// What is wrong and, where possible, what was expected.
    pub message: String,
}

impl FuzzyError {
    /// An error without a source position (engine built in code).
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            file: None,
            line: 0,
            column: 0,
            message: message.into(),
        }
    }

    /// An error at `line:column` of the source text.
    pub fn at(line: usize, column: usize, message: impl Into<String>) -> Self {
        Self {
            file: None,
            line,
            column,
            message: message.into(),
        }
    }

    /// Attach the file path the source text came from.
    pub fn with_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }

    /// Give a position to an error that has none yet.
    pub fn or_at(mut self, line: usize, column: usize) -> Self {
        if self.line == 0 {
            self.line = line;
            self.column = column;
        }
        self
    }
}

impl fmt::Display for FuzzyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}:")?;
        }
        if self.line > 0 {
            write!(f, "{}:{}: ", self.line, self.column)?;
        } else if self.file.is_some() {
            write!(f, " ")?;
        }
        write!(f, "{}", self.message)
    }
}
