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

    /// Reopens the file of a run restarted at `step`: the rows of later
    /// steps (written after the checkpoint by the run that stopped) are
    /// cut off, atomically, and rows are appended after the rest with the
    /// header's columns.
    pub fn resume(path: &Path, step: u64) -> Result<Self, String> {
        let shown = path.display();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {shown} to resume it: {e}"))?;
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| format!("{shown} is empty: cannot resume it"))?;
        let mut kept = format!("{header}\n");
        for (k, line) in lines.enumerate() {
            let first = line.split(',').next().unwrap_or("");
            let row_step: u64 = first
                .parse()
                .map_err(|_| format!("{shown}:{}: step {first:?} is not a whole number", k + 2))?;
            if row_step > step {
                break;
            }
            kept += line;
            kept.push('\n');
        }
        let tmp = crate::io::atomic_path(path);
        std::fs::write(&tmp, kept).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
        crate::io::commit_atomic(path)?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| format!("cannot open {shown} to append: {e}"))?;
        Ok(DiagnosticsCsv {
            path: path.to_path_buf(),
            out: BufWriter::new(f),
            columns: header.split(',').map(str::to_string).collect(),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn row(step: u64) -> Vec<(String, f64)> {
        vec![
            ("step".into(), step as f64),
            ("time".into(), 0.5 * step as f64),
        ]
    }

    #[test]
    fn resume_cuts_the_rows_after_the_step_and_appends() {
        let dir = std::env::temp_dir().join(format!("consph_csv_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("diagnostics.csv");
        let mut csv = DiagnosticsCsv::create(&path).unwrap();
        for step in 0..6 {
            csv.write_row(&row(step)).unwrap();
        }
        drop(csv);
        let mut csv = DiagnosticsCsv::resume(&path, 3).unwrap();
        csv.write_row(&row(4)).unwrap();
        drop(csv);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "step,time\n0,0\n1,5.00000000000000000e-1\n2,1\n3,1.50000000000000000e0\n4,2\n"
        );
        std::fs::write(&path, "step,time\n0,0\nx,1\n").unwrap();
        let err = DiagnosticsCsv::resume(&path, 3).err().unwrap();
        assert!(err.contains("diagnostics.csv:3"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
