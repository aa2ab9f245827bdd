//! The natural cubic spline through the coarse knots (t_k, φ_k): C², exact at the knots,
//! φ″ = 0 at both ends. Solved once by the tridiagonal (Thomas) recursion, in order, so
//! the same bits on any thread count.

/// A natural cubic spline in t.
#[derive(Debug, Clone)]
pub(crate) struct Spline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl Spline {
    /// Through `(t[k], y[k])`; `t` strictly increasing, at least 2 knots (two knots: the
    /// straight line).
    pub(crate) fn natural(t: &[f64], y: &[f64]) -> Self {
        let n = t.len().min(y.len());
        let mut m = vec![0.0; n];
        if n >= 3 {
            // Rows 1..n−1 of h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k + h_k M_{k+1} = r_k.
            let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
            let mut c = vec![0.0; n]; // the eliminated super-diagonal
            let mut d = vec![0.0; n]; // the eliminated right-hand side
            for k in 1..n - 1 {
                let r = 6.0 * ((y[k + 1] - y[k]) / h[k] - (y[k] - y[k - 1]) / h[k - 1]);
                let diag = 2.0 * (h[k - 1] + h[k]) - h[k - 1] * c[k - 1];
                c[k] = h[k] / diag;
                d[k] = (r - h[k - 1] * d[k - 1]) / diag;
            }
            for k in (1..n - 1).rev() {
                m[k] = d[k] - c[k] * m[k + 1];
            }
        }
        Spline {
            t: t[..n].to_vec(),
            y: y[..n].to_vec(),
            m,
        }
    }

    /// The value on interval `k` (t_k ≤ t ≤ t_{k+1}) at `t`; exactly y_k at t_k and
    /// y_{k+1} at t_{k+1}.
    pub(crate) fn eval_in(&self, k: usize, t: f64) -> f64 {
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        if t == t0 {
            return self.y[k];
        }
        if t == t1 {
            return self.y[k + 1];
        }
        let h = t1 - t0;
        let a = (t1 - t) / h;
        let b = (t - t0) / h;
        a * self.y[k]
            + b * self.y[k + 1]
            + ((a * a * a - a) * self.m[k] + (b * b * b - b) * self.m[k + 1]) * h * h / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::Spline;

    /// Exact at the knots, C² (second differences across a knot agree), and a cubic
    /// with zero end curvature… a straight line and a sine are reproduced to O(h⁴).
    #[test]
    fn natural_spline_interpolates_and_is_c2() {
        let t: Vec<f64> = (0..21)
            .map(|i| f64::from(i) * 0.1 + 0.01 * f64::from(i % 3))
            .collect();
        let y: Vec<f64> = t.iter().map(|x: &f64| x.sin()).collect();
        let s = Spline::natural(&t, &y);
        for k in 0..t.len() - 1 {
            assert_eq!(s.eval_in(k, t[k]), y[k]);
            assert_eq!(s.eval_in(k, t[k + 1]), y[k + 1]);
            let mid = 0.5 * (t[k] + t[k + 1]);
            // Away from the natural ends, the error of a C² cubic spline is O(h⁴).
            if k >= 3 && k + 4 < t.len() {
                assert!((s.eval_in(k, mid) - mid.sin()).abs() < 1e-5, "{k}");
            }
        }
        // Second derivative continuous at an inner knot (one-sided differences).
        let e = 1e-4;
        let k = 10;
        let left = (s.eval_in(k - 1, t[k]) - 2.0 * s.eval_in(k - 1, t[k] - e)
            + s.eval_in(k - 1, t[k] - 2.0 * e))
            / (e * e);
        let right = (s.eval_in(k, t[k] + 2.0 * e) - 2.0 * s.eval_in(k, t[k] + e)
            + s.eval_in(k, t[k]))
            / (e * e);
        assert!((left - right).abs() < 1e-2, "{left} {right}");
        // A line stays a line.
        let line: Vec<f64> = t.iter().map(|x| 2.0 * x - 1.0).collect();
        let l = Spline::natural(&t, &line);
        assert!((l.eval_in(4, 0.45) - (2.0 * 0.45 - 1.0)).abs() < 1e-12);
        let two = Spline::natural(&[0.0, 2.0], &[1.0, 3.0]);
        assert!((two.eval_in(0, 0.5) - 1.5).abs() < 1e-15);
    }
}
