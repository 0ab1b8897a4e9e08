//! RON text → [`SceneDesc`], with every error located at `file:line:col` and worded in the
//! scene's own field names rather than Rust type names.

use std::path::Path;

use serde::Deserialize;

use super::schema::{SceneDesc, SCENE_VERSION};
use super::SceneError;

/// Parses scene text; `path` is only used to word errors.
pub fn parse_scene(path: &Path, text: &str) -> Result<SceneDesc, SceneError> {
    match ron::de::from_str::<SceneDesc>(text) {
        Ok(desc) if desc.version == SCENE_VERSION => Ok(desc),
        Ok(desc) => Err(version_error(path, text, desc.version)),
        Err(e) => {
            // A file written for another schema version fails on fields this version lacks;
            // say so instead of listing them.
            if let Some(found) = probe_version(text).filter(|&v| v != SCENE_VERSION) {
                return Err(version_error(path, text, found));
            }
            Err(located(path, text, e))
        }
    }
}

fn probe_version(text: &str) -> Option<u32> {
    #[derive(Deserialize)]
    struct Probe {
        version: u32,
    }
    ron::de::from_str::<Probe>(text).ok().map(|p| p.version)
}

fn version_error(path: &Path, text: &str, found: u32) -> SceneError {
    let (line, col) = find_field(text, "version").unwrap_or((1, 1));
    SceneError::Parse {
        path: path.to_path_buf(),
        line,
        col,
        message: format!(
            "field `version`: this fiv reads scene version {SCENE_VERSION}, the file is version {found}"
        ),
    }
}

fn located(path: &Path, text: &str, e: ron::error::SpannedError) -> SceneError {
    use ron::Error as E;
    let (line, col) = (e.span.start.line, e.span.start.col);
    let message = match &e.code {
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field `{found}` in {}; expected one of: {}",
            section(outer.as_deref()),
            expected.join(", ")
        ),
        E::MissingStructField { field, outer } => format!(
            "missing required field `{field}` in {}",
            section(outer.as_deref())
        ),
        E::DuplicateStructField { field, outer } => format!(
            "field `{field}` appears twice in {}",
            section(outer.as_deref())
        ),
        E::NoSuchEnumVariant {
            expected, found, ..
        } => format!(
            "{}unknown value `{found}`; expected one of: {}",
            field_prefix(text, line, col),
            expected.join(", ")
        ),
        syntax @ (E::ExpectedComma
        | E::ExpectedArrayEnd
        | E::ExpectedMapEnd
        | E::ExpectedMapColon
        | E::ExpectedStructLikeEnd
        | E::ExpectedIdentifier
        | E::Eof
        | E::TrailingCharacters
        | E::UnclosedBlockComment
        | E::UnclosedLineComment
        | E::ExpectedStringEnd
        | E::UnexpectedChar(_)) => format!("syntax error: {syntax}"),
        other => format!("{}{}", field_prefix(text, line, col), other),
    };
    SceneError::Parse {
        path: path.to_path_buf(),
        line,
        col,
        message,
    }
}

/// The scene's name for a schema struct.
fn section(outer: Option<&str>) -> String {
    match outer {
        Some("SceneDesc") | None => "the scene".to_string(),
        Some("CameraDesc") => "`camera`".to_string(),
        Some("EnvironmentDesc") => "`environment`".to_string(),
        Some("ObjectDesc") => "an entry of `objects`".to_string(),
        Some("FivDesc") => "`fiv`".to_string(),
        Some("TonemapDesc") => "`tonemap`".to_string(),
        Some(other) => format!("`{other}`"),
    }
}

/// `"field `name`: "` for the field whose value the position (1-based) lies in, if one is found.
fn field_prefix(text: &str, line: usize, col: usize) -> String {
    let offset = line_col_to_offset(text, line, col);
    match field_before(&text[..offset]) {
        Some(name) => format!("field `{name}`: "),
        None => String::new(),
    }
}

fn line_col_to_offset(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (n, l) in text.split_inclusive('\n').enumerate() {
        if n + 1 == line {
            // Columns count characters.
            return offset
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(i, _)| i);
        }
        offset += l.len();
    }
    text.len()
}

/// The last `identifier:` before the end of `prefix` (outside strings and comments is not
/// checked: scene paths rarely hold `name:`), i.e. the field a value position belongs to.
fn field_before(prefix: &str) -> Option<&str> {
    let bytes = prefix.as_bytes();
    let mut i = bytes.len();
    while i > 0 {
        i -= 1;
        if bytes[i] == b':' {
            let end = prefix[..i].trim_end().len();
            // Past the last character that is not part of an identifier (it may be multi-byte).
            let start = prefix[..end]
                .char_indices()
                .rev()
                .find(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '_'))
                .map_or(0, |(p, c)| p + c.len_utf8());
            if start < end {
                return Some(&prefix[start..end]);
            }
        }
    }
    None
}

/// Line and column (1-based) of the first `name:` in the text.
pub fn find_field(text: &str, name: &str) -> Option<(usize, usize)> {
    find_nth_field(text, name, 0)
}

/// Line and column (1-based) of the `nth` (0-based) `name:` in the text.
pub fn find_nth_field(text: &str, name: &str, mut nth: usize) -> Option<(usize, usize)> {
    let mut search = 0;
    while let Some(p) = text[search..].find(name) {
        let at = search + p;
        let before_ok = text[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'));
        let after = text[at + name.len()..].trim_start();
        if before_ok && after.starts_with(':') {
            if nth == 0 {
                return Some(offset_to_line_col(text, at));
            }
            nth -= 1;
        }
        search = at + name.len();
    }
    None
}

/// Line and column (1-based) of the `nth` (0-based) occurrence of `"literal"` in the text.
pub fn find_string_literal(text: &str, literal: &str, nth: usize) -> Option<(usize, usize)> {
    let quoted = format!("\"{literal}\"");
    text.match_indices(&quoted)
        .nth(nth)
        .map(|(at, _)| offset_to_line_col(text, at))
}

fn offset_to_line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_field_a_value_belongs_to() {
        assert_eq!(field_before("(camera: (fov: "), Some("fov"));
        assert_eq!(field_before("(a: 1, b_2 :"), Some("b_2"));
        assert_eq!(field_before("(1, 2"), None);
        // Found by fuzzing: a multi-byte character right before the name.
        assert_eq!(field_before("// §ion_y: "), Some("ion_y"));
    }

    #[test]
    fn line_col_round_trip() {
        let text = "ab\ncdé\nf";
        let off = line_col_to_offset(text, 2, 3);
        assert_eq!(&text[off..off + 2], "é");
        assert_eq!(offset_to_line_col(text, off), (2, 3));
    }
}
