//! Lookup tables: linear interpolation in one dimension, bilinear in two. Outside the
//! breakpoints the end values are held (clamped), which is what maps measured on a test bed
//! support; callers that need a physical extension beyond the grid do it explicitly.

use std::sync::atomic::{AtomicUsize, Ordering};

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
    let i = bisect(x, v);
    (i, (v - x[i]) / (x[i + 1] - x[i]))
}

/// [`locate`], trying the interval of the previous lookup first: successive lookups (the
/// solver's stages, the next step) mostly fall in the same one. The hint only saves the
/// search: the interval, and so the result, is the same whatever it holds.
#[inline]
fn locate_hinted(x: &[f64], v: f64, hint: &IntervalHint) -> (usize, f64) {
    let last = x.len() - 1;
    if v <= x[0] {
        return (0, 0.0);
    }
    if v >= x[last] {
        return (last - 1, 1.0);
    }
    let h = hint.get();
    let i = if h < last && x[h] <= v && v < x[h + 1] {
        h
    } else {
        let i = bisect(x, v);
        hint.set(i);
        i
    };
    (i, (v - x[i]) / (x[i + 1] - x[i]))
}

/// The `i` with `x[i] <= v < x[i+1]`, for `x[0] < v < x[last]` (a NaN gives 0).
#[inline]
fn bisect(x: &[f64], v: f64) -> usize {
    // partition_point: first index with x > v; v lies in [x[i-1], x[i]).
    x.partition_point(|&b| b <= v).max(1) - 1
}

/// The interval a table's last lookup fell in (see [`locate_hinted`]). Not part of the table's
/// value: not compared, not serialized; atomic (relaxed, a plain load and store) so a table
/// can still be shared between threads.
#[derive(Debug, Default)]
struct IntervalHint(AtomicUsize);

impl IntervalHint {
    #[inline]
    fn get(&self) -> usize {
        self.0.load(Ordering::Relaxed)
    }

    #[inline]
    fn set(&self, index: usize) {
        self.0.store(index, Ordering::Relaxed);
    }
}

impl Clone for IntervalHint {
    fn clone(&self) -> Self {
        IntervalHint(AtomicUsize::new(self.get()))
    }
}

impl PartialEq for IntervalHint {
    fn eq(&self, _: &Self) -> bool {
        true
    }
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
    #[serde(skip)]
    hint: IntervalHint,
}

impl Table1 {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        check_axis(&x)?;
        check_values(&x, &y)?;
        Ok(Table1 {
            x,
            y,
            hint: IntervalHint::default(),
        })
    }

    #[inline]
    pub fn eval(&self, v: f64) -> f64 {
        self.eval_segment(self.segment(v))
    }

    /// Where `v` lies on this table's axis.
    #[inline]
    pub fn segment(&self, v: f64) -> Segment {
        let (index, fraction) = locate_hinted(&self.x, v, &self.hint);
        Segment { index, fraction }
    }

    /// The value at a segment found on this table's axis, or on another table's with the same
    /// breakpoints (checked with [`Table1::same_axis`]).
    #[inline]
    pub fn eval_segment(&self, s: Segment) -> f64 {
        let (i, f) = (s.index, s.fraction);
        self.y[i] + f * (self.y[i + 1] - self.y[i])
    }

    /// The value at `v` and the slope there: the slope of the segment `v` lies in (the one to
    /// the right at a breakpoint), zero outside the breakpoints, where the end values are held.
    #[inline]
    pub fn value_and_slope(&self, v: f64) -> (f64, f64) {
        let s = self.segment(v);
        let (i, x) = (s.index, &self.x);
        let slope = if v < x[0] || v >= x[x.len() - 1] {
            0.0
        } else {
            (self.y[i + 1] - self.y[i]) / (x[i + 1] - x[i])
        };
        (self.eval_segment(s), slope)
    }

    /// Bounds on the table over `lo..=hi` (`lo <= hi`): the largest magnitude of its values and
    /// of its slopes on the segments that interval touches (outside the breakpoints the end
    /// segment counts, which only overstates the slope there).
    #[inline]
    pub fn bounds_over(&self, lo: f64, hi: f64) -> TableBounds {
        let first = locate_hinted(&self.x, lo, &self.hint).0;
        // Mostly the interval is short and lies in one segment.
        let last = if hi < self.x[first + 1] {
            first
        } else {
            locate(&self.x, hi).0
        };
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
    #[serde(skip)]
    hint_x: IntervalHint,
    #[serde(skip)]
    hint_y: IntervalHint,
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
            hint_x: IntervalHint::default(),
            hint_y: IntervalHint::default(),
        })
    }

    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> f64 {
        let (index, fraction) = locate_hinted(&self.x, u, &self.hint_x);
        self.eval_segment_x(Segment { index, fraction }, v)
    }

    /// The value with `x` already located (a segment on a table with the same `x`
    /// breakpoints, see [`Table2::x`]).
    #[inline(always)]
    pub fn eval_segment_x(&self, sx: Segment, v: f64) -> f64 {
        let (i, fx) = (sx.index, sx.fraction);
        let (j, fy) = locate_hinted(&self.y, v, &self.hint_y);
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
    fn the_slope_is_the_segment_s_and_zero_where_the_ends_are_held() {
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 0.0]).unwrap();
        assert_eq!(t.value_and_slope(0.5), (15.0, 10.0));
        assert_eq!(t.value_and_slope(1.0), (20.0, -10.0));
        assert_eq!(t.value_and_slope(2.0), (10.0, -10.0));
        assert_eq!(t.value_and_slope(-1.0), (10.0, 0.0));
        assert_eq!(t.value_and_slope(3.0), (0.0, 0.0));
        assert_eq!(t.value_and_slope(0.0).1, 10.0);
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
    fn the_hint_never_changes_a_result() {
        let x = vec![0.0, 0.5, 0.6, 0.7, 0.8, 0.87, 0.92, 0.94, 0.96, 0.97, 1.0];
        let y: Vec<f64> = x.iter().map(|&v: &f64| (3.0 * v).sin()).collect();
        let t = Table1::new(x.clone(), y).unwrap();
        let mut probes: Vec<f64> = x.clone();
        probes.extend(x.iter().map(|b| b + 1e-12));
        probes.extend(x.iter().map(|b| b - 1e-12));
        probes.extend((0..=200).map(|k| -0.1 + 1.2 * k as f64 / 200.0));
        probes.push(f64::NAN);
        for &a in &probes {
            for &b in &probes {
                t.eval(a);
                let hinted = t.segment(b);
                let (index, fraction) = locate(&x, b);
                assert_eq!(hinted.index, index, "{b} after {a}");
                assert!(
                    hinted.fraction.to_bits() == fraction.to_bits(),
                    "{b} after {a}"
                );
            }
        }
        // The hint is no part of the table's value.
        let fresh = Table1::new(t.breakpoints().to_vec(), t.values().to_vec()).unwrap();
        assert_eq!(t, fresh);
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
