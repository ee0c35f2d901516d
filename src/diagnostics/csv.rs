//! `diagnostics.csv`: one header row of named columns, then one row per
//! written step, by rank 0, flushed as written (DESIGN.md §5).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The writer; the columns are fixed by the first row.
pub struct DiagnosticsCsv {
    path: PathBuf,
    out: BufWriter<File>,
    columns: Vec<String>,
}

impl DiagnosticsCsv {
    /// Creates (truncates) the file.
    pub fn create(path: &Path) -> Result<Self, String> {
        let f = File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        Ok(DiagnosticsCsv {
            path: path.to_path_buf(),
            out: BufWriter::new(f),
            columns: Vec::new(),
        })
    }

    /// Writes a row of (column, value); the first row also writes the
    /// header. Later rows must have the same columns.
    pub fn write_row(&mut self, row: &[(String, f64)]) -> Result<(), String> {
        let err = |e: std::io::Error| format!("cannot write {}: {e}", self.path.display());
        if self.columns.is_empty() {
            self.columns = row.iter().map(|(k, _)| k.clone()).collect();
            writeln!(self.out, "{}", self.columns.join(",")).map_err(err)?;
        }
        debug_assert!(row.iter().map(|r| &r.0).eq(self.columns.iter()));
        let line: Vec<String> = row.iter().map(|(_, v)| format_value(*v)).collect();
        writeln!(self.out, "{}", line.join(",")).map_err(err)?;
        self.out.flush().map_err(err)
    }
}

/// Integers as integers, everything else in full precision.
fn format_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:.17e}")
    }
}
