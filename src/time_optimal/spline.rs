//! The geometric path q(s): a natural cubic spline per joint through the samples.
//!
//! On knot interval [s_k, s_{k+1}] of length h, with a = (s_{k+1} − s)/h, b = (s − s_k)/h
//! and the knot second derivatives M (M₀ = M_n = 0, the natural end conditions):
//!
//! q(s) = a·q_k + b·q_{k+1} + ((a³ − a)·M_k + (b³ − b)·M_{k+1})·h²/6,
//!
//! so q′ is quadratic and q″ = a·M_k + b·M_{k+1} linear in s on each interval, and q, q′,
//! q″ are continuous everywhere (C²). The spline passes through every sample exactly.

use super::TimingError;

/// A joint path q(s) through samples (s_k, q_k): a natural cubic spline per joint.
///
/// The numbers are interpolated as given: a revolute joint that crosses ±π must be
/// unwrapped first (e.g. with [`crate::joints::unwrap_angles`]), or the spline sees a 2π
/// step.
///
/// # Example
/// ```
/// use redres::time_optimal::JointPath;
/// // One joint along q = 2s: the spline of linear data is that line.
/// let s = [0.0, 0.5, 1.0];
/// let path = JointPath::new(&s, &[[0.0], [1.0], [2.0]]).unwrap();
/// let p = path.evaluate(0.3);
/// assert!((p.q[0] - 0.6).abs() < 1e-15 && (p.dq[0] - 2.0).abs() < 1e-15);
/// assert_eq!(p.ddq[0], 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JointPath {
    dof: usize,
    s: Vec<f64>,
    /// q at the knots, knot-major (`dof` numbers per knot).
    q: Vec<f64>,
    /// q″ at the knots, knot-major.
    m: Vec<f64>,
}

/// q, q′ = dq/ds and q″ = d²q/ds² of every joint at one path parameter s.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPoint {
    /// Joint values, rad.
    pub q: Vec<f64>,
    /// dq/ds.
    pub dq: Vec<f64>,
    /// d²q/ds².
    pub ddq: Vec<f64>,
}

/// Where s lies on the knots: interval k and the weights of its two knots.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Locus {
    k: usize,
    a: f64,
    b: f64,
    h: f64,
}

impl JointPath {
    /// The natural cubic spline through `q[k]` at `s[k]`: at least 2 samples, `s` strictly
    /// increasing, every number finite, every sample with the same number (≥ 1) of joints.
    pub fn new<Q: AsRef<[f64]>>(s: &[f64], q: &[Q]) -> Result<Self, TimingError> {
        let n = s.len();
        if n < 2 {
            return Err(TimingError::TooFewSamples { got: n });
        }
        if q.len() != n {
            return Err(TimingError::LengthMismatch {
                what: "joint samples",
                got: q.len(),
                expected: n,
            });
        }
        let dof = q[0].as_ref().len();
        if dof == 0 {
            return Err(TimingError::LengthMismatch {
                what: "joints of sample 0",
                got: 0,
                expected: 1,
            });
        }
        let mut flat = Vec::with_capacity(n * dof);
        for (k, (&sk, qk)) in s.iter().zip(q).enumerate() {
            let qk = qk.as_ref();
            if !sk.is_finite() {
                return Err(TimingError::NonFinite {
                    what: "s",
                    index: k,
                    value: sk,
                });
            }
            if k > 0 && !(sk > s[k - 1]) {
                return Err(TimingError::NotIncreasing {
                    what: "s",
                    index: k,
                    value: sk,
                    previous: s[k - 1],
                });
            }
            if qk.len() != dof {
                return Err(TimingError::LengthMismatch {
                    what: "joints of a sample",
                    got: qk.len(),
                    expected: dof,
                });
            }
            if let Some(j) = qk.iter().position(|v| !v.is_finite()) {
                return Err(TimingError::NonFinite {
                    what: "q",
                    index: k,
                    value: qk[j],
                });
            }
            flat.extend_from_slice(qk);
        }
        let m = natural_second_derivatives(s, &flat, dof);
        Ok(JointPath {
            dof,
            s: s.to_vec(),
            q: flat,
            m,
        })
    }

    /// The number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The knots s_k (the samples' path parameters).
    #[must_use]
    pub fn knots(&self) -> &[f64] {
        &self.s
    }

    /// The knots with each interval cut into `parts` equal pieces (`parts` ≥ 1; 1 gives the
    /// knots): a grid for [`parameterize`](super::parameterize).
    #[must_use]
    pub fn subdivided_grid(&self, parts: usize) -> Vec<f64> {
        let parts = parts.max(1);
        let mut g = Vec::with_capacity((self.s.len() - 1) * parts + 1);
        for w in self.s.windows(2) {
            for p in 0..parts {
                g.push(w[0] + (w[1] - w[0]) * p as f64 / parts as f64);
            }
        }
        g.push(self.s[self.s.len() - 1]);
        g
    }

    /// q, q′, q″ of every joint at `s` (clamped to the knot span).
    #[must_use]
    pub fn evaluate(&self, s: f64) -> PathPoint {
        let at = self.locate(s);
        let mut p = PathPoint {
            q: vec![0.0; self.dof],
            dq: vec![0.0; self.dof],
            ddq: vec![0.0; self.dof],
        };
        for j in 0..self.dof {
            let (q, dq, ddq) = self.joint(at, j);
            p.q[j] = q;
            p.dq[j] = dq;
            p.ddq[j] = ddq;
        }
        p
    }

    /// The interval holding `s` (clamped to the span) and its weights.
    pub(crate) fn locate(&self, s: f64) -> Locus {
        let n = self.s.len();
        let s = s.clamp(self.s[0], self.s[n - 1]);
        let k = match self.s.partition_point(|&x| x <= s) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        let h = self.s[k + 1] - self.s[k];
        Locus {
            k,
            a: (self.s[k + 1] - s) / h,
            b: (s - self.s[k]) / h,
            h,
        }
    }

    /// q, q′, q″ of joint `j` at a located s.
    pub(crate) fn joint(&self, at: Locus, j: usize) -> (f64, f64, f64) {
        let Locus { k, a, b, h } = at;
        let (i0, i1) = (k * self.dof + j, (k + 1) * self.dof + j);
        let (y0, y1, m0, m1) = (self.q[i0], self.q[i1], self.m[i0], self.m[i1]);
        let q = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dq = (y1 - y0) / h + (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        (q, dq, a * m0 + b * m1)
    }

    /// The knots strictly inside (lo, hi).
    pub(crate) fn knots_between(&self, lo: f64, hi: f64) -> &[f64] {
        let first = self.s.partition_point(|&x| x <= lo);
        let last = self.s.partition_point(|&x| x < hi);
        &self.s[first..last.max(first)]
    }
}

/// Second derivatives M of the natural cubic spline (M₀ = M_{n−1} = 0) through `(s, y)`,
/// each joint on its own: interior equations
/// h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k + h_k M_{k+1} = 6(Δ_k − Δ_{k−1}), a diagonally
/// dominant tridiagonal system solved by the Thomas algorithm (no pivoting needed).
fn natural_second_derivatives(s: &[f64], y: &[f64], dof: usize) -> Vec<f64> {
    let n = s.len();
    let mut m = vec![0.0; n * dof];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
    let rows = n - 2;
    let mut diag = vec![0.0; rows];
    let mut rhs = vec![0.0; rows];
    for j in 0..dof {
        let at = |k: usize| y[k * dof + j];
        for r in 0..rows {
            let k = r + 1;
            diag[r] = 2.0 * (h[k - 1] + h[k]);
            rhs[r] = 6.0 * ((at(k + 1) - at(k)) / h[k] - (at(k) - at(k - 1)) / h[k - 1]);
        }
        // Forward sweep: row r has h[r] below the diagonal and h[r + 1] above it.
        for r in 1..rows {
            let w = h[r] / diag[r - 1];
            diag[r] -= w * h[r];
            rhs[r] -= w * rhs[r - 1];
        }
        let mut next = 0.0;
        for r in (0..rows).rev() {
            let x = (rhs[r] - h[r + 1] * next) / diag[r];
            m[(r + 1) * dof + j] = x;
            next = x;
        }
    }
    m
}
