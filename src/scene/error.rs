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
        SceneError { file: file.display().to_string(), line, message: one_line(&message.into()) }
    }
}

/// The longest message kept, in characters.
const MAX_MESSAGE_CHARS: usize = 400;

/// A message as one short printable line, whatever the input put in it (a
/// parser library may echo a whole token): control characters escaped, and
/// cut after [`MAX_MESSAGE_CHARS`].
fn one_line(message: &str) -> String {
    let mut out = String::new();
    for (i, c) in message.chars().enumerate() {
        if i == MAX_MESSAGE_CHARS {
            out.push_str(" …(cut)");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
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
