//! Pixel-space geometry: rectangles, the data-to-pixel frame of a chart,
//! clipping, dashing and thinning of polylines.

use plotters::prelude::*;

use super::axes::Axis;

/// An integer pixel rectangle (absolute backend coordinates).
#[derive(Debug, Clone, Copy)]
pub(super) struct IRect {
    pub(super) x: i32,
    pub(super) y: i32,
    pub(super) w: u32,
    pub(super) h: u32,
}

/// A pixel rectangle for clipping, y down.
#[derive(Debug, Clone, Copy)]
pub(super) struct PixRect {
    pub(super) x0: f64,
    pub(super) x1: f64,
    pub(super) y0: f64,
    pub(super) y1: f64,
}

/// Affine map from plotted coordinates to pixels, with the same corner
/// pixels as the plotters chart it was taken from.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) px: (f64, f64),
    pub(super) py: (f64, f64),
}

impl Frame {
    pub(super) fn from_chart<DB: DrawingBackend, X, Y>(
        chart: &ChartContext<DB, Cartesian2d<X, Y>>,
        x: &Axis,
        y: &Axis,
    ) -> Self
    where
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let a = chart.backend_coord(&(x.lo, y.lo));
        let b = chart.backend_coord(&(x.hi, y.hi));
        Frame {
            x: (x.lo, x.hi),
            y: (y.lo, y.hi),
            px: (a.0 as f64, b.0 as f64),
            py: (a.1 as f64, b.1 as f64),
        }
    }
    pub(super) fn px_of(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.px.0 + (x - self.x.0) / (self.x.1 - self.x.0) * (self.px.1 - self.px.0),
            self.py.0 + (y - self.y.0) / (self.y.1 - self.y.0) * (self.py.1 - self.py.0),
        )
    }
    pub(super) fn data_at(&self, px: f64, py: f64) -> (f64, f64) {
        (
            self.x.0 + (px - self.px.0) / (self.px.1 - self.px.0) * (self.x.1 - self.x.0),
            self.y.0 + (py - self.py.0) / (self.py.1 - self.py.0) * (self.y.1 - self.y.0),
        )
    }
    pub(super) fn rect(&self) -> PixRect {
        PixRect {
            x0: self.px.0.min(self.px.1),
            x1: self.px.0.max(self.px.1),
            y0: self.py.0.min(self.py.1),
            y1: self.py.0.max(self.py.1),
        }
    }
}

impl PixRect {
    pub(super) fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

pub(super) type Pt = (f64, f64);

/// Liang-Barsky: the part of segment a-b inside `r`, with the parameters
/// (t0, t1) of its ends along a-b.
fn clip_segment(a: Pt, b: Pt, r: &PixRect) -> Option<(Pt, Pt, f64, f64)> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - r.x0), (dx, r.x1 - a.0), (-dy, a.1 - r.y0), (dy, r.y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0, t1))
}

/// The parts of a polyline inside `r`.
pub(super) fn clip_polyline(pts: &[Pt], r: &PixRect) -> Vec<Vec<Pt>> {
    let mut out: Vec<Vec<Pt>> = Vec::new();
    let mut current: Vec<Pt> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((p, q, t0, t1)) => {
                if current.is_empty() || t0 > 0.0 {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    }
                    current = vec![p];
                }
                current.push(q);
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Cut a pixel-space polyline into dashes of `on` px separated by `off` px.
pub(super) fn dash_polyline(pts: &[Pt], on: f64, off: f64) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut drawing = true;
    let mut left = on;
    let mut current = match pts.first() {
        Some(&p) => vec![p],
        None => return out,
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut pos = 0.0;
        while len - pos > left {
            pos += left;
            let t = pos / len;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if drawing {
                current.push(p);
                out.push(std::mem::take(&mut current));
                left = off;
            } else {
                current = vec![p];
                left = on;
            }
            drawing = !drawing;
        }
        left -= len - pos;
        if drawing {
            current.push(b);
        }
    }
    if drawing && current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Drop points closer than `min_px` to the last kept one (keeps both ends):
/// a dense curve rounded to whole pixels would otherwise look jagged (the
/// thick-line outline of plotters puts miter spikes at the tiny kinks).
pub(super) fn simplify(pts: &[Pt], min_px: f64) -> Vec<Pt> {
    let mut out: Vec<Pt> = Vec::with_capacity(pts.len());
    for (i, &p) in pts.iter().enumerate() {
        let far = out
            .last()
            .is_none_or(|q: &Pt| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) >= min_px * min_px);
        if far || i + 1 == pts.len() {
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_and_dashing() {
        let r = PixRect {
            x0: 0.0,
            x1: 10.0,
            y0: 0.0,
            y1: 10.0,
        };
        // in, out through the top, back in: two pieces
        let pieces = clip_polyline(&[(1.0, 5.0), (5.0, -5.0), (9.0, 5.0)], &r);
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().flatten().all(|&p| r.contains(p)));
        let dashes = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], 9.0, 6.0);
        assert_eq!(dashes.len(), 7);
        assert!((dashes[0][1].0 - 9.0).abs() < 1e-9 && (dashes[1][0].0 - 15.0).abs() < 1e-9);
    }
}
