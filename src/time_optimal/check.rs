//! The check of a stage between its grid points: the largest usage of every limit over the
//! stage, and where it exceeds a limit (the places [`super::toppra`] adds cuts at).

use super::law::{Limit, StageLimit};
use super::spline::JointPath;
use super::toppra::{CutKind, Stage, CUT_TOLERANCE, RATE_POINTS};
use super::{Limits, RateLimit, TimingError};

/// What [`check_stage`] found: the limit closest to binding, and each excess over a limit
/// with its place σ in the stage's interior and its usage there.
#[derive(Debug, Clone)]
pub(super) struct StageCheck {
    pub(super) binding: StageLimit,
    pub(super) excess: Vec<(CutKind, f64, f64)>,
}

/// The largest |q̈_j|/a_j and |q̇_j|/v_j of each joint over a stage with (u, x_i), found
/// exactly: on each piece between knots q̈_j is a quadratic in σ; the candidates are the
/// piece's ends, the quadratic's vertex (for q̈) and roots (for q̇, whose square has
/// derivative 2q′·q̈ in s). A rate limit's usage √(x·w²)/max is sampled at
/// [`RATE_POINTS`] points and at the vertex of the parabola through the largest sample and
/// its neighbours (evaluated when the samples reach 99 % of the limit): w is any smooth
/// function, so this check is not exact; it is exact at the grid points.
pub(super) fn check_stage(
    path: &JointPath,
    st: &Stage,
    x0: f64,
    u: f64,
    limits: &Limits,
    rates: &[RateLimit<'_>],
) -> StageCheck {
    let mut binding = StageLimit {
        limit: Limit::Speed { joint: 1 },
        usage: f64::NEG_INFINITY,
    };
    let mut excess = Vec::new();
    let xs = |sigma: f64| (x0 + 2.0 * sigma * u).max(0.0);
    // The knot intervals the stage overlaps, as (interval, σ of its knot, σ range).
    let mut pieces = Vec::with_capacity(2);
    let n = path.knots().len();
    let end = st.s0 + st.delta;
    let mut k = path.interval(st.s0);
    loop {
        let offset = path.knot(k) - st.s0;
        let last = k + 2 >= n || path.knot(k + 1) >= end;
        let to = if last {
            st.delta
        } else {
            path.knot(k + 1) - st.s0
        };
        pieces.push((k, offset, offset.max(0.0), to));
        if last {
            break;
        }
        k += 1;
    }
    let mut cands = Vec::with_capacity(6);
    for j in 0..path.dof() {
        let (amax, vmax) = (limits.max_joint_acceleration[j], limits.max_joint_speed[j]);
        let mut best_acc = (f64::NEG_INFINITY, 0.0);
        let mut best_speed = (f64::NEG_INFINITY, 0.0);
        for &(k, offset, a, b) in &pieces {
            // In τ = σ − offset: q′ = d0 + m0·τ + dm·τ²/2, q″ = m0 + dm·τ,
            // x = x_k + 2u·τ, so q̈ = q′u + q″x = c0 + c1·τ + c2·τ².
            let (_, d0, m0, dm) = path.piece(k, j);
            let xk = x0 + 2.0 * u * offset;
            let (c0, c1, c2) = (u * d0 + m0 * xk, 3.0 * u * m0 + dm * xk, 2.5 * u * dm);
            let (ta, tb) = (a - offset, b - offset);
            cands.clear();
            cands.extend([ta, tb]);
            if c2 != 0.0 {
                cands.push(-c1 / (2.0 * c2));
            }
            cands.extend(quadratic_roots(c2, c1, c0).into_iter().flatten());
            for &tau in cands.iter().filter(|&&t| t >= ta && t <= tb) {
                let acc = c0 + tau * (c1 + tau * c2);
                let d1 = d0 + tau * (m0 + 0.5 * dm * tau);
                let speed = d1 * xs(tau + offset).sqrt();
                let (ua, us) = (acc.abs() / amax, speed.abs() / vmax);
                let sigma = tau + offset;
                if ua > best_acc.0 {
                    best_acc = (ua, sigma);
                }
                if us > best_speed.0 {
                    best_speed = (us, sigma);
                }
            }
        }
        for (kind, (usage, sigma)) in [
            (CutKind::Acceleration(j), best_acc),
            (CutKind::Speed(j), best_speed),
        ] {
            if usage > binding.usage {
                binding = StageLimit {
                    limit: kind.limit(),
                    usage,
                };
            }
            if usage > 1.0 + CUT_TOLERANCE {
                excess.push((kind, sigma, usage));
            }
        }
    }
    for (i, r) in rates.iter().enumerate() {
        let (usage, sigma, w2) = rate_usage(st, i, r, &xs);
        if usage > binding.usage {
            binding = StageLimit {
                limit: Limit::Rate { index: i },
                usage,
            };
        }
        if usage > 1.0 + CUT_TOLERANCE {
            excess.push((CutKind::Rate(i, w2), sigma, usage));
        }
    }
    StageCheck { binding, excess }
}

/// The largest usage √(x(σ)·w(σ)²)/max of rate limit `i` over a stage found by
/// [`check_stage`]'s sampling: (usage, σ, w² there).
fn rate_usage(st: &Stage, i: usize, r: &RateLimit<'_>, xs: &dyn Fn(f64) -> f64) -> (f64, f64, f64) {
    let w2 = &st.rate_w2[i];
    let step = st.delta / (RATE_POINTS - 1) as f64;
    let g: Vec<f64> = (0..RATE_POINTS)
        .map(|k| xs(k as f64 * step) * w2[k])
        .collect();
    let top = (0..RATE_POINTS).fold(0, |b, k| if g[k] > g[b] { k } else { b });
    let max2 = r.max * r.max;
    let mut best = (g[top], top as f64 * step, w2[top]);
    if g[top] >= 0.98 * max2 {
        // The parabola through the largest sample and its neighbours.
        let c = top.clamp(1, RATE_POINTS - 2);
        let (gl, gc, gr) = (g[c - 1], g[c], g[c + 1]);
        let curv = gl - 2.0 * gc + gr;
        if curv < 0.0 {
            let offset = 0.5 * (gl - gr) / curv;
            if offset.abs() < 1.0 {
                let sigma = (c as f64 + offset) * step;
                if let Ok(w2s) = rate_squared(r, st.s0 + sigma) {
                    let gs = xs(sigma) * w2s;
                    if gs > best.0 {
                        best = (gs, sigma, w2s);
                    }
                }
            }
        }
    }
    (best.0.sqrt() / r.max, best.1, best.2)
}

/// The real roots of c2·τ² + c1·τ + c0 (stable form), if any.
fn quadratic_roots(c2: f64, c1: f64, c0: f64) -> [Option<f64>; 2] {
    if c2 == 0.0 {
        return [(c1 != 0.0).then(|| -c0 / c1), None];
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
    if q == 0.0 {
        return [Some(0.0), None];
    }
    [Some(q / c2), Some(c0 / q)]
}

/// w(s)² of a rate limit; [`TimingError::NonFinite`] if it is not a finite number ≥ 0.
pub(super) fn rate_squared(r: &RateLimit<'_>, s: f64) -> Result<f64, TimingError> {
    let w = (r.rate)(s);
    if !(w.is_finite() && w >= 0.0) {
        return Err(TimingError::NonFinite {
            what: "rate",
            index: 0,
            value: w,
        });
    }
    Ok(w * w)
}

/// A first-order limit (a joint's speed, a rate) broken at an end by the path speed asked
/// for there: [`TimingError::EndSpeedOverLimit`].
pub(super) fn check_end_speeds(
    path: &JointPath,
    limits: &Limits,
    rates: &[RateLimit<'_>],
    grid: &[f64],
) -> Result<(), TimingError> {
    for (what, sdot, s) in [
        ("Limits::start_path_speed", limits.start_path_speed, grid[0]),
        (
            "Limits::end_path_speed",
            limits.end_path_speed,
            grid[grid.len() - 1],
        ),
    ] {
        if sdot == 0.0 {
            continue;
        }
        let p = path.evaluate(s);
        let joints = (0..path.dof()).map(|j| {
            (
                Limit::Speed { joint: j + 1 },
                p.dq[j].abs() * sdot,
                limits.max_joint_speed[j],
            )
        });
        let mut all: Vec<(Limit, f64, f64)> = joints.collect();
        for (i, r) in rates.iter().enumerate() {
            all.push((
                Limit::Rate { index: i },
                rate_squared(r, s)?.sqrt() * sdot,
                r.max,
            ));
        }
        if let Some(&(limit, value, max)) = all.iter().find(|(_, v, m)| v > &(m * (1.0 + 1e-12))) {
            return Err(TimingError::EndSpeedOverLimit {
                what,
                path_speed: sdot,
                limit,
                value,
                max,
            });
        }
    }
    Ok(())
}
