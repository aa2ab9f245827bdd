//! Piecewise-cubic interpolation of `D` numbers per knot: the natural cubic spline
//! (second derivative zero at both ends) or, with all second derivatives zero, the
//! piecewise-linear interpolant. Components are independent.
//!
//! On segment [t_k, t_{k+1}] of length h, with a = (t_{k+1} − t)/h, b = (t − t_k)/h and
//! the knot second derivatives M:
//! y(t) = a·y_k + b·y_{k+1} + ((a³ − a)·M_k + (b³ − b)·M_{k+1})·h²/6.

/// Knots, values and second derivatives of a spline in `D` components.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spline<const D: usize> {
    times: Vec<f64>,
    values: Vec<[f64; D]>,
    second: Vec<[f64; D]>,
}

/// Where `t` lies: segment index and the weights (a, b) of its two knots.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Locus {
    /// Segment index k (knots k, k + 1).
    pub seg: usize,
    /// (t_{k+1} − t)/h.
    pub a: f64,
    /// (t − t_k)/h.
    pub b: f64,
    /// Segment length h.
    pub h: f64,
}

/// The segment of the strictly increasing `times` (≥ 2) holding `t` (the last knot ≤ t,
/// at most the last segment) and the weights. `t` is not checked against the span.
pub(crate) fn locate(times: &[f64], t: f64) -> Locus {
    let n = times.len();
    let seg = match times.partition_point(|&k| k <= t) {
        0 => 0,
        p => (p - 1).min(n - 2),
    };
    let (ta, tb) = (times[seg], times[seg + 1]);
    let h = tb - ta;
    Locus {
        seg,
        a: (tb - t) / h,
        b: (t - ta) / h,
        h,
    }
}

impl<const D: usize> Spline<D> {
    /// The natural cubic spline through `(times, values)` (times strictly increasing, ≥ 2).
    pub fn natural(times: Vec<f64>, values: Vec<[f64; D]>) -> Self {
        let second = natural_second_derivatives(&times, &values);
        Spline {
            times,
            values,
            second,
        }
    }

    /// The piecewise-linear interpolant of `(times, values)`.
    pub fn linear(times: Vec<f64>, values: Vec<[f64; D]>) -> Self {
        let second = vec![[0.0; D]; values.len()];
        Spline {
            times,
            values,
            second,
        }
    }

    /// Value, first and second derivative at `t` (inside the knot span).
    pub fn evaluate(&self, t: f64) -> ([f64; D], [f64; D], [f64; D]) {
        let Locus { seg, a, b, h } = locate(&self.times, t);
        let (ya, yb) = (&self.values[seg], &self.values[seg + 1]);
        let (ma, mb) = (&self.second[seg], &self.second[seg + 1]);
        let mut val = [0.0; D];
        let mut der = [0.0; D];
        let mut acc = [0.0; D];
        for c in 0..D {
            val[c] = a * ya[c]
                + b * yb[c]
                + ((a * a * a - a) * ma[c] + (b * b * b - b) * mb[c]) * h * h / 6.0;
            der[c] = (yb[c] - ya[c]) / h
                + (-(3.0 * a * a - 1.0) * ma[c] + (3.0 * b * b - 1.0) * mb[c]) * h / 6.0;
            acc[c] = a * ma[c] + b * mb[c];
        }
        (val, der, acc)
    }
}

/// Second derivatives of the natural cubic spline (M₀ = M_n = 0) through `(t, y)`, for each
/// component: the tridiagonal system solved by the Thomas algorithm (diagonally dominant,
/// so no pivoting is needed).
fn natural_second_derivatives<const D: usize>(t: &[f64], y: &[[f64; D]]) -> Vec<[f64; D]> {
    let n = t.len();
    let mut m = vec![[0.0; D]; n];
    if n < 3 {
        return m;
    }
    // Interior equations i = 1..n−2:
    // h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6(Δ_i − Δ_{i−1}).
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for c in 0..D {
        let k = n - 2;
        let mut diag = vec![0.0; k];
        let mut upper = vec![0.0; k];
        let mut rhs = vec![0.0; k];
        for j in 0..k {
            let i = j + 1;
            diag[j] = 2.0 * (h[i - 1] + h[i]);
            upper[j] = h[i];
            rhs[j] = 6.0 * ((y[i + 1][c] - y[i][c]) / h[i] - (y[i][c] - y[i - 1][c]) / h[i - 1]);
        }
        // Forward sweep (lower[j] = h[j] for row j, j ≥ 1).
        for j in 1..k {
            let w = h[j] / diag[j - 1];
            diag[j] -= w * upper[j - 1];
            rhs[j] -= w * rhs[j - 1];
        }
        let mut x = vec![0.0; k];
        x[k - 1] = rhs[k - 1] / diag[k - 1];
        for j in (0..k - 1).rev() {
            x[j] = (rhs[j] - upper[j] * x[j + 1]) / diag[j];
        }
        for j in 0..k {
            m[j + 1][c] = x[j];
        }
    }
    m
}
