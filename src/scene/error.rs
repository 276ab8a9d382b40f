//! Errors in scene files: who is at fault (the input), where (file and line) and which field.

use std::fmt;
use std::path::{Path, PathBuf};

/// A scene file (or an OBJ/MTL file it names) that cannot be used.
///
/// Display: `FILE:LINE: field `NAME`: MESSAGE` (line and field when known), so the user can jump
/// straight to the offending spot. Always the input's fault: the CLI exits with code 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    /// The file at fault: the scene file, or the OBJ/MTL file it references.
    pub file: PathBuf,
    /// 1-based line of the offending key or value, when known.
    pub line: Option<usize>,
    /// The field (TOML key path such as `light[1].intensity`, or an OBJ statement).
    pub field: Option<String>,
    /// What is wrong, in words.
    pub message: String,
}

impl SceneError {
    pub fn new(
        file: &Path,
        line: Option<usize>,
        field: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        SceneError {
            file: file.to_path_buf(),
            line,
            field: field.map(str::to_owned),
            message: message.into(),
        }
    }
}

impl SceneError {
    /// A TOML parse or shape error in `text` (the contents of `file`): the line from the error's
    /// span, the field from serde's message, which names the key in backticks ("unknown field
    /// `foo`", "missing field `eye`").
    pub fn from_toml(e: &toml::de::Error, text: &str, file: &Path) -> Self {
        let message = e.message().trim().to_string();
        let field = message.split('`').nth(1).map(str::to_owned);
        let line = e.span().map(|s| LineIndex::new(text).line(s.start));
        SceneError {
            file: file.to_path_buf(),
            line,
            field,
            message,
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// Maps byte offsets in a text to 1-based line numbers.
pub(crate) struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    /// The 1-based line holding byte `offset`.
    pub(crate) fn line(&self, offset: usize) -> usize {
        match self.starts.binary_search(&offset) {
            Ok(i) => i + 1,
            Err(i) => i,
        }
    }
}
