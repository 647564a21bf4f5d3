//! Zero-level contours of a sampled field, by marching squares.

use std::collections::HashMap;

/// The zero-level contour of `field` sampled on the nx*ny grid with nodes at
/// linspace(x.0, x.1, nx) x linspace(y.0, y.1, ny) (row-major, index
/// iy*nx + ix), by marching squares: a crossing lies on each grid edge whose
/// two samples have different signs (>= 0 vs < 0), placed by linear
/// interpolation; an edge with a non-finite sample has no crossing; saddle
/// cells are resolved with the cell-centre mean. Returns polylines in data
/// coordinates, chained through shared edges; a closed loop repeats its first
/// point at the end. Inconsistent input (length, grid smaller than 2 x 2)
/// gives no contour.
pub fn zero_contour(field: &[f64], nx: usize, ny: usize, x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    if nx < 2 || ny < 2 || nx.checked_mul(ny) != Some(field.len()) {
        return Vec::new();
    }
    let dx = (x.1 - x.0) / (nx - 1) as f64;
    let dy = (y.1 - y.0) / (ny - 1) as f64;
    let at = |ix: usize, iy: usize| field[iy * nx + ix];
    // edge keys: 2*node for the edge to the right (+x), 2*node+1 for the edge up (+y)
    let mut points: HashMap<usize, (f64, f64)> = HashMap::new();
    let mut crossing = |key: usize, (ix0, iy0): (usize, usize), (ix1, iy1): (usize, usize)| -> Option<usize> {
        let a = at(ix0, iy0);
        let b = at(ix1, iy1);
        if !a.is_finite() || !b.is_finite() || (a >= 0.0) == (b >= 0.0) {
            return None;
        }
        let t = a / (a - b);
        let px = x.0 + (ix0 as f64 + t * (ix1 as f64 - ix0 as f64)) * dx;
        let py = y.0 + (iy0 as f64 + t * (iy1 as f64 - iy0 as f64)) * dy;
        points.entry(key).or_insert((px, py));
        Some(key)
    };
    let mut segments: Vec<(usize, usize)> = Vec::new();
    for iy in 0..ny - 1 {
        for ix in 0..nx - 1 {
            let n = iy * nx + ix;
            let bottom = crossing(2 * n, (ix, iy), (ix + 1, iy));
            let right = crossing(2 * (n + 1) + 1, (ix + 1, iy), (ix + 1, iy + 1));
            let top = crossing(2 * (n + nx), (ix, iy + 1), (ix + 1, iy + 1));
            let left = crossing(2 * n + 1, (ix, iy), (ix, iy + 1));
            let found: Vec<usize> = [bottom, right, top, left].into_iter().flatten().collect();
            match found.len() {
                2 => segments.push((found[0], found[1])),
                4 => {
                    let (b, r, t, l) = (found[0], found[1], found[2], found[3]);
                    let v00 = at(ix, iy);
                    let centre = 0.25 * (v00 + at(ix + 1, iy) + at(ix + 1, iy + 1) + at(ix, iy + 1));
                    if (centre >= 0.0) == (v00 >= 0.0) {
                        // v00 and v11 connect through the centre: cut off v10 and v01
                        segments.push((b, r));
                        segments.push((t, l));
                    } else {
                        segments.push((l, b));
                        segments.push((r, t));
                    }
                }
                _ => {}
            }
        }
    }
    // chain segments through shared edge crossings (each crossing has at most 2)
    let mut by_key: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, &(a, b)) in segments.iter().enumerate() {
        by_key.entry(a).or_default().push(i);
        by_key.entry(b).or_default().push(i);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut chain = std::collections::VecDeque::from([segments[start].0, segments[start].1]);
        let mut closed = false;
        for forward in [true, false] {
            if closed {
                break;
            }
            loop {
                let end = if forward { chain.back() } else { chain.front() };
                let Some(&end) = end else { break };
                let next = by_key
                    .get(&end)
                    .and_then(|segs| segs.iter().copied().find(|&s| !used[s]));
                let Some(s) = next else { break };
                used[s] = true;
                let other = if segments[s].0 == end {
                    segments[s].1
                } else {
                    segments[s].0
                };
                if forward {
                    chain.push_back(other);
                } else {
                    chain.push_front(other);
                }
                if chain.front() == chain.back() {
                    closed = true;
                    break;
                }
            }
        }
        lines.push(chain.iter().filter_map(|k| points.get(k).copied()).collect());
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::linspace;

    #[test]
    fn zero_contour_of_a_circle_is_within_half_a_cell() {
        let (n, r) = (61, 0.63);
        let g = linspace(-1.0, 1.0, n);
        let h = 2.0 / (n - 1) as f64;
        let mut f = Vec::new();
        for &y in &g {
            for &x in &g {
                f.push(x * x + y * y - r * r);
            }
        }
        let lines = zero_contour(&f, n, n, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(lines.len(), 1, "one closed loop");
        let line = &lines[0];
        assert!(line.len() > 100);
        assert_eq!(line.first(), line.last(), "closed");
        for &(x, y) in line {
            let d = ((x * x + y * y).sqrt() - r).abs();
            assert!(d < 0.5 * h, "point ({x}, {y}) is {d} off the circle");
        }
        // a non-finite stripe cuts the loop open, never crosses it
        let mut g2 = f.clone();
        for iy in 0..n {
            g2[iy * n + n / 2] = f64::NAN;
        }
        let lines = zero_contour(&g2, n, n, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(lines.len(), 2);
        for l in &lines {
            assert!(l.iter().all(|&(x, _)| (x.abs()) > h * 0.99));
        }
        assert!(zero_contour(&f, n, n + 1, (-1.0, 1.0), (-1.0, 1.0)).is_empty());
    }
}
