use std::path::{Path, PathBuf};

/// A problem with an input file: which file, which field, what is wrong.
///
/// Displays as one line: `FILE: FIELD: MESSAGE`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {field}: {message}", path.display())]
pub struct FileError {
    /// The file (as given by the user).
    pub path: PathBuf,
    /// The field, as a dotted path (`linear.stiffness`), or a line:column
    /// location when the file does not parse.
    pub field: String,
    /// What is wrong, in one line.
    pub message: String,
}

impl FileError {
    /// A problem with `field` of the file at `path`.
    pub fn new(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { path: path.to_path_buf(), field: field.into(), message: one_line(&message.into()) }
    }

    /// A TOML syntax or schema error, located by line and column.
    pub(crate) fn from_toml(path: &Path, text: &str, err: &toml::de::Error) -> Self {
        let field = match err.span() {
            Some(span) => {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {column}")
            }
            None => "file".to_owned(),
        };
        Self::new(path, field, err.message())
    }
}

/// The text of the input file at `path`, or the one-line reason it cannot be read.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|e| FileError::new(path, "file", format!("cannot read: {e}")))
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
