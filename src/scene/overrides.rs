//! `--set section.key=value`: the value is read as a TOML value, or as a
//! plain string when it is not valid TOML (`--set
//! initial_conditions.generator=halton` works unquoted).

use crate::Result;
use toml::Value;

/// Splits `key=value` and parses the value.
pub fn parse_override(s: &str) -> Result<(String, Value)> {
    let (key, raw) = s
        .split_once('=')
        .ok_or_else(|| format!("--set {s}: expected section.key=value"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(format!("--set {s}: `{key}` is not a dotted key like sph.neighbours.n").into());
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => Value::String(raw.to_string()),
    };
    Ok((key.to_string(), value))
}

/// Sets a dotted key in a table, creating intermediate tables.
pub fn apply_override(table: &mut toml::Table, key: &str, value: Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().expect("non-empty key");
    let mut t = table;
    for p in path {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            _ => return Err(format!("`{p}` in {key} is a value, not a section").into()),
        };
    }
    t.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_toml_or_plain_strings() {
        assert_eq!(parse_override("a.b=3").unwrap().1, Value::Integer(3));
        assert_eq!(parse_override("a.b=1e-6").unwrap().1, Value::Float(1e-6));
        assert_eq!(
            parse_override("a.b=halton").unwrap().1,
            Value::String("halton".into())
        );
        assert_eq!(
            parse_override("a.b=\"x y\"").unwrap().1,
            Value::String("x y".into())
        );
        assert!(parse_override("nokey").is_err());
        assert!(parse_override("a..b=1").is_err());
    }

    #[test]
    fn override_creates_sections() {
        let mut t = toml::Table::new();
        apply_override(&mut t, "sph.neighbours.n", Value::Integer(64)).unwrap();
        assert_eq!(t["sph"]["neighbours"]["n"], Value::Integer(64));
        let mut t: toml::Table = toml::from_str("a = 1").unwrap();
        assert!(apply_override(&mut t, "a.b", Value::Integer(1)).is_err());
    }
}
