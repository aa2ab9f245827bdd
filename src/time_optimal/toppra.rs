//! TOPP-RA on a grid: the stage constraints, the closed-form two-variable projection, the
//! backward and forward passes, and the exact check between grid points that adds cuts.
//! The method and its guarantees are stated in the [module docs](super).

use super::law::{Limit, StageLimit, TimeLaw};
use super::spline::JointPath;
use super::{Limits, TimingError};

/// Relative excess over a limit, between grid points, that triggers a cut.
const CUT_TOLERANCE: f64 = 1e-9;
/// Relative excess accepted when the rounds run out (else [`TimingError::GridTooCoarse`]).
pub(crate) const TOLERANCE: f64 = 1e-7;
/// Refinement rounds at most.
const MAX_ROUNDS: usize = 10;
/// Slack of each constraint in the forward pass, relative to its own size.
const SLACK: f64 = 1e-12;

/// One linear constraint p·u + r·x ≤ b on a stage's (u, x).
#[derive(Debug, Clone, Copy)]
struct Row {
    p: f64,
    r: f64,
    b: f64,
}

/// A stage [s_i, s_i + Δ]: its cuts and its constraints (every limit at σ = 0 and σ = Δ,
/// each cut's limit at its σ).
#[derive(Debug, Clone)]
struct Stage {
    s0: f64,
    delta: f64,
    cuts: Vec<Cut>,
    rows: Vec<Row>,
}

/// One limit (joint `joint`, from 0; speed or acceleration) kept at σ inside a stage.
#[derive(Debug, Clone, Copy)]
struct Cut {
    sigma: f64,
    joint: usize,
    speed: bool,
}

/// The time-optimal time law of `path` under `limits` on `grid` (strictly increasing,
/// from the path's first knot to its last; e.g. [`JointPath::knots`]).
///
/// See the [module docs](super) for the method; the result keeps every limit between grid
/// points too, within 1e-7 relative (usually 1e-9).
pub fn parameterize(
    path: &JointPath,
    limits: &Limits,
    grid: &[f64],
) -> Result<TimeLaw, TimingError> {
    limits.validate(path.dof())?;
    check_grid(path, grid)?;
    let speed2: Vec<f64> = limits.max_joint_speed.iter().map(|v| v * v).collect();
    let mut stages: Vec<Stage> = grid
        .windows(2)
        .map(|w| {
            let delta = w[1] - w[0];
            Stage {
                s0: w[0],
                delta,
                cuts: Vec::new(),
                rows: Vec::new(),
            }
        })
        .collect();
    for st in &mut stages {
        st.rows = stage_rows(path, st, limits, &speed2);
    }
    let x_start = limits.start_path_speed * limits.start_path_speed;
    let x_end = limits.end_path_speed * limits.end_path_speed;
    let mut rounds = 0;
    loop {
        let sets = controllable_sets(&stages, grid, x_end, limits.end_path_speed)?;
        let (lo0, hi0) = sets[0];
        if x_start > hi0 * (1.0 + 1e-12) {
            return Err(TimingError::StartTooFast {
                requested: limits.start_path_speed,
                max: hi0.sqrt(),
            });
        }
        if x_start < lo0 * (1.0 - 1e-12) {
            return Err(TimingError::EndUnreachable {
                requested: limits.end_path_speed,
                index: 0,
                s: grid[0],
            });
        }
        let x = forward(&stages, &sets, x_start);
        // (joint, kind, s, usage) of the largest excess between grid points.
        let mut worst: Option<(usize, &'static str, f64, f64)> = None;
        let mut binding = Vec::with_capacity(stages.len());
        let mut cuts = 0;
        for (i, st) in stages.iter_mut().enumerate() {
            let u = (x[i + 1] - x[i]) / (2.0 * st.delta);
            let check = check_stage(path, st, x[i], u, limits);
            binding.push(check.binding);
            let before = st.cuts.len();
            for &(joint, kind, sigma, usage) in &check.excess {
                if worst.is_none_or(|w| usage > w.3) {
                    worst = Some((joint, kind, st.s0 + sigma, usage));
                }
                let cut = Cut {
                    sigma,
                    joint: joint - 1,
                    speed: kind == "speed",
                };
                add_cut(&mut st.cuts, cut, st.delta);
            }
            if st.cuts.len() > before {
                cuts += st.cuts.len() - before;
                st.rows = stage_rows(path, st, limits, &speed2);
            }
        }
        match worst {
            Some(_) if cuts > 0 && rounds < MAX_ROUNDS => rounds += 1,
            Some((joint, kind, s, usage)) if usage > 1.0 + TOLERANCE => {
                return Err(TimingError::GridTooCoarse {
                    joint,
                    kind,
                    s,
                    usage,
                    rounds,
                });
            }
            _ => return time_law(grid, &x, binding, rounds),
        }
    }
}

/// Add a cut, with cuts of the same limit toward its two neighbours (the stage's ends and
/// that limit's other cuts; at 1/2, 3/4, 7/8 of the way): where the excess sits next to an
/// active point, the next round's excess lies about halfway to it, so these save rounds.
/// Cuts within 1e-9·Δ of a point already there are not added.
fn add_cut(cuts: &mut Vec<Cut>, cut: Cut, delta: f64) {
    let mut seen: Vec<f64> = cuts
        .iter()
        .filter(|c| c.joint == cut.joint && c.speed == cut.speed)
        .map(|c| c.sigma)
        .chain([0.0, delta])
        .collect();
    let sigma = cut.sigma;
    let left = seen
        .iter()
        .copied()
        .filter(|&p| p < sigma)
        .fold(0.0, f64::max);
    let right = seen
        .iter()
        .copied()
        .filter(|&p| p > sigma)
        .fold(delta, f64::min);
    let mut push = |p: f64| {
        if !seen.iter().any(|&q| (q - p).abs() <= 1e-9 * delta) {
            seen.push(p);
            cuts.push(Cut { sigma: p, ..cut });
        }
    };
    push(sigma);
    for f in [0.5, 0.75, 0.875] {
        push(sigma + (left - sigma) * f);
        push(sigma + (right - sigma) * f);
    }
}

fn check_grid(path: &JointPath, grid: &[f64]) -> Result<(), TimingError> {
    if grid.len() < 2 {
        return Err(TimingError::TooFewSamples { got: grid.len() });
    }
    for (k, &g) in grid.iter().enumerate() {
        if !g.is_finite() {
            return Err(TimingError::NonFinite {
                what: "grid",
                index: k,
                value: g,
            });
        }
        if k > 0 && !(g > grid[k - 1]) {
            return Err(TimingError::NotIncreasing {
                what: "grid",
                index: k,
                value: g,
                previous: grid[k - 1],
            });
        }
    }
    let knots = path.knots();
    let (start, end) = (knots[0], knots[knots.len() - 1]);
    let (first, last) = (grid[0], grid[grid.len() - 1]);
    if first != start || last != end {
        return Err(TimingError::GridEnds {
            first,
            last,
            start,
            end,
        });
    }
    Ok(())
}

/// The constraints of a stage on (u, x) = (u_i, x_i), at σ = 0 and σ = Δ for every joint
/// and at each cut for its joint: ±[(q′ + 2σq″)·u + q″·x] ≤ a_j and
/// 2σq′²·u + q′²·x ≤ v_j², plus x ≥ 0.
fn stage_rows(path: &JointPath, st: &Stage, limits: &Limits, speed2: &[f64]) -> Vec<Row> {
    let mut rows = Vec::with_capacity(6 * path.dof() + 2 * st.cuts.len() + 1);
    rows.push(Row {
        p: 0.0,
        r: -1.0,
        b: 0.0,
    });
    let mut push = |sigma: f64, j: usize, speed: bool, acceleration: bool| {
        let (_, d1, d2) = path.joint(path.locate(st.s0 + sigma), j);
        if acceleration {
            let (p, r, a) = (d1 + 2.0 * sigma * d2, d2, limits.max_joint_acceleration[j]);
            rows.push(Row { p, r, b: a });
            rows.push(Row { p: -p, r: -r, b: a });
        }
        let w = d1 * d1;
        if speed && w > 0.0 {
            rows.push(Row {
                p: 2.0 * sigma * w,
                r: w,
                b: speed2[j],
            });
        }
    };
    for sigma in [0.0, st.delta] {
        for j in 0..path.dof() {
            push(sigma, j, true, true);
        }
    }
    for c in &st.cuts {
        push(c.sigma, c.joint, c.speed, !c.speed);
    }
    rows
}

/// Tighten [lo, hi] by c·x ≤ d; `false` if it cannot hold (c = 0, d < 0).
fn bound(lo: &mut f64, hi: &mut f64, c: f64, d: f64) -> bool {
    if c > 0.0 {
        *hi = hi.min(d / c);
    } else if c < 0.0 {
        *lo = lo.max(d / c);
    } else if d < 0.0 {
        return false;
    }
    true
}

/// The projection on x of {(u, x): rows} (Fourier–Motzkin on u): `None` if empty. Each
/// pair of rows bounding u from above (p_k > 0) and from below (p_l < 0) gives
/// (p_k·r_l − p_l·r_k)·x ≤ p_k·b_l − p_l·b_k; rows without u bound x directly.
fn project(rows: &[Row]) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut ok = true;
    for rk in rows {
        if rk.p == 0.0 {
            ok &= bound(&mut lo, &mut hi, rk.r, rk.b);
        } else if rk.p > 0.0 {
            for rl in rows.iter().filter(|r| r.p < 0.0) {
                let c = rk.p * rl.r - rl.p * rk.r;
                let d = rk.p * rl.b - rl.p * rk.b;
                ok &= bound(&mut lo, &mut hi, c, d);
            }
        }
    }
    if !ok {
        return None;
    }
    if lo > hi {
        // Rounding of a set reduced to one point.
        if lo - hi <= 1e-12 * hi.abs().max(lo.abs()).max(f64::MIN_POSITIVE) {
            lo = hi;
        } else {
            return None;
        }
    }
    Some((lo, hi))
}

/// The rows of a stage that can bind, into `out`: those not satisfied on the whole box
/// x ∈ [0, x_cap], u ∈ [(lo − x_cap)/2Δ, hi/2Δ] that holds the stage's polygon (x_cap the
/// tightest bound on x alone; x + 2Δu ∈ [lo, hi]). A row satisfied on the box is redundant
/// on the polygon, so the projection is unchanged; without a bound on x alone, all rows.
fn prune(rows: &[Row], lo: f64, hi: f64, two_delta: f64, out: &mut Vec<Row>) {
    out.clear();
    let x_cap = rows
        .iter()
        .filter(|r| r.p == 0.0 && r.r > 0.0)
        .map(|r| r.b / r.r)
        .fold(f64::INFINITY, f64::min);
    if !x_cap.is_finite() {
        out.extend_from_slice(rows);
        return;
    }
    let (u_lo, u_hi) = ((lo - x_cap) / two_delta, hi / two_delta);
    out.extend(rows.iter().filter(|r| {
        let u = if r.p > 0.0 { u_hi } else { u_lo };
        let x = if r.r > 0.0 { x_cap } else { 0.0 };
        r.p == 0.0 || r.p * u + r.r * x > r.b
    }));
}

/// The controllable sets K_0..K_N, backward from K_N = {x_end}.
fn controllable_sets(
    stages: &[Stage],
    grid: &[f64],
    x_end: f64,
    end_speed: f64,
) -> Result<Vec<(f64, f64)>, TimingError> {
    let n = stages.len();
    let mut sets = vec![(0.0, 0.0); n + 1];
    sets[n] = (x_end, x_end);
    let mut rows = Vec::new();
    for i in (0..n).rev() {
        let st = &stages[i];
        let (lo, hi) = sets[i + 1];
        let two_delta = 2.0 * st.delta;
        prune(&st.rows, lo, hi, two_delta, &mut rows);
        rows.push(Row {
            p: two_delta,
            r: 1.0,
            b: hi,
        });
        rows.push(Row {
            p: -two_delta,
            r: -1.0,
            b: -lo,
        });
        let Some((lo_i, hi_i)) = project(&rows) else {
            return Err(TimingError::EndUnreachable {
                requested: end_speed,
                index: i,
                s: grid[i],
            });
        };
        if !hi_i.is_finite() {
            return Err(TimingError::Unbounded {
                from: grid[i],
                to: grid[i + 1],
            });
        }
        sets[i] = (lo_i.max(0.0), hi_i);
    }
    Ok(sets)
}

/// The greedy forward pass: x_0 = x_start (clamped into K_0 if it exceeds it by rounding
/// only), then the largest admissible u_i keeping x_{i+1} in K_{i+1}.
fn forward(stages: &[Stage], sets: &[(f64, f64)], x_start: f64) -> Vec<f64> {
    let mut x = Vec::with_capacity(stages.len() + 1);
    x.push(x_start.clamp(sets[0].0, sets[0].1));
    for (i, st) in stages.iter().enumerate() {
        let xi = x[i];
        let mut u_hi = f64::INFINITY;
        for row in &st.rows {
            if row.p > 0.0 {
                let slack = SLACK * (row.b.abs() + (row.r * xi).abs());
                u_hi = u_hi.min((row.b - row.r * xi + slack) / row.p);
            }
        }
        let (lo, hi) = sets[i + 1];
        let two_delta = 2.0 * st.delta;
        let next = (xi + two_delta * u_hi.min((hi - xi) / two_delta)).clamp(lo, hi);
        x.push(next);
    }
    x
}

/// What [`check_stage`] found: the limit closest to binding, and each excess over a limit
/// with its place σ in the stage's interior.
struct StageCheck {
    binding: StageLimit,
    excess: Vec<(usize, &'static str, f64, f64)>,
}

/// The largest |q̈_j|/a_j and |q̇_j|/v_j of each joint over a stage with (u, x_i), found
/// exactly: on each piece between knots q̈_j is a quadratic in σ; the candidates are the
/// piece's ends, the quadratic's vertex (for q̈) and roots (for q̇, whose square has
/// derivative 2q′·q̈ in s).
fn check_stage(path: &JointPath, st: &Stage, x0: f64, u: f64, limits: &Limits) -> StageCheck {
    let mut breaks = vec![0.0];
    breaks.extend(
        path.knots_between(st.s0, st.s0 + st.delta)
            .iter()
            .map(|k| k - st.s0),
    );
    breaks.push(st.delta);
    let mut binding = StageLimit {
        limit: Limit::Speed { joint: 1 },
        usage: f64::NEG_INFINITY,
    };
    let mut excess = Vec::new();
    let mut cands = Vec::with_capacity(8);
    for j in 0..path.dof() {
        let (amax, vmax) = (limits.max_joint_acceleration[j], limits.max_joint_speed[j]);
        // (q̈, q̇) at σ.
        let eval = |sigma: f64| {
            let (_, d1, d2) = path.joint(path.locate(st.s0 + sigma), j);
            let xs = (x0 + 2.0 * sigma * u).max(0.0);
            (d1 * u + d2 * xs, d1 * xs.sqrt())
        };
        let mut best_acc = (f64::NEG_INFINITY, 0.0);
        let mut best_speed = (f64::NEG_INFINITY, 0.0);
        for w in breaks.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = b - a;
            cands.clear();
            cands.extend([a, b]);
            let (f0, fm, f1) = (eval(a).0, eval(a + 0.5 * len).0, eval(b).0);
            let c2 = 2.0 * (f0 - 2.0 * fm + f1) / (len * len);
            let c1 = (f1 - f0) / len - c2 * len;
            if c2 != 0.0 {
                cands.push(a - c1 / (2.0 * c2));
            }
            cands.extend(
                quadratic_roots(c2, c1, f0)
                    .into_iter()
                    .flatten()
                    .map(|r| a + r),
            );
            for &sigma in cands.iter().filter(|&&c| c >= a && c <= b) {
                let (acc, speed) = eval(sigma);
                let (ua, us) = (acc.abs() / amax, speed.abs() / vmax);
                if ua > best_acc.0 {
                    best_acc = (ua, sigma);
                }
                if us > best_speed.0 {
                    best_speed = (us, sigma);
                }
            }
        }
        for (kind, (usage, sigma), limit) in [
            (
                "acceleration",
                best_acc,
                Limit::Acceleration { joint: j + 1 },
            ),
            ("speed", best_speed, Limit::Speed { joint: j + 1 }),
        ] {
            if usage > binding.usage {
                binding = StageLimit { limit, usage };
            }
            if usage > 1.0 + CUT_TOLERANCE {
                excess.push((j + 1, kind, sigma, usage));
            }
        }
    }
    StageCheck { binding, excess }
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

/// The time law of x on the grid; [`TimingError::Stalled`] if a stage starts and ends at
/// rest (its time would be infinite).
fn time_law(
    grid: &[f64],
    x: &[f64],
    binding: Vec<StageLimit>,
    rounds: usize,
) -> Result<TimeLaw, TimingError> {
    let sdot: Vec<f64> = x.iter().map(|x| x.max(0.0).sqrt()).collect();
    let mut t = Vec::with_capacity(grid.len());
    t.push(0.0);
    let mut sddot = Vec::with_capacity(grid.len() - 1);
    for i in 0..grid.len() - 1 {
        let delta = grid[i + 1] - grid[i];
        let mean = sdot[i] + sdot[i + 1];
        if !(mean > 0.0) {
            return Err(TimingError::Stalled {
                from: grid[i],
                to: grid[i + 1],
            });
        }
        sddot.push((x[i + 1] - x[i]) / (2.0 * delta));
        t.push(t[i] + 2.0 * delta / mean);
    }
    Ok(TimeLaw {
        s: grid.to_vec(),
        sdot,
        sddot,
        t,
        binding,
        rounds,
    })
}
