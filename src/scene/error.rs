//! The one error type of loading: it names the file, the line (when there is
//! one) and the problem, e.g. `scenes/a.nff:12: 's' needs 4 numbers`.

use std::fmt;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl SceneError {
    pub fn new(file: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        SceneError { file: file.display().to_string(), line, message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.file, l, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for SceneError {}
