//! Contour lines of a scalar field on a rectangular grid by marching squares, joined into
//! polylines. Grid nodes holding NaN are outside the domain: cells touching them draw nothing,
//! so a line stops at the domain's edge.

use std::collections::HashMap;

/// `z[i * y.len() + j]` is the field at `(x[i], y[j])`.
#[derive(Clone, Debug)]
pub struct Grid {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl Grid {
    /// Samples `f` on the grid `x` × `y`.
    pub fn sample(x: Vec<f64>, y: Vec<f64>, f: impl Fn(f64, f64) -> f64) -> Grid {
        let z = x
            .iter()
            .flat_map(|&a| y.iter().map(move |&b| (a, b)))
            .map(|(a, b)| f(a, b))
            .collect();
        Grid { x, y, z }
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.z[i * self.y.len() + j]
    }
}

/// `n` evenly spaced values from `low` to `high` inclusive.
pub fn linspace(low: f64, high: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![low],
        _ => (0..n)
            .map(|k| low + (high - low) * k as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// The polylines along which the field equals `level`. A closed line repeats its first
/// point at the end.
pub fn contour_lines(grid: &Grid, level: f64) -> Vec<Vec<(f64, f64)>> {
    let (nx, ny) = (grid.x.len(), grid.y.len());
    if nx < 2 || ny < 2 || grid.z.len() != nx * ny {
        return Vec::new();
    }
    // A crossing lives on a grid edge; the edge's key is shared by the two cells beside it,
    // which is what joins their segments. Horizontal edge (i,j)-(i+1,j): even key; vertical
    // edge (i,j)-(i,j+1): odd key.
    let h_key = |i: usize, j: usize| 2 * (i * ny + j);
    let v_key = |i: usize, j: usize| 2 * (i * ny + j) + 1;
    let mut points: HashMap<usize, (f64, f64)> = HashMap::new();
    let mut segments: Vec<(usize, usize)> = Vec::new();

    for i in 0..nx - 1 {
        for j in 0..ny - 1 {
            // Corners counter-clockwise from the lower left.
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let z = corners.map(|(a, b)| grid.at(a, b));
            if z.iter().any(|v| !v.is_finite()) {
                continue;
            }
            // Edge k joins corner k and corner k+1.
            let edge_keys = [h_key(i, j), v_key(i + 1, j), h_key(i, j + 1), v_key(i, j)];
            let above = z.map(|v| v >= level);
            let mut crossed = [false; 4];
            for k in 0..4 {
                let (a, b) = (k, (k + 1) % 4);
                if above[a] != above[b] {
                    crossed[k] = true;
                    let t = (level - z[a]) / (z[b] - z[a]);
                    let (pa, pb) = (corners[a], corners[b]);
                    let p = (
                        grid.x[pa.0] + t * (grid.x[pb.0] - grid.x[pa.0]),
                        grid.y[pa.1] + t * (grid.y[pb.1] - grid.y[pa.1]),
                    );
                    points.insert(edge_keys[k], p);
                }
            }
            let edges: Vec<usize> = (0..4).filter(|&k| crossed[k]).collect();
            match edges.len() {
                2 => segments.push((edge_keys[edges[0]], edge_keys[edges[1]])),
                4 => {
                    // Saddle: corners 0 and 2 are on one side, 1 and 3 on the other. The cell
                    // centre decides which pair is connected through the middle.
                    let centre_above = z.iter().sum::<f64>() / 4.0 >= level;
                    if centre_above == above[0] {
                        // 0 and 2 connected: cut off corners 1 and 3.
                        segments.push((edge_keys[0], edge_keys[1]));
                        segments.push((edge_keys[2], edge_keys[3]));
                    } else {
                        segments.push((edge_keys[3], edge_keys[0]));
                        segments.push((edge_keys[1], edge_keys[2]));
                    }
                }
                _ => {}
            }
        }
    }
    join(&segments, &points)
}

/// Chains segments sharing an edge key into polylines.
fn join(segments: &[(usize, usize)], points: &HashMap<usize, (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut by_key: HashMap<usize, Vec<usize>> = HashMap::new();
    for (s, &(a, b)) in segments.iter().enumerate() {
        by_key.entry(a).or_default().push(s);
        by_key.entry(b).or_default().push(s);
    }
    let mut used = vec![false; segments.len()];
    // The next unused segment at `key`, and its other end.
    let step = |key: usize, used: &mut Vec<bool>| -> Option<usize> {
        let s = *by_key.get(&key)?.iter().find(|&&s| !used[s])?;
        used[s] = true;
        let (a, b) = segments[s];
        Some(if a == key { b } else { a })
    };
    let mut lines = Vec::new();
    for s in 0..segments.len() {
        if used[s] {
            continue;
        }
        used[s] = true;
        let (a, b) = segments[s];
        let mut forward = vec![a, b];
        while let Some(next) = step(*forward.last().unwrap_or(&b), &mut used) {
            forward.push(next);
        }
        let mut backward = Vec::new();
        let mut head = a;
        while let Some(next) = step(head, &mut used) {
            backward.push(next);
            head = next;
        }
        backward.reverse();
        backward.extend(forward);
        lines.push(
            backward
                .iter()
                .filter_map(|k| points.get(k).copied())
                .collect(),
        );
    }
    lines
}

/// Length of a polyline in the units of `scale`: each coordinate is divided by its scale, so
/// axes of different units (rpm, N.m) weigh alike.
pub fn polyline_length(line: &[(f64, f64)], scale: (f64, f64)) -> f64 {
    line.windows(2)
        .map(|w| ((w[1].0 - w[0].0) / scale.0).hypot((w[1].1 - w[0].1) / scale.1))
        .sum()
}

/// The point half way along a polyline (scaled as in [`polyline_length`]).
pub fn midpoint(line: &[(f64, f64)], scale: (f64, f64)) -> Option<(f64, f64)> {
    let half = polyline_length(line, scale) / 2.0;
    let mut walked = 0.0;
    for w in line.windows(2) {
        let d = ((w[1].0 - w[0].0) / scale.0).hypot((w[1].1 - w[0].1) / scale.1);
        if walked + d >= half && d > 0.0 {
            let t = (half - walked) / d;
            return Some((
                w[0].0 + t * (w[1].0 - w[0].0),
                w[0].1 + t * (w[1].1 - w[0].1),
            ));
        }
        walked += d;
    }
    line.first().copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_field_gives_one_straight_line() {
        // z = 2x + y crosses 3 along y = 3 - 2x; linear interpolation along edges is exact.
        let g = Grid::sample(linspace(0.0, 2.0, 21), linspace(0.0, 3.0, 31), |x, y| {
            2.0 * x + y
        });
        let lines = contour_lines(&g, 3.0);
        assert_eq!(lines.len(), 1);
        for &(x, y) in &lines[0] {
            assert!((2.0 * x + y - 3.0).abs() < 1e-12, "({x}, {y})");
        }
        // From the y = 0 border (x = 1.5) to the x = 0 border (y = 3).
        let ends = [lines[0][0], *lines[0].last().unwrap()];
        assert!(
            ends.iter()
                .any(|p| (p.0 - 1.5).abs() < 1e-12 && p.1.abs() < 1e-12)
        );
        assert!(
            ends.iter()
                .any(|p| p.0.abs() < 1e-12 && (p.1 - 3.0).abs() < 1e-12)
        );
    }

    #[test]
    fn a_circle_is_one_closed_loop_on_the_radius() {
        let g = Grid::sample(linspace(-2.0, 2.0, 81), linspace(-2.0, 2.0, 81), |x, y| {
            x * x + y * y
        });
        let lines = contour_lines(&g, 1.0);
        assert_eq!(lines.len(), 1);
        let line = &lines[0];
        assert_eq!(line.first(), line.last(), "closed");
        for &(x, y) in line {
            assert!((x.hypot(y) - 1.0).abs() < 2e-3, "({x}, {y})");
        }
        let length = polyline_length(line, (1.0, 1.0));
        assert!(
            (length - 2.0 * std::f64::consts::PI).abs() < 1e-2,
            "{length}"
        );
    }

    #[test]
    fn masked_nodes_cut_the_line() {
        // z = x, level 0.5, with the upper half of the domain masked out.
        let g = Grid::sample(linspace(0.0, 1.0, 11), linspace(0.0, 1.0, 11), |x, y| {
            if y > 0.5 { f64::NAN } else { x }
        });
        let lines = contour_lines(&g, 0.5);
        assert_eq!(lines.len(), 1);
        let top = lines[0].iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!((top - 0.5).abs() < 1e-12, "stops at the mask: {top}");
        assert!(contour_lines(&g, 5.0).is_empty(), "level outside the field");
    }

    #[test]
    fn saddles_give_two_separate_lines() {
        // z = x y has a saddle at the origin; level 0.25 gives two hyperbola branches.
        let g = Grid::sample(linspace(-1.0, 1.0, 40), linspace(-1.0, 1.0, 40), |x, y| {
            x * y
        });
        let lines = contour_lines(&g, 0.25);
        assert_eq!(lines.len(), 2);
        for line in &lines {
            assert!(line.iter().all(|p| p.0 * p.1 > 0.2));
        }
    }

    #[test]
    fn a_saddle_cell_is_split_by_its_centre_value() {
        // One cell, +1 on the diagonal corners and -1 on the others; centre value 0.
        let g = Grid::sample(vec![0.0, 1.0], vec![0.0, 1.0], |x, y| {
            if x == y { 1.0 } else { -1.0 }
        });
        // Level -0.5: the centre is above, so the +1 corners connect and the -1 corners are
        // cut off: (0.75, 0) pairs with (1, 0.25).
        let lines = contour_lines(&g, -0.5);
        assert_eq!(lines.len(), 2);
        assert!(
            lines
                .iter()
                .any(|l| l.contains(&(0.75, 0.0)) && l.contains(&(1.0, 0.25)))
        );
        // Level 0.5: the centre is below, the +1 corners are cut off: (0.25, 0) with (0, 0.25).
        let lines = contour_lines(&g, 0.5);
        assert_eq!(lines.len(), 2);
        assert!(
            lines
                .iter()
                .any(|l| l.contains(&(0.25, 0.0)) && l.contains(&(0.0, 0.25)))
        );
    }

    #[test]
    fn midpoint_is_half_way() {
        let line = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)];
        assert_eq!(midpoint(&line, (1.0, 1.0)), Some((2.0, 0.0)));
        // Scaled lengths 2 and 4: half way (3) is a quarter into the second segment.
        assert_eq!(midpoint(&line, (1.0, 0.5)), Some((2.0, 0.5)));
    }
}
