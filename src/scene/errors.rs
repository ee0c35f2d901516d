//! Scene errors as one line: TOML parse and type errors with the file's
//! line and column, and NaN values, which no key accepts.

use crate::Error;
use std::path::Path;

/// What a NaN value is told.
pub const NAN: &str = "NaN is not a value any key accepts; give a number";

/// `path:line:column: message` for an error of the TOML parser or of the
/// scene's schema (the line and column where the parser knows them), the
/// message's own lines joined into one.
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let msg = one_line(e.message());
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            // The key whose value is at fault, when the parser's message
            // does not name it.
            let key = super::locate::key_at_line(text, line)
                .filter(|k| !msg.contains(&format!("`{}`", k.rsplit('.').next().unwrap_or(k))))
                .map_or(String::new(), |k| format!("{k}: "));
            Error::at(path, line, column, format!("{key}{msg}"))
        }
        None => Error::file(path, msg),
    }
}

/// The 1-based line and column (in characters) of byte `offset` of `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut at = offset.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    (line, column)
}

/// A message of several lines as one: the lines trimmed and joined by
/// "; ", serde's integer types named as what they accept.
pub fn one_line(msg: &str) -> String {
    let joined = msg
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    joined
        .replace("expected u64", "expected a whole number ≥ 0")
        .replace("expected u32", "expected a whole number ≥ 0")
        .replace("expected usize", "expected a whole number ≥ 0")
}

/// The dotted key (under `prefix`) of the first NaN in `value`, a table
/// or an array searched in order.
pub fn nan_key<'a>(value: impl Into<Walk<'a>>, prefix: &str) -> Option<String> {
    match value.into() {
        Walk::Table(t) => t.iter().find_map(|(k, v)| {
            let key = match prefix {
                "" => k.clone(),
                p => format!("{p}.{k}"),
            };
            nan_key(v, &key)
        }),
        Walk::Value(toml::Value::Float(x)) if x.is_nan() => Some(prefix.to_string()),
        Walk::Value(toml::Value::Table(t)) => nan_key(t, prefix),
        Walk::Value(toml::Value::Array(a)) => a.iter().find_map(|v| nan_key(v, prefix)),
        Walk::Value(_) => None,
    }
}

/// A table or a value to search.
pub enum Walk<'a> {
    /// A table.
    Table(&'a toml::Table),
    /// A value.
    Value(&'a toml::Value),
}

impl<'a> From<&'a toml::Table> for Walk<'a> {
    fn from(t: &'a toml::Table) -> Self {
        Walk::Table(t)
    }
}

impl<'a> From<&'a toml::Value> for Walk<'a> {
    fn from(v: &'a toml::Value) -> Self {
        Walk::Value(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_count_characters() {
        let t = "a = 1\nβ = = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, t.find("= 2").unwrap()), (2, 5));
    }

    #[test]
    fn nan_is_found_in_tables_and_arrays() {
        let t: toml::Table = toml::from_str("[a]\nb = 1.0\n[c.d]\ne = [1.0, nan]\n").unwrap();
        assert_eq!(nan_key(&t, "").as_deref(), Some("c.d.e"));
        let t: toml::Table = toml::from_str("[a]\nb = 1.0\n").unwrap();
        assert_eq!(nan_key(&t, ""), None);
    }

    #[test]
    fn messages_become_one_line() {
        assert_eq!(
            one_line("invalid string\nexpected `\"`\n"),
            "invalid string; expected `\"`"
        );
        assert!(one_line("integer `-5`, expected u64").ends_with("a whole number ≥ 0"));
    }
}
