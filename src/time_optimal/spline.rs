//! The geometric path q(s): a natural cubic spline per joint through the samples.
//!
//! On knot interval [s_k, s_{k+1}] of length h, with a = (s_{k+1} − s)/h, b = (s − s_k)/h
//! and the knot second derivatives M (M₀ = M_n = 0, the natural end conditions):
//!
//! q(s) = a·q_k + b·q_{k+1} + ((a³ − a)·M_k + (b³ − b)·M_{k+1})·h²/6,
//!
//! so q′ is quadratic and q″ = a·M_k + b·M_{k+1} linear in s on each interval, and q, q′,
//! q″ are continuous everywhere (C²). The spline passes through every sample exactly.
//!
//! The end conditions ([`Ends`]): natural (M₀ = M_n = 0, the default, as `toppra`'s
//! `bc_type = "natural"`), or not-a-knot (q‴ continuous at the second and the last but one
//! knot). A natural spline is O(h²) near the ends of a path whose q″ is not 0 there, a
//! not-a-knot spline O(h⁴) everywhere: the one to use when the samples come from a smooth
//! function evaluated exactly (the resolved path, [`retime`](super::retime)).

use super::TimingError;

/// The end conditions of a [`JointPath`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ends {
    /// q″ = 0 at both ends.
    #[default]
    Natural,
    /// q‴ continuous at the second and the last but one knot (with 3 samples: the parabola
    /// through them; with 2: the line).
    NotAKnot,
}

/// A joint path q(s) through samples (s_k, q_k): a cubic spline per joint (natural by
/// default, [`Ends`]).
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
        Self::with_ends(s, q, Ends::Natural)
    }

    /// The cubic spline through `q[k]` at `s[k]` with the end conditions `ends` (the
    /// samples as for [`Self::new`]).
    ///
    /// ```
    /// use redres::time_optimal::{Ends, JointPath};
    /// // A cubic is its own not-a-knot spline (not its natural one).
    /// let s: Vec<f64> = (0..6).map(|k| k as f64 * 0.2).collect();
    /// let q: Vec<[f64; 1]> = s.iter().map(|&s| [s * s * s]).collect();
    /// let p = JointPath::with_ends(&s, &q, Ends::NotAKnot).unwrap().evaluate(0.1);
    /// assert!((p.q[0] - 1e-3).abs() < 1e-15 && (p.ddq[0] - 0.6).abs() < 1e-12);
    /// ```
    pub fn with_ends<Q: AsRef<[f64]>>(s: &[f64], q: &[Q], ends: Ends) -> Result<Self, TimingError> {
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
        let m = second_derivatives(s, &flat, dof, ends);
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

    /// Joint `j` on knot interval `k` as polynomials in τ = s − s_k ∈ [0, h]:
    /// (h, q′(s_k), q″(s_k), dq″/ds), so that q′ = q′(s_k) + q″(s_k)·τ + (dq″/ds)·τ²/2 and
    /// q″ = q″(s_k) + (dq″/ds)·τ.
    pub(crate) fn piece(&self, k: usize, j: usize) -> (f64, f64, f64, f64) {
        let h = self.s[k + 1] - self.s[k];
        let (i0, i1) = (k * self.dof + j, (k + 1) * self.dof + j);
        let (y0, y1, m0, m1) = (self.q[i0], self.q[i1], self.m[i0], self.m[i1]);
        let d0 = (y1 - y0) / h - (2.0 * m0 + m1) * h / 6.0;
        (h, d0, m0, (m1 - m0) / h)
    }

    /// The knot interval holding `s` (clamped to the span; a knot opens its interval).
    pub(crate) fn interval(&self, s: f64) -> usize {
        let n = self.s.len();
        match self.s.partition_point(|&x| x <= s) {
            0 => 0,
            p => (p - 1).min(n - 2),
        }
    }

    /// The knot s_k.
    pub(crate) fn knot(&self, k: usize) -> f64 {
        self.s[k]
    }
}

/// Second derivatives M of the cubic spline through `(s, y)` with end conditions `ends`,
/// each joint on its own. Interior equations
/// h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k + h_k M_{k+1} = 6(Δ_k − Δ_{k−1}); natural:
/// M₀ = M_{n−1} = 0; not-a-knot: M₀ = ((h₀ + h₁)M₁ − h₀M₂)/h₁ (and its mirror at the end)
/// substituted into the first (last) equation. Either way a diagonally dominant
/// tridiagonal system, solved by the Thomas algorithm (no pivoting needed).
fn second_derivatives(s: &[f64], y: &[f64], dof: usize, ends: Ends) -> Vec<f64> {
    let n = s.len();
    let mut m = vec![0.0; n * dof];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
    let at = |k: usize, j: usize| y[k * dof + j];
    if n == 3 && ends == Ends::NotAKnot {
        // The parabola: q″ = 2 × the second divided difference, everywhere.
        for j in 0..dof {
            let d = ((at(2, j) - at(1, j)) / h[1] - (at(1, j) - at(0, j)) / h[0]) / (h[0] + h[1]);
            for k in 0..3 {
                m[k * dof + j] = 2.0 * d;
            }
        }
        return m;
    }
    let rows = n - 2;
    // Row r (knot r + 1): sub[r]·M_r + diag[r]·M_{r+1} + sup[r]·M_{r+2}.
    let mut sub: Vec<f64> = (0..rows).map(|r| h[r]).collect();
    let mut diag: Vec<f64> = (0..rows).map(|r| 2.0 * (h[r] + h[r + 1])).collect();
    let mut sup: Vec<f64> = (0..rows).map(|r| h[r + 1]).collect();
    if ends == Ends::NotAKnot {
        let (h0, h1) = (h[0], h[1]);
        diag[0] = (h0 + h1) * (h0 + 2.0 * h1) / h1;
        sup[0] = (h1 * h1 - h0 * h0) / h1;
        sub[0] = 0.0;
        let (a, b) = (h[n - 3], h[n - 2]);
        let last = rows - 1;
        sub[last] = (a * a - b * b) / a;
        diag[last] = (a + b) * (2.0 * a + b) / a;
        sup[last] = 0.0;
    }
    let mut d = vec![0.0; rows];
    let mut rhs = vec![0.0; rows];
    for j in 0..dof {
        for r in 0..rows {
            let k = r + 1;
            rhs[r] =
                6.0 * ((at(k + 1, j) - at(k, j)) / h[k] - (at(k, j) - at(k - 1, j)) / h[k - 1]);
        }
        d.copy_from_slice(&diag);
        // Forward sweep.
        for r in 1..rows {
            let w = sub[r] / d[r - 1];
            d[r] -= w * sup[r - 1];
            rhs[r] -= w * rhs[r - 1];
        }
        let mut next = 0.0;
        for r in (0..rows).rev() {
            let x = (rhs[r] - sup[r] * next) / d[r];
            m[(r + 1) * dof + j] = x;
            next = x;
        }
        if ends == Ends::NotAKnot {
            let (m1, m2) = (m[dof + j], m[2 * dof + j]);
            m[j] = ((h[0] + h[1]) * m1 - h[0] * m2) / h[1];
            let (a, b) = (h[n - 3], h[n - 2]);
            let (mb, ma) = (m[(n - 2) * dof + j], m[(n - 3) * dof + j]);
            m[(n - 1) * dof + j] = ((a + b) * mb - b * ma) / a;
        }
    }
    m
}
