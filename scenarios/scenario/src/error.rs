//! Input errors: everything a user can get wrong, each naming its place.

use std::fmt;
use std::path::Path;

/// A bad input: a file, a field, a flag. The CLI exits with status 2 on these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct InputError {
    /// Where: `file:line:column`, `file: field.path`, or a flag name.
    pub place: String,
    /// What is wrong, in the user's terms.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.place, self.message)
    }
}

impl InputError {
    /// An error at `place`.
    pub fn new(place: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            place: place.into(),
            message: message.into(),
        }
    }

    /// An error at a field path of a file.
    pub fn field(origin: &str, path: &str, message: impl Into<String>) -> Self {
        Self::new(format!("{origin}: {path}"), message)
    }

    /// An error at a byte offset of a file's text, reported as `file:line:column`.
    pub fn at_offset(origin: &str, text: &str, offset: usize, message: impl Into<String>) -> Self {
        let (line, column) = line_column(text, offset);
        Self::new(format!("{origin}:{line}:{column}"), message)
    }

    /// A file that cannot be read.
    pub fn io(path: &Path, err: &std::io::Error) -> Self {
        let message = match err.kind() {
            std::io::ErrorKind::NotFound => "no such file or directory".to_string(),
            _ => err.to_string(),
        };
        Self::new(path.display().to_string(), message)
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Decodes file bytes as UTF-8, naming the line and column of the first bad byte.
pub fn decode_utf8(origin: &str, bytes: Vec<u8>) -> Result<String, InputError> {
    String::from_utf8(bytes).map_err(|err| {
        let valid = err.utf8_error().valid_up_to();
        let bytes = err.into_bytes();
        let text = String::from_utf8_lossy(&bytes[..valid]).into_owned();
        InputError::at_offset(origin, &text, valid, "file is not valid UTF-8 text")
    })
}

/// Parses TOML into `T`, turning syntax, type, unknown-key and missing-key errors into
/// `file:line:column` messages.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    origin: &str,
    text: &str,
) -> Result<T, InputError> {
    toml::from_str(text).map_err(|err| {
        let mut message = explain(err.message().trim());
        match err.span() {
            Some(span) => {
                if message == "duplicate key"
                    && let Some(key) = text.get(span.clone())
                {
                    message = format!(
                        "duplicate key or table `{}`: it may appear once (a list of tables is written [[{}]])",
                        key.trim(),
                        key.trim()
                    );
                }
                InputError::at_offset(origin, text, span.start, message)
            }
            None => InputError::new(origin, message),
        }
    })
}

/// The valid forms, for serde's opaque message about an untagged enum (`Dist`, `OneOf`);
/// TOML's duplicate-table message with the table named; other messages as they are.
fn explain(message: &str) -> String {
    if message.contains("untagged enum Dist") {
        "expected a number or a distribution: `x`, `{ uniform = [lo, hi] }`, `{ normal = [mean, std_dev] }` or `{ choice = [a, b, …] }`".into()
    } else if message.contains("untagged enum OneOf") {
        "expected one value or `{ choice = [a, b, …] }` (check the spelling of each value)".into()
    } else {
        message.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untagged_enum_errors_list_the_valid_forms() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct F {
            x: crate::dist::Dist,
        }
        let err = parse_toml::<F>("f.toml", "x = { uniform = 3 }\n").unwrap_err();
        assert!(
            err.message.contains("{ normal = [mean, std_dev] }"),
            "{err}"
        );
        assert_eq!(err.place, "f.toml:1:5");
    }

    #[test]
    fn a_duplicate_table_names_the_table() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct F {
            robot: toml::Table,
        }
        let err = parse_toml::<F>("f.toml", "[robot]\na = 1\n[robot]\nb = 2\n").unwrap_err();
        assert!(err.message.contains("robot"), "{err}");
        assert!(err.place.starts_with("f.toml:3"), "{err}");
    }

    #[test]
    fn offsets_map_to_one_based_lines_and_columns() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 9), (2, 4));
    }

    #[test]
    fn bad_utf8_names_its_line() {
        let err = decode_utf8("f.toml", b"a = 1\nb = \"\xff\"".to_vec()).unwrap_err();
        assert_eq!(err.place, "f.toml:2:6");
    }
}
