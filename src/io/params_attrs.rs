//! The resolved scene as flat dotted keys (`sph.neighbours.n`), for the
//! snapshot's `/Parameters` group and for `consph check`.

use toml::Value;

/// One parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A string (also dates).
    Str(String),
    /// A float.
    Float(f64),
    /// An integer.
    Int(i64),
    /// A boolean.
    Bool(bool),
    /// An array of numbers.
    Floats(Vec<f64>),
    /// An array of anything else, written as its TOML text.
    Other(String),
}

/// Flattens a TOML table into (dotted key, value) pairs, sorted by key.
pub fn flatten_params(table: &toml::Table) -> Vec<(String, ParamValue)> {
    let mut out = Vec::new();
    walk("", table, &mut out);
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<(String, ParamValue)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        let pv = match v {
            Value::Table(t) => {
                walk(&key, t, out);
                continue;
            }
            Value::String(s) => ParamValue::Str(s.clone()),
            Value::Float(f) => ParamValue::Float(*f),
            Value::Integer(i) => ParamValue::Int(*i),
            Value::Boolean(b) => ParamValue::Bool(*b),
            Value::Datetime(d) => ParamValue::Str(d.to_string()),
            Value::Array(a) => {
                let nums: Option<Vec<f64>> = a
                    .iter()
                    .map(|x| match x {
                        Value::Float(f) => Some(*f),
                        Value::Integer(i) => Some(*i as f64),
                        _ => None,
                    })
                    .collect();
                match nums {
                    Some(n) => ParamValue::Floats(n),
                    None => ParamValue::Other(v.to_string()),
                }
            }
        };
        out.push((key, pv));
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Str(s) => write!(f, "\"{s}\""),
            ParamValue::Float(x) => write!(f, "{x}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Floats(v) => write!(f, "{v:?}"),
            ParamValue::Other(s) => write!(f, "{s}"),
        }
    }
}
