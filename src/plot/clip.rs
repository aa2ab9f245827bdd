//! Preparing a series for drawing: split at non-finite points, decimate per pixel column,
//! clip to the plot rectangle, join clipped pieces back into runs.

/// The plot rectangle in data coordinates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rect2 {
    pub(super) x0: f64,
    pub(super) x1: f64,
    pub(super) y0: f64,
    pub(super) y1: f64,
}

impl Rect2 {
    pub(super) fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// Liang-Barsky clipping of the segment a-b.
    pub(super) fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<[(f64, f64); 2]> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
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
        Some([
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        ])
    }
}

/// Keep, of each run of consecutive points in the same pixel column, the first, the
/// lowest, the highest and the last (in their order): the drawn polyline is unchanged to
/// the pixel, spikes included, and has ≤ 4 points per column.
pub(super) fn decimate(points: &[(f64, f64)], x0: f64, x1: f64, width_px: u32) -> Vec<(f64, f64)> {
    if points.len() <= 4 * width_px as usize || !(x1 > x0) {
        return points.to_vec();
    }
    let scale = f64::from(width_px) / (x1 - x0);
    let column = |x: f64| ((x - x0) * scale).floor();
    let mut out = Vec::new();
    let mut i = 0;
    while i < points.len() {
        let col = column(points[i].0);
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j + 1 < points.len() && column(points[j + 1].0) == col {
            j += 1;
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
        }
        let mut idx = [i, lo, hi, j];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
        i = j + 1;
    }
    out
}

/// Consecutive pieces that share end points, joined into polylines.
pub(super) fn join_pieces(pieces: &[[(f64, f64); 2]]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for [a, b] in pieces {
        match out.last_mut() {
            Some(run) if run.last() == Some(a) => run.push(*b),
            _ => out.push(vec![*a, *b]),
        }
    }
    out
}

/// Maximal runs of finite points.
pub(super) fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}
