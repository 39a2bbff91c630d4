//! The one error type of this crate: a file, an optional position in it, and
//! the problem in words.

use std::fmt;
use std::path::{Path, PathBuf};

/// Why a scene or model could not be loaded.
///
/// `Display` writes `<file>: <problem>`, or `<file>:<line>:<column>: <problem>`
/// where the position is known (TOML syntax and type errors, OBJ lines).
/// Lines and columns count from 1; columns count characters, not bytes.
/// When the file with the problem is one another file refers to (an OBJ's
/// MTL library), the referring file follows the position:
/// `<mtl>:<line>:<column> (material library of <obj>): <problem>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    file: PathBuf,
    position: Option<(usize, usize)>,
    /// The file that refers to `file`, and what `file` is to it.
    referrer: Option<(PathBuf, &'static str)>,
    problem: String,
}

impl SceneError {
    /// An error about `file` with no known position.
    pub(crate) fn new(file: &Path, problem: impl Into<String>) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            position: None,
            referrer: None,
            problem: problem.into(),
        }
    }

    /// An error at a 1-based line and column of `file`.
    pub(crate) fn at(
        file: &Path,
        line: usize,
        column: usize,
        problem: impl Into<String>,
    ) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            position: Some((line, column)),
            referrer: None,
            problem: problem.into(),
        }
    }

    /// An error at byte offset `offset` of `source`, the text of `file`.
    pub(crate) fn at_offset(
        file: &Path,
        source: &str,
        offset: usize,
        problem: impl Into<String>,
    ) -> SceneError {
        let (line, column) = line_column(source, offset);
        SceneError::at(file, line, column, problem)
    }

    /// The same error, in a file that `referrer` refers to as its `role`
    /// (e.g. "material library").
    pub(crate) fn referred_to_by(mut self, referrer: &Path, role: &'static str) -> SceneError {
        self.referrer = Some((referrer.to_path_buf(), role));
        self
    }

    /// The file the problem is in (a scene file, a model, or a file a model
    /// refers to, such as an MTL library or a glTF buffer).
    #[must_use]
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The 1-based `(line, column)` of the problem, where known.
    #[must_use]
    pub fn position(&self) -> Option<(usize, usize)> {
        self.position
    }

    /// The file that refers to [`SceneError::file`], where the problem is
    /// in a referred file (the OBJ whose MTL library is malformed).
    #[must_use]
    pub fn referred_from(&self) -> Option<&Path> {
        self.referrer.as_ref().map(|(path, _)| path.as_path())
    }

    /// The problem in words, without the file name.
    #[must_use]
    pub fn problem(&self) -> &str {
        &self.problem
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        if let Some((referrer, role)) = &self.referrer {
            write!(f, " ({role} of {})", referrer.display())?;
        }
        write!(f, ": {}", self.problem)
    }
}

impl std::error::Error for SceneError {}

/// 1-based line and column (in characters) of byte `offset` in `source`.
/// Offsets past the end, or inside a multi-byte character, are clamped.
pub(crate) fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(source.len());
    while !source.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let text = "ab\ncdé\nf";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 1), (1, 2));
        assert_eq!(line_column(text, 3), (2, 1));
        // after "cdé" (é is 2 bytes): byte 7 is the newline, column 4
        assert_eq!(line_column(text, 7), (2, 4));
        assert_eq!(line_column(text, 8), (3, 1));
        assert_eq!(line_column(text, 100), (3, 2));
        // inside the two-byte é: clamped back to its start
        assert_eq!(line_column(text, 6), (2, 3));
    }

    #[test]
    fn display_names_file_and_position() {
        let e = SceneError::at(Path::new("a/b.toml"), 3, 7, "bad");
        assert_eq!(e.to_string(), "a/b.toml:3:7: bad");
        let e = SceneError::new(Path::new("m.obj"), "missing");
        assert_eq!(e.to_string(), "m.obj: missing");
        let e = SceneError::at(Path::new("m.mtl"), 2, 6, "bad")
            .referred_to_by(Path::new("m.obj"), "material library");
        assert_eq!(e.to_string(), "m.mtl:2:6 (material library of m.obj): bad");
        assert_eq!(e.referred_from(), Some(Path::new("m.obj")));
        let e = SceneError::new(Path::new("m.mtl"), "bad")
            .referred_to_by(Path::new("m.obj"), "material library");
        assert_eq!(e.to_string(), "m.mtl (material library of m.obj): bad");
    }
}
