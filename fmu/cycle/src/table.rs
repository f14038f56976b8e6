//! A drive-cycle table and its linear interpolation, held beyond the ends.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleTable {
    pub time_s: Vec<f64>,
    pub speed_mps: Vec<f64>,
    /// Rise over run; zero when the table has no grade column.
    pub grade: Vec<f64>,
}

impl CycleTable {
    /// `time_s,speed_mps` or `time_s,speed_mps,grade`, a header line, then one row per sample
    /// with strictly increasing times. Errors name the line.
    pub fn parse(text: &str) -> Result<CycleTable, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err("empty (expected the header time_s,speed_mps[,grade])".into());
        };
        let columns: Vec<&str> = header.split(',').map(str::trim).collect();
        let with_grade = match columns.as_slice() {
            ["time_s", "speed_mps"] => false,
            ["time_s", "speed_mps", "grade"] => true,
            _ => {
                return Err(format!(
                    "line 1: header `{header}`, expected time_s,speed_mps[,grade]"
                ));
            }
        };
        let mut table = CycleTable {
            time_s: Vec::new(),
            speed_mps: Vec::new(),
            grade: Vec::new(),
        };
        for (index, line) in lines {
            let number = index + 1;
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != columns.len() {
                return Err(format!(
                    "line {number}: {} fields, expected {}",
                    fields.len(),
                    columns.len()
                ));
            }
            let mut values = [0.0; 3];
            for (value, field) in values.iter_mut().zip(&fields) {
                *value = field
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| format!("line {number}: `{field}` is not a finite number"))?;
            }
            if table.time_s.last().is_some_and(|&last| values[0] <= last) {
                return Err(format!(
                    "line {number}: time {} s is not after the previous row's",
                    values[0]
                ));
            }
            table.time_s.push(values[0]);
            table.speed_mps.push(values[1]);
            table.grade.push(if with_grade { values[2] } else { 0.0 });
        }
        if table.time_s.len() < 2 {
            return Err("fewer than two rows".into());
        }
        Ok(table)
    }

    pub fn speed(&self, time: f64) -> f64 {
        interpolate(&self.time_s, &self.speed_mps, time)
    }

    pub fn grade(&self, time: f64) -> f64 {
        interpolate(&self.time_s, &self.grade, time)
    }
}

/// Linear interpolation in a strictly increasing `x`, held beyond its ends.
fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let (Some(&first), Some(&last)) = (x.first(), x.last()) else {
        return 0.0;
    };
    if at <= first {
        return y[0];
    }
    if at >= last {
        return y[y.len() - 1];
    }
    // The first knot after `at`: 1..len-1 here.
    let i = x.partition_point(|&t| t <= at);
    let f = (at - x[i - 1]) / (x[i] - x[i - 1]);
    y[i - 1] + f * (y[i] - y[i - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let t = CycleTable::parse("time_s,speed_mps,grade\n0,0,0\n10,5,0.02\n20,5,0\n").unwrap();
        assert_eq!(t.speed(-1.0), 0.0);
        assert_eq!(t.speed(5.0), 2.5);
        assert_eq!(t.speed(15.0), 5.0);
        assert_eq!(t.speed(99.0), 5.0);
        assert_eq!(t.grade(10.0), 0.02);
        assert!((t.grade(15.0) - 0.01).abs() < 1e-15);
    }

    #[test]
    fn bad_tables_are_refused_naming_the_line() {
        let e = CycleTable::parse("time,speed\n0,0\n").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
        let e = CycleTable::parse("time_s,speed_mps\n0,0\n1,x\n").unwrap_err();
        assert!(e.contains("line 3") && e.contains("`x`"), "{e}");
        let e = CycleTable::parse("time_s,speed_mps\n0,0\n0,1\n").unwrap_err();
        assert!(e.contains("line 3") && e.contains("not after"), "{e}");
        assert!(CycleTable::parse("time_s,speed_mps\n0,0\n").is_err());
    }

    #[test]
    fn the_packaged_table_is_the_bundled_udds() {
        let text = include_str!("../resources/cycle.csv");
        let t = CycleTable::parse(text).unwrap();
        assert_eq!((t.time_s[0], *t.time_s.last().unwrap()), (0.0, 1369.0));
    }
}
