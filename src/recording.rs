//! Recorded time series: a time column and one column per recorded variable, in SI units.
//! Written as CSV with `time` first, then `<component>.<variable>` names, as fmpy writes them.

use std::io::{BufRead, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Column names, without `time`.
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `columns[k][i]` is variable `names[k]` at `time[i]`.
    pub columns: Vec<Vec<f64>>,
}

impl Recording {
    pub fn new(names: Vec<String>) -> Self {
        let columns = vec![Vec::new(); names.len()];
        Recording {
            names,
            time: Vec::new(),
            columns,
        }
    }

    /// Reserve room for `rows` samples so that recording does not allocate while stepping.
    pub fn reserve(&mut self, rows: usize) {
        self.time.reserve(rows);
        for c in &mut self.columns {
            c.reserve(rows);
        }
    }

    /// Append one sample; `values` in the order of `names`.
    pub fn push(&mut self, time: f64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.columns.len());
        self.time.push(time);
        for (c, &v) in self.columns.iter_mut().zip(values) {
            c.push(v);
        }
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The column of `name`, if recorded.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }

    /// The column of `name`, or an error naming it and what was recorded.
    pub fn require(&self, name: &str) -> Result<&[f64]> {
        self.column(name).with_context(|| {
            format!(
                "variable `{name}` was not recorded (recorded: {})",
                self.names.join(", ")
            )
        })
    }

    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = std::io::BufWriter::new(file);
        write!(out, "time")?;
        for n in &self.names {
            write!(out, ",{n}")?;
        }
        writeln!(out)?;
        for i in 0..self.time.len() {
            write!(out, "{}", self.time[i])?;
            for c in &self.columns {
                write!(out, ",{}", c[i])?;
            }
            writeln!(out)?;
        }
        out.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }

    pub fn read_csv(path: &Path) -> Result<Self> {
        let file =
            std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let mut lines = std::io::BufReader::new(file).lines();
        let header = match lines.next() {
            Some(line) => line.with_context(|| format!("cannot read {}", path.display()))?,
            None => bail!("{}: empty file", path.display()),
        };
        let mut fields = header.trim().split(',');
        if fields.next() != Some("time") {
            bail!("{}:1: the first column must be `time`", path.display());
        }
        let mut rec = Recording::new(fields.map(str::to_owned).collect());
        let mut row = Vec::with_capacity(rec.names.len());
        for (i, line) in lines.enumerate() {
            let line = line.with_context(|| format!("cannot read {}", path.display()))?;
            if line.trim().is_empty() {
                continue;
            }
            row.clear();
            for field in line.trim().split(',') {
                let v: f64 = field.parse().with_context(|| {
                    format!("{}:{}: `{field}` is not a number", path.display(), i + 2)
                })?;
                row.push(v);
            }
            if row.len() != rec.names.len() + 1 {
                bail!(
                    "{}:{}: {} fields, the header has {}",
                    path.display(),
                    i + 2,
                    row.len(),
                    rec.names.len() + 1
                );
            }
            rec.push(row[0], &row[1..]);
        }
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_is_exact() {
        let mut rec = Recording::new(vec!["a.x".into(), "b.y".into()]);
        rec.push(0.0, &[1.0, 0.1 + 0.2]);
        rec.push(0.01, &[-3.5e-12, 1e300]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        rec.write_csv(&path).unwrap();
        assert_eq!(Recording::read_csv(&path).unwrap(), rec);
        assert_eq!(rec.column("b.y").unwrap(), &[0.1 + 0.2, 1e300]);
        assert!(rec.require("c.z").unwrap_err().to_string().contains("c.z"));
    }

    #[test]
    fn bad_rows_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        std::fs::write(&path, "time,a\n0,1\n1,x\n").unwrap();
        let err = Recording::read_csv(&path).unwrap_err().to_string();
        assert!(err.contains(":3:") && err.contains("`x`"), "{err}");
    }
}
