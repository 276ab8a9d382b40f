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
    /// span, and the field from where that span falls in the document ([`key_path_at`]: the key
    /// path of the key or value there, such as `light[0].intensity[1]` for a wrong type or
    /// `material[0].shininess` for an unknown key), with the key that serde's message names in
    /// backticks appended for a missing one ("missing field `eye`" at the `[camera]` header:
    /// `camera.eye`). A syntax error names the key whose key or value it falls in, if any
    /// (`kd = 1.2.3`: `material[0].kd`; an extra `=` or a duplicate key: none).
    ///
    /// (serde's message alone does not name the field of a wrong type: "invalid type: boolean
    /// `true`, expected f64" quotes the value, which had been reported as the field.)
    pub fn from_toml(e: &toml::de::Error, text: &str, file: &Path) -> Self {
        let message = e.message().trim().to_string();
        let path = e.span().and_then(|s| key_path_at(text, s.start));
        // The key a "missing field `eye`" message names.
        let missing = message
            .strip_prefix("missing field")
            .and_then(|m| m.split('`').nth(1));
        let field = match (path, missing) {
            (Some(p), Some(k)) => Some(format!("{p}.{k}")),
            (p, k) => p.or(k.map(str::to_owned)),
        };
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

/// The key path (`light[1].position`, `object[0].triangles[0][2]`) of the innermost key or value
/// of the TOML document `text` that holds byte `offset`, or None when no key or value holds it (a
/// document with a syntax error is read as far as the parser recovers). The spans are the
/// parser's: a key's, a value's, and for a table (`[camera]`, `[[light]]`) its header's, so an
/// offset in a header names the table.
fn key_path_at(text: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    type V<'a> = toml::Spanned<DeValue<'a>>;
    fn in_table(t: &DeTable, at: usize, path: &mut String) -> bool {
        for (k, v) in t.iter() {
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(k.get_ref());
            if k.span().contains(&at) || in_value(v, at, path) {
                return true;
            }
            path.truncate(len);
        }
        false
    }
    // Inner values first: an inline table's or array's span holds its elements'.
    fn in_value(v: &V, at: usize, path: &mut String) -> bool {
        let inner = match v.get_ref() {
            DeValue::Table(t) => in_table(t, at, path),
            DeValue::Array(a) => a.iter().enumerate().any(|(i, e)| {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                let found = in_value(e, at, path);
                if !found {
                    path.truncate(len);
                }
                found
            }),
            _ => false,
        };
        inner || v.span().contains(&at)
    }
    // Recovering: a document with a syntax error still gives the keys around it.
    let (doc, _) = DeTable::parse_recoverable(text);
    let mut path = String::new();
    in_table(doc.get_ref(), offset, &mut path).then_some(path)
}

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
