//! Lookup tables: linear interpolation in one dimension, bilinear in two. Outside the
//! breakpoints the end values are held (clamped), which is what maps measured on a test bed
//! support; callers that need a physical extension beyond the grid do it explicitly.

use serde::{Deserialize, Serialize};

/// Why a table could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum TableError {
    TooFewPoints,
    LengthMismatch { breakpoints: usize, values: usize },
    NotIncreasing { index: usize },
    NotFinite { index: usize },
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TableError::TooFewPoints => write!(f, "needs at least two breakpoints"),
            TableError::LengthMismatch {
                breakpoints,
                values,
            } => {
                write!(f, "{breakpoints} breakpoints but {values} values")
            }
            TableError::NotIncreasing { index } => {
                write!(f, "breakpoints must increase strictly (at index {index})")
            }
            TableError::NotFinite { index } => write!(f, "value at index {index} is not finite"),
        }
    }
}

impl std::error::Error for TableError {}

fn check_axis(x: &[f64]) -> Result<(), TableError> {
    if x.len() < 2 {
        return Err(TableError::TooFewPoints);
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(TableError::NotFinite { index });
    }
    if let Some(index) = x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(TableError::NotIncreasing { index: index + 1 });
    }
    Ok(())
}

fn check_values(x: &[f64], y: &[f64]) -> Result<(), TableError> {
    if x.len() != y.len() {
        return Err(TableError::LengthMismatch {
            breakpoints: x.len(),
            values: y.len(),
        });
    }
    if let Some(index) = y.iter().position(|v| !v.is_finite()) {
        return Err(TableError::NotFinite { index });
    }
    Ok(())
}

/// Where a value lies on a table's axis: the interval `x[index]..x[index+1]` and the fraction
/// within it, clamped to the ends. Found once, it serves every table on the same axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    index: usize,
    fraction: f64,
}

/// Index `i` of the interval `x[i]..x[i+1]` holding `v` and the fraction within it, clamped to
/// the ends.
#[inline]
fn locate(x: &[f64], v: f64) -> (usize, f64) {
    let last = x.len() - 1;
    if v <= x[0] {
        return (0, 0.0);
    }
    if v >= x[last] {
        return (last - 1, 1.0);
    }
    // partition_point: first index with x > v; v lies in [x[i-1], x[i]).
    let i = x.partition_point(|&b| b <= v) - 1;
    (i, (v - x[i]) / (x[i + 1] - x[i]))
}

/// What a piecewise-linear table can do over an interval (see [`Table1::bounds_over`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableBounds {
    pub max_abs_value: f64,
    pub max_abs_slope: f64,
}

/// y(x) by linear interpolation, end values held outside the breakpoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table1 {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table1 {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        check_axis(&x)?;
        check_values(&x, &y)?;
        Ok(Table1 { x, y })
    }

    #[inline]
    pub fn eval(&self, v: f64) -> f64 {
        self.eval_segment(self.segment(v))
    }

    /// Where `v` lies on this table's axis.
    #[inline]
    pub fn segment(&self, v: f64) -> Segment {
        let (index, fraction) = locate(&self.x, v);
        Segment { index, fraction }
    }

    /// The value at a segment found on this table's axis, or on another table's with the same
    /// breakpoints (checked with [`Table1::same_axis`]).
    #[inline]
    pub fn eval_segment(&self, s: Segment) -> f64 {
        let (i, f) = (s.index, s.fraction);
        self.y[i] + f * (self.y[i + 1] - self.y[i])
    }

    /// Bounds on the table over `lo..=hi` (`lo <= hi`): the largest magnitude of its values and
    /// of its slopes on the segments that interval touches (outside the breakpoints the end
    /// segment counts, which only overstates the slope there).
    #[inline]
    pub fn bounds_over(&self, lo: f64, hi: f64) -> TableBounds {
        let first = locate(&self.x, lo).0;
        let last = locate(&self.x, hi).0;
        let mut bounds = TableBounds {
            max_abs_value: self.y[first].abs(),
            max_abs_slope: 0.0,
        };
        for i in first..=last.max(first) {
            let rise = self.y[i + 1] - self.y[i];
            bounds.max_abs_value = bounds.max_abs_value.max(self.y[i + 1].abs());
            bounds.max_abs_slope = bounds
                .max_abs_slope
                .max(rise.abs() / (self.x[i + 1] - self.x[i]));
        }
        bounds
    }

    /// The largest slope magnitude of any segment.
    pub fn max_abs_slope(&self) -> f64 {
        self.bounds_over(self.x[0], self.x[self.x.len() - 1])
            .max_abs_slope
    }

    /// True when both tables have the same breakpoints, so a segment serves both.
    pub fn same_axis(&self, other: &Table1) -> bool {
        self.x == other.x
    }

    pub fn breakpoints(&self) -> &[f64] {
        &self.x
    }

    pub fn values(&self) -> &[f64] {
        &self.y
    }
}

/// z(x, y) by bilinear interpolation on a rectangular grid, `z[i][j]` at `x[i]`, `y[j]`;
/// clamped to the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Row-major, `z[i * y.len() + j]`.
    z: Vec<f64>,
}

impl Table2 {
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: &[Vec<f64>]) -> Result<Self, TableError> {
        check_axis(&x)?;
        check_axis(&y)?;
        if z.len() != x.len() {
            return Err(TableError::LengthMismatch {
                breakpoints: x.len(),
                values: z.len(),
            });
        }
        for row in z {
            check_values(&y, row)?;
        }
        Ok(Table2 {
            x,
            y,
            z: z.concat(),
        })
    }

    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> f64 {
        let (index, fraction) = locate(&self.x, u);
        self.eval_segment_x(Segment { index, fraction }, v)
    }

    /// The value with `x` already located (a segment on a table with the same `x`
    /// breakpoints, see [`Table2::x`]).
    #[inline]
    pub fn eval_segment_x(&self, sx: Segment, v: f64) -> f64 {
        let (i, fx) = (sx.index, sx.fraction);
        let (j, fy) = locate(&self.y, v);
        let n = self.y.len();
        let z00 = self.z[i * n + j];
        let z01 = self.z[i * n + j + 1];
        let z10 = self.z[(i + 1) * n + j];
        let z11 = self.z[(i + 1) * n + j + 1];
        let lo = z00 + fy * (z01 - z00);
        let hi = z10 + fy * (z11 - z10);
        lo + fx * (hi - lo)
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }

    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The grid value at `x[i]`, `y[j]`.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.z[i * self.y.len() + j]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_hits_breakpoints_interpolates_and_clamps() {
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 0.0]).unwrap();
        assert_eq!(t.eval(0.0), 10.0);
        assert_eq!(t.eval(1.0), 20.0);
        assert_eq!(t.eval(3.0), 0.0);
        assert_eq!(t.eval(0.5), 15.0);
        assert_eq!(t.eval(2.0), 10.0);
        assert_eq!(t.eval(-5.0), 10.0);
        assert_eq!(t.eval(9.0), 0.0);
    }

    #[test]
    fn table2_is_bilinear() {
        // z = x + 10 y is reproduced exactly by bilinear interpolation.
        let x = vec![0.0, 1.0, 2.0];
        let y = vec![0.0, 2.0];
        let z: Vec<Vec<f64>> = x
            .iter()
            .map(|&a| y.iter().map(|&b| a + 10.0 * b).collect())
            .collect();
        let t = Table2::new(x, y, &z).unwrap();
        assert_eq!(t.eval(1.5, 1.0), 11.5);
        assert_eq!(t.eval(2.0, 2.0), 22.0);
        assert_eq!(t.eval(5.0, -1.0), 2.0);
        assert_eq!(t.at(1, 1), 21.0);
    }

    #[test]
    fn a_segment_serves_every_table_on_the_same_axis() {
        let a = Table1::new(vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 0.0]).unwrap();
        let b = Table1::new(vec![0.0, 1.0, 3.0], vec![1.0, 2.0, 4.0]).unwrap();
        assert!(a.same_axis(&b));
        let s = a.segment(2.0);
        assert_eq!(a.eval_segment(s), a.eval(2.0));
        assert_eq!(b.eval_segment(s), 3.0);
        let z = vec![vec![0.0, 1.0], vec![2.0, 3.0], vec![4.0, 5.0]];
        let t = Table2::new(vec![0.0, 1.0, 3.0], vec![0.0, 1.0], &z).unwrap();
        assert_eq!(t.eval_segment_x(s, 0.5), t.eval(2.0, 0.5));
    }

    #[test]
    fn bounds_cover_the_segments_an_interval_touches() {
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 0.0]).unwrap();
        let b = t.bounds_over(0.2, 0.5);
        assert_eq!((b.max_abs_value, b.max_abs_slope), (20.0, 10.0));
        let b = t.bounds_over(0.5, 2.0);
        assert_eq!((b.max_abs_value, b.max_abs_slope), (20.0, 10.0));
        let b = t.bounds_over(2.0, 9.0);
        assert_eq!((b.max_abs_value, b.max_abs_slope), (20.0, 10.0));
        assert_eq!(t.bounds_over(1.5, 2.5).max_abs_slope, 10.0);
        assert_eq!(t.bounds_over(-3.0, 0.1).max_abs_value, 20.0);
        assert_eq!(t.max_abs_slope(), 10.0);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert_eq!(
            Table1::new(vec![0.0], vec![1.0]),
            Err(TableError::TooFewPoints)
        );
        assert_eq!(
            Table1::new(vec![0.0, 0.0], vec![1.0, 2.0]),
            Err(TableError::NotIncreasing { index: 1 })
        );
        assert_eq!(
            Table1::new(vec![0.0, 1.0], vec![1.0]),
            Err(TableError::LengthMismatch {
                breakpoints: 2,
                values: 1
            })
        );
        assert_eq!(
            Table1::new(vec![0.0, 1.0], vec![1.0, f64::NAN]),
            Err(TableError::NotFinite { index: 1 })
        );
    }
}
