//! The QP of one SQP iteration: objective ½δᵀPδ + qᵀδ and constraints Aδ + s = b, s in
//! the cones, linearised at the current iterate (see the parent module for the formulas).

use super::super::context::Context;
use super::super::cost::Weights;
use super::super::{HoldTheta2, QpSettings, ResolverSettings};
use crate::arm::Arm;
use crate::joints::wrap_to_pi;
use crate::joints::{continue_from, representative_near};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use std::f64::consts::TAU;

/// Derivatives at one sample: g = ∂θ/∂φ, ω′, ω″.
pub(crate) type Derivs = ([f64; 7], f64, f64);

/// The iterate the QP is linearised at.
pub(crate) struct Linearisation<'a> {
    /// φ̄ (unwrapped).
    pub phi: &'a [f64],
    /// θ̄ per sample.
    pub joints: &'a [[f64; 7]],
    /// Derivatives per sample.
    pub derivs: &'a [Derivs],
    /// GK1 of the branch (∂θ2/∂φ).
    pub gk1: f64,
    /// The sample count N the cost is normalised to (see `cost`).
    pub n_ref: usize,
    /// Extra count of the last sample's ω (0 offline; see `cost::evaluate_window`).
    pub terminal: f64,
}

/// Upper-triangle triplets (row, column, value) of P, and q, before scaling.
pub(crate) struct Objective {
    pub p: Vec<(usize, usize, f64)>,
    pub q: Vec<f64>,
}

/// The objective of the QP in δ (unscaled: ½δᵀPδ + qᵀδ approximates the change of the
/// cost, plus the proximal term ρ Σ δ²).
pub(crate) fn objective(
    weights: &Weights,
    qs: &QpSettings,
    omega_ref: f64,
    lin: &Linearisation,
) -> Objective {
    let n = lin.phi.len();
    let scale = (lin.n_ref.max(2) - 1) as f64;
    let per_sample = 1.0 / lin.n_ref.max(1) as f64;
    let (derivs, joints, g1) = (lin.derivs, lin.joints, lin.gk1);
    let mut p_t: Vec<(usize, usize, f64)> = Vec::with_capacity(5 * n);
    let mut q = vec![0.0; n];
    let add_p = |r: usize, c: usize, v: f64, p_t: &mut Vec<(usize, usize, f64)>| {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        p_t.push((r, c, v));
    };
    for i in 0..n {
        let (_, w1, w2) = derivs[i];
        let mut c = weights.manipulability * per_sample / omega_ref;
        if i + 1 == n && lin.terminal > 0.0 {
            c *= 1.0 + lin.terminal;
        }
        q[i] -= c * w1;
        add_p(i, i, -c * w2.min(0.0) + 2.0 * qs.proximal, &mut p_t);
    }
    // Pair terms (δ_i, δ_{i+1}): c·(r + b δ_{i+1} − a δ_i)².
    let pair = |i: usize,
                c: f64,
                r: f64,
                a: f64,
                b: f64,
                q: &mut Vec<f64>,
                p_t: &mut Vec<(usize, usize, f64)>| {
        add_p(i, i, 2.0 * c * a * a, p_t);
        add_p(i + 1, i + 1, 2.0 * c * b * b, p_t);
        add_p(i, i + 1, -2.0 * c * a * b, p_t);
        q[i] -= 2.0 * c * r * a;
        q[i + 1] += 2.0 * c * r * b;
    };
    for i in 0..n.saturating_sub(1) {
        let (ga, _, _) = derivs[i];
        let (gb, _, _) = derivs[i + 1];
        for j in 0..7 {
            let c = weights.travel * scale * weights.joint_weights[j];
            if c > 0.0 {
                let r = wrap_to_pi(joints[i + 1][j] - joints[i][j]);
                pair(i, c, r, ga[j], gb[j], &mut q, &mut p_t);
            }
        }
        if weights.theta2_hold > 0.0 {
            let r = wrap_to_pi(joints[i + 1][1] - joints[i][1]);
            pair(i, weights.theta2_hold * scale, r, g1, g1, &mut q, &mut p_t);
        }
    }
    if weights.smoothness > 0.0 {
        let c = weights.smoothness * scale * scale * scale;
        let phi = lin.phi;
        for i in 1..n.saturating_sub(1) {
            let r = phi[i + 1] - 2.0 * phi[i] + phi[i - 1];
            let idx = [i - 1, i, i + 1];
            let v = [1.0, -2.0, 1.0];
            for a in 0..3 {
                q[idx[a]] += 2.0 * c * r * v[a];
                for b in a..3 {
                    add_p(idx[a], idx[b], 2.0 * c * v[a] * v[b], &mut p_t);
                }
            }
        }
    }
    Objective { p: p_t, q }
}

/// Scale the objective so that P's largest diagonal entry is 1: the terms grow like N and
/// N³, and Clarabel's absolute tolerances expect O(1) data (without this it stops with
/// InsufficientProgress from N ≈ 3000). Returns the divisor.
fn scale_objective(obj: &mut Objective) -> f64 {
    let p_scale = obj
        .p
        .iter()
        .filter(|(r, c, _)| r == c)
        .map(|e| e.2)
        .fold(0.0f64, f64::max)
        .max(1e-300);
    for e in &mut obj.p {
        e.2 /= p_scale;
    }
    for v in &mut obj.q {
        *v /= p_scale;
    }
    p_scale
}

/// Constraint triplets of A, b, and the number of equality rows (first).
struct Constraints {
    a: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    n_eq: usize,
    rows: usize,
}

/// What bounds the step: the DP's intervals, the trust region, the step length in time.
pub(crate) struct Bounds<'a> {
    /// Admissible interval per sample (unwrapped).
    pub intervals: &'a [[f64; 2]],
    /// Trust-region radius Δ, rad.
    pub trust: f64,
    /// Step durations t_{i+1} − t_i, s (one per step; samples need not be evenly
    /// spaced in time).
    pub steps: &'a [f64],
    /// The first `pinned` samples are fixed (δ = 0, equality rows).
    pub pinned: usize,
}

/// Zero cone (pinned samples, θ2 held exactly) first, then the inequalities: intervals ∩ trust region,
/// linearised joint limits, linearised joint-speed limits.
fn constraints(
    arm: &Arm,
    settings: &ResolverSettings,
    lin: &Linearisation,
    bounds: &Bounds,
) -> Constraints {
    let n = lin.phi.len();
    let (phi, joints, derivs, g1) = (lin.phi, lin.joints, lin.derivs, lin.gk1);
    let mut a_t: Vec<(usize, usize, f64)> = Vec::new();
    let mut b = Vec::new();
    let mut row = 0;
    for i in 0..bounds.pinned.min(n) {
        a_t.push((row, i, 1.0));
        b.push(0.0);
        row += 1;
    }
    if settings.hold_theta2 == HoldTheta2::Exact {
        for i in 0..n - 1 {
            let d2 = wrap_to_pi(joints[i + 1][1] - joints[i][1]);
            a_t.push((row, i + 1, g1));
            a_t.push((row, i, -g1));
            b.push(-d2);
            row += 1;
        }
    }
    let n_eq = row;
    for i in 0..n {
        let [lo, hi] = bounds.intervals[i];
        let up = (hi - phi[i]).min(bounds.trust).max(0.0);
        let dn = (phi[i] - lo).min(bounds.trust).max(0.0);
        a_t.push((row, i, 1.0));
        b.push(up);
        a_t.push((row + 1, i, -1.0));
        b.push(dn);
        row += 2;
    }
    // A limit as wide as the circle admits every angle at a sample; a narrower one holds
    // at most one representative of the wrapped joint. The rows use that representative
    // (the one nearest the interval when the iterate is outside), so that a limit shifted
    // past ±π (e.g. [2.5, 3.5]) is measured on the angle it contains, not on its wrap.
    for j in (0..7).filter(|&j| arm.limits()[j].max() - arm.limits()[j].min() < TAU) {
        let l = arm.limits()[j];
        let mid = 0.5 * (l.min() + l.max());
        for i in 0..n {
            let q = joints[i][j];
            let q = representative_near(q, mid, Some(l)).unwrap_or_else(|| continue_from(q, mid));
            let g = derivs[i].0[j];
            a_t.push((row, i, g));
            b.push(l.max() - q);
            a_t.push((row + 1, i, -g));
            b.push(q - l.min());
            row += 2;
        }
    }
    if let Some(vmax) = settings.qp.max_joint_speed {
        for i in 0..n.saturating_sub(1) {
            for j in (0..7).filter(|&j| vmax[j].is_finite()) {
                let lim = vmax[j] * bounds.steps[i];
                let (ga, gb) = (derivs[i].0[j], derivs[i + 1].0[j]);
                let r = wrap_to_pi(joints[i + 1][j] - joints[i][j]);
                a_t.push((row, i + 1, gb));
                a_t.push((row, i, -ga));
                b.push(lim - r);
                a_t.push((row + 1, i + 1, -gb));
                a_t.push((row + 1, i, ga));
                b.push(lim + r);
                row += 2;
            }
        }
    }
    Constraints {
        a: a_t,
        b,
        n_eq,
        rows: row,
    }
}

/// With a collision check, the linearised clearance rows d_i + (∂d/∂φ)_i δ_i ≥ d_min
/// ([`GridClearance::linear_rows`](super::super::clearance::GridClearance)), as
/// −(∂d/∂φ)_i δ_i ≤ d_i − d_min.
fn clearance_rows(ctx: &Context, lin: &Linearisation, con: &mut Constraints) {
    let Some(c) = &ctx.collision else {
        return;
    };
    for (i, slope, rhs) in c.linear_rows(lin.joints, lin.derivs) {
        con.a.push((con.rows, i, -slope));
        con.b.push(rhs);
        con.rows += 1;
    }
}

/// With the soft clearance cost on, its Gauss–Newton model
/// ([`GridClearance::soft_model`](super::super::clearance::GridClearance)) added to the
/// objective (before scaling).
fn soft_clearance(ctx: &Context, lin: &Linearisation, obj: &mut Objective) {
    let Some(c) = &ctx.collision else {
        return;
    };
    for (i, g, h) in c.soft_model(lin.joints, lin.derivs, lin.n_ref) {
        obj.q[i] += g;
        obj.p.push((i, i, h));
    }
}

/// Triplets → CSC, `m × n`: the matrix Clarabel's `CscMatrix::new_from_triplets` builds,
/// to the bit (entries in a stable order by (column, row), repeated entries summed left to
/// right), by a counting sort on the columns and a stable sort of each column's few rows.
/// Hand-written because the generic comparison sort there was ~10 % of an SQP iteration
/// (`perf record` of `cargo bench --bench resolver -- sqp_one`); tested against it.
fn csc(m: usize, n: usize, t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    // start[c]..start[c + 1]: the entries of column c.
    let mut start = vec![0usize; n + 1];
    for &(_, c, _) in &t {
        start[c + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut entries = vec![(0usize, 0.0f64); t.len()];
    for &(r, c, v) in &t {
        entries[next[c]] = (r, v);
        next[c] += 1;
    }
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(t.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
    colptr.push(0);
    for c in 0..n {
        let col = &mut entries[start[c]..start[c + 1]];
        col.sort_by_key(|e| e.0); // stable
        let first = rowval.len();
        for &(r, v) in col.iter() {
            match (rowval.len() > first).then(|| rowval[rowval.len() - 1]) {
                Some(last) if last == r => {
                    let at = nzval.len() - 1;
                    nzval[at] += v;
                }
                _ => {
                    rowval.push(r);
                    nzval.push(v);
                }
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The assembled QP, in Clarabel's form.
pub(crate) struct Model {
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
    /// Constraint rows.
    pub rows: usize,
    /// The curvature of a uniform shift of every δ_i relative to P's largest diagonal
    /// entry, 1ᵀP1 / (n · max_i P_ii), in [ε_mach, 1] ([`shift_curvature`]).
    pub shift_curvature: f64,
    /// Equality rows (the zero cone, first).
    pub equalities: usize,
    /// The factor from the QP's objective to the cost model's change, ½δᵀPδ + qᵀδ: the
    /// objective was divided by it ([`scale_objective`]). `None` when the objective is not
    /// the cost model alone (the acceleration slack's, minimised first).
    pub cost_scale: Option<f64>,
}

/// Assemble the QP of one iteration.
pub(crate) fn assemble(ctx: &Context, lin: &Linearisation, bounds: &Bounds) -> Model {
    let n = lin.phi.len();
    let mut obj = objective(ctx.weights, &ctx.settings.qp, ctx.omega_ref, lin);
    soft_clearance(ctx, lin, &mut obj);
    let scale = scale_objective(&mut obj);
    let mut con = constraints(ctx.arm, ctx.settings, lin, bounds);
    clearance_rows(ctx, lin, &mut con);
    model(obj, con, n, Some(scale))
}

/// The model of `obj` and `con` over `cols` variables: the equality rows first (zero
/// cone), then the inequalities (nonnegative cone); `cost_scale` as [`Model::cost_scale`].
fn model(obj: Objective, con: Constraints, cols: usize, cost_scale: Option<f64>) -> Model {
    let shift_curvature = shift_curvature(&obj.p, obj.q.len());
    let mut cones = Vec::new();
    if con.n_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(con.n_eq));
    }
    cones.push(SupportedConeT::NonnegativeConeT(con.rows - con.n_eq));
    Model {
        p: csc(cols, cols, obj.p),
        q: obj.q,
        a: csc(con.rows, cols, con.a),
        b: con.b,
        cones,
        rows: con.rows,
        shift_curvature,
        equalities: con.n_eq,
        cost_scale,
    }
}

/// 1ᵀP1 / (n · max_i P_ii) of the upper-triangle triplets `p` over `n` variables, clamped
/// to [ε_mach, 1]: the curvature of the model along δ = (1, …, 1) (a uniform shift of φ)
/// against its largest diagonal entry. The smoothness term, whose diagonal is the largest
/// (∝ w_φ·N³), is exactly flat along a shift (its stencil sums to 0), so this is the scale
/// of the curvature the ω, travel and proximal terms give the smooth directions a step
/// moves along (∝ 1/N): on Case 3 2.4e-6 at N = 1000, 2.9e-8 at 3000, 2.2e-10 at 10 000
/// (∝ N⁻⁴).
pub(crate) fn shift_curvature(p: &[(usize, usize, f64)], n: usize) -> f64 {
    let (mut sum, mut max_diag) = (0.0f64, 0.0f64);
    for &(r, c, v) in p {
        if r == c {
            sum += v;
            max_diag = max_diag.max(v);
        } else {
            sum += 2.0 * v;
        }
    }
    let k = sum / (n.max(1) as f64 * max_diag);
    if k.is_finite() {
        k.clamp(f64::EPSILON, 1.0)
    } else {
        1.0
    }
}

/// The joint-acceleration limit as one SQP iteration sees it.
pub(crate) struct AccelerationRows<'a> {
    /// Per sample: the first sample of its stencil and the weights c_ik of q̈_i = Σ c_ik u_k
    /// (`joint_trajectory::acceleration_stencils`).
    pub stencils: &'a [(usize, Vec<f64>)],
    /// Limit per joint, rad/s² (+∞: none).
    pub limit: [f64; 7],
    /// q̈ at the iterate, per sample, rad/s² (from the same stencils).
    pub current: &'a [[f64; 7]],
    /// The largest violation at the iterate, max |q̈_ij| / limit_j − 1, or 0 when none.
    pub violation: f64,
}

/// [`assemble`] with linearised rows on q̈ (|q̈̄_ij + Σ_k c_ik g_kj δ_k| ≤ limit_j, scaled by
/// the limit). Within the limit (violation 0) the rows are added as they are. When the
/// iterate breaks it, the rows are relaxed to limit_j·(1 + s) with one slack variable
/// 0 ≤ s ≤ the current violation (so δ = 0 stays feasible and no step is linearly worse),
/// and the QP minimises s first: the objective is scaled so that its largest possible
/// change within the trust region is 10⁻³ of the violation. The step is the first `n`
/// entries of the solution; the last is s.
pub(crate) fn assemble_with_acceleration(
    ctx: &Context,
    lin: &Linearisation,
    bounds: &Bounds,
    acc: &AccelerationRows,
) -> Model {
    let n = lin.phi.len();
    let mut obj = objective(ctx.weights, &ctx.settings.qp, ctx.omega_ref, lin);
    soft_clearance(ctx, lin, &mut obj);
    let scale = scale_objective(&mut obj);
    let mut con = constraints(ctx.arm, ctx.settings, lin, bounds);
    clearance_rows(ctx, lin, &mut con);
    let slack = acc.violation > 0.0;
    let s_col = n;
    let mut row = con.rows;
    for (i, (lo, c)) in acc.stencils.iter().enumerate() {
        if c.iter().all(|&w| w == 0.0) {
            continue; // q̈ ≡ 0 here (e.g. at rest at the ends)
        }
        for j in (0..7).filter(|&j| acc.limit[j].is_finite()) {
            let a = acc.limit[j];
            let r = acc.current[i][j] / a;
            for sign in [1.0, -1.0] {
                for (k, w) in c.iter().enumerate() {
                    let coef = sign * w * lin.derivs[lo + k].0[j] / a;
                    if coef != 0.0 {
                        con.a.push((row, lo + k, coef));
                    }
                }
                if slack {
                    con.a.push((row, s_col, -1.0));
                    con.b.push(1.0 - sign * r);
                } else {
                    // A row over the limit by round-off is held where it is.
                    con.b.push(r.abs().max(1.0) - sign * r);
                }
                row += 1;
            }
        }
    }
    let cols = if slack {
        // 0 ≤ s ≤ violation.
        con.a.push((row, s_col, -1.0));
        con.b.push(0.0);
        con.a.push((row + 1, s_col, 1.0));
        con.b.push(acc.violation);
        row += 2;
        // Minimise s first: the objective's change over the trust region is at most
        // B = Σ|q|·Δ + Σ|P|·Δ²; scale it to 10⁻³ of the violation.
        let d = bounds.trust;
        let b = obj.q.iter().map(|v| v.abs()).sum::<f64>() * d
            + obj.p.iter().map(|e| e.2.abs()).sum::<f64>() * d * d;
        let f = 1e-3 * acc.violation / b.max(1e-300);
        for e in &mut obj.p {
            e.2 *= f;
        }
        for v in &mut obj.q {
            *v *= f;
        }
        obj.q.push(1.0);
        n + 1
    } else {
        n
    };
    con.rows = row;
    model(obj, con, cols, (!slack).then_some(scale))
}

#[cfg(test)]
mod tests {
    use super::csc;
    use clarabel::algebra::CscMatrix;
    use rand::{Rng, SeedableRng};

    /// `csc` against Clarabel's `new_from_triplets`, to the bit, on random triplets with
    /// many repeated entries (in random order, so that the summation order shows), empty
    /// columns and rows, and no triplet at all.
    #[test]
    fn csc_is_new_from_triplets_to_the_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (m, n, count) in [(1, 1, 0), (5, 3, 40), (40, 60, 500), (300, 200, 3000)] {
            let t: Vec<(usize, usize, f64)> = (0..count)
                .map(|_| {
                    (
                        rng.gen_range(0..m),
                        rng.gen_range(0..n / 2 + 1).min(n - 1),
                        rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-8..8)),
                    )
                })
                .collect();
            let ours = csc(m, n, t.clone());
            let (i, j, v) = t.into_iter().fold(
                (Vec::new(), Vec::new(), Vec::new()),
                |(mut i, mut j, mut v), (r, c, x)| {
                    i.push(r);
                    j.push(c);
                    v.push(x);
                    (i, j, v)
                },
            );
            let theirs = CscMatrix::new_from_triplets(m, n, i, j, v);
            assert_eq!((ours.m, ours.n), (theirs.m, theirs.n));
            assert_eq!(ours.colptr, theirs.colptr, "{m}×{n}");
            assert_eq!(ours.rowval, theirs.rowval, "{m}×{n}");
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&ours.nzval), bits(&theirs.nzval), "{m}×{n}");
        }
    }
}
