//! TOPP-RA on a grid: the stage constraints, the closed-form two-variable projection, the
//! backward and forward passes, and the check between grid points that adds cuts
//! ([`super::check`]). The method and its guarantees are stated in the [module docs](super).

use super::check::{check_end_speeds, check_stage, rate_squared, StageCheck};
use super::law::{Limit, StageLimit, TimeLaw};
use super::spline::JointPath;
use super::{Limits, RateLimit, TimingError};

/// Relative excess over a limit, between grid points, that triggers a cut.
pub(super) const CUT_TOLERANCE: f64 = 1e-9;
/// Relative excess accepted when the rounds run out (else [`TimingError::GridTooCoarse`]).
pub(crate) const TOLERANCE: f64 = 1e-7;
/// Refinement rounds at most.
const MAX_ROUNDS: usize = 10;
/// Slack of each constraint in the forward pass, relative to its own size.
const SLACK: f64 = 1e-12;
/// Points per stage (σ = kΔ/(RATE_POINTS − 1)) where each rate limit's w² is sampled.
pub(super) const RATE_POINTS: usize = 5;

/// One linear constraint p·u + r·x ≤ b on a stage's (u, x).
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) p: f64,
    pub(super) r: f64,
    pub(super) b: f64,
}

/// A stage [s_i, s_i + Δ]: its cuts, its constraints (every limit at σ = 0 and σ = Δ, each
/// cut's limit at its σ) and each rate limit's w² at [`RATE_POINTS`] points.
#[derive(Debug, Clone)]
pub(super) struct Stage {
    pub(super) s0: f64,
    pub(super) delta: f64,
    cuts: Vec<Cut>,
    rows: Vec<Row>,
    pub(super) rate_w2: Vec<[f64; RATE_POINTS]>,
    /// The last check: (x_i, x_{i+1}, cuts then, its result), reused while they stay.
    checked: Option<(f64, f64, usize, StageCheck)>,
    /// The last projection: (K_{i+1}, rows then, K_i), reused while they stay.
    projected: Option<Projected>,
}

/// A stage's last projection: K_{i+1}, its row count then, and K_i.
type Projected = ((f64, f64), usize, (f64, f64));

/// Which limit a cut keeps: a joint's speed or acceleration (joint from 0), or rate limit
/// `index` with its w² at the cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum CutKind {
    Speed(usize),
    Acceleration(usize),
    Rate(usize, f64),
}

impl CutKind {
    /// The same limit (the w² of a rate cut aside).
    fn same_limit(self, other: CutKind) -> bool {
        match (self, other) {
            (CutKind::Speed(a), CutKind::Speed(b))
            | (CutKind::Acceleration(a), CutKind::Acceleration(b))
            | (CutKind::Rate(a, _), CutKind::Rate(b, _)) => a == b,
            _ => false,
        }
    }

    /// The limit, as reported (joints 1-based).
    pub(super) fn limit(self) -> Limit {
        match self {
            CutKind::Speed(j) => Limit::Speed { joint: j + 1 },
            CutKind::Acceleration(j) => Limit::Acceleration { joint: j + 1 },
            CutKind::Rate(i, _) => Limit::Rate { index: i },
        }
    }
}

/// One limit kept at σ inside a stage.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cut {
    pub(super) sigma: f64,
    pub(super) kind: CutKind,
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
    parameterize_with(path, limits, &[], grid)
}

/// [`parameterize`] with first-order limits on other quantities too ([`RateLimit`]: e.g.
/// the TCP's speed, |w(s)|·ṡ ≤ max). Their binding stages are reported as
/// [`Limit::Rate`] with their index in `rates`.
pub fn parameterize_with(
    path: &JointPath,
    limits: &Limits,
    rates: &[RateLimit<'_>],
    grid: &[f64],
) -> Result<TimeLaw, TimingError> {
    limits.validate(path.dof())?;
    for (i, r) in rates.iter().enumerate() {
        if !(r.max > 0.0) {
            return Err(TimingError::InvalidLimit {
                what: "RateLimit::max",
                index: i,
                value: r.max,
            });
        }
    }
    check_grid(path, grid)?;
    let speed2: Vec<f64> = limits.max_joint_speed.iter().map(|v| v * v).collect();
    let mut stages = Vec::with_capacity(grid.len() - 1);
    for w in grid.windows(2) {
        let delta = w[1] - w[0];
        let mut rate_w2 = Vec::with_capacity(rates.len());
        for r in rates.iter() {
            let mut w2 = [0.0; RATE_POINTS];
            // A limit of +∞ is none: its rate is not evaluated.
            for (k, slot) in w2.iter_mut().enumerate().filter(|_| r.max.is_finite()) {
                let sigma = delta * k as f64 / (RATE_POINTS - 1) as f64;
                *slot = rate_squared(r, w[0] + sigma)?;
            }
            rate_w2.push(w2);
        }
        stages.push(Stage {
            s0: w[0],
            delta,
            cuts: Vec::new(),
            rows: Vec::new(),
            rate_w2,
            checked: None,
            projected: None,
        });
    }
    for st in &mut stages {
        st.rows = stage_rows(path, st, limits, &speed2, rates);
    }
    check_end_speeds(path, limits, rates, grid)?;
    let x_start = limits.start_path_speed * limits.start_path_speed;
    let x_end = limits.end_path_speed * limits.end_path_speed;
    let mut rounds = 0;
    loop {
        let sets = controllable_sets(&mut stages, grid, x_end, limits.end_path_speed)?;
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
        // (limit, s, usage) of the largest excess between grid points.
        let mut worst: Option<(Limit, f64, f64)> = None;
        let mut binding = Vec::with_capacity(stages.len());
        let mut cuts = 0;
        for (i, st) in stages.iter_mut().enumerate() {
            // The same x at both ends and no new cut since: the same check.
            let check = match st.checked.take() {
                Some((a, b, n, c)) if a == x[i] && b == x[i + 1] && n == st.cuts.len() => c,
                _ => {
                    let u = (x[i + 1] - x[i]) / (2.0 * st.delta);
                    check_stage(path, st, x[i], u, limits, rates)
                }
            };
            binding.push(check.binding);
            let before = st.cuts.len();
            for &(kind, sigma, usage) in &check.excess {
                if worst.is_none_or(|w| usage > w.2) {
                    worst = Some((kind.limit(), st.s0 + sigma, usage));
                }
                add_cut(st, Cut { sigma, kind }, rates)?;
            }
            if st.cuts.len() > before {
                cuts += st.cuts.len() - before;
                for k in before..st.cuts.len() {
                    let c = st.cuts[k];
                    cut_rows(path, st.s0, c, limits, &speed2, rates, &mut st.rows);
                }
            }
            st.checked = Some((x[i], x[i + 1], st.cuts.len(), check));
        }
        match worst {
            Some(_) if cuts > 0 && rounds < MAX_ROUNDS => rounds += 1,
            Some((limit, s, usage)) if usage > 1.0 + TOLERANCE => {
                return Err(TimingError::GridTooCoarse {
                    limit,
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
/// Cuts within 1e-9·Δ of a point already there are not added. A rate cut's w² is
/// evaluated at each point added.
fn add_cut(st: &mut Stage, cut: Cut, rates: &[RateLimit<'_>]) -> Result<(), TimingError> {
    let delta = st.delta;
    let mut seen: Vec<f64> = st
        .cuts
        .iter()
        .filter(|c| c.kind.same_limit(cut.kind))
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
    let mut points = vec![sigma];
    for f in [0.5, 0.75, 0.875] {
        points.push(sigma + (left - sigma) * f);
        points.push(sigma + (right - sigma) * f);
    }
    for p in points {
        if seen.iter().any(|&q| (q - p).abs() <= 1e-9 * delta) {
            continue;
        }
        seen.push(p);
        let kind = match cut.kind {
            CutKind::Rate(i, w2) if p == sigma => CutKind::Rate(i, w2),
            CutKind::Rate(i, _) => CutKind::Rate(i, rate_squared(&rates[i], st.s0 + p)?),
            k => k,
        };
        st.cuts.push(Cut { sigma: p, kind });
    }
    Ok(())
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

/// The constraints of a stage on (u, x) = (u_i, x_i) at σ = 0 and σ = Δ for every limit
/// (its cuts add theirs, [`cut_rows`]): ±[(q′ + 2σq″)·u + q″·x] ≤ a_j,
/// 2σq′²·u + q′²·x ≤ v_j² and 2σw²·u + w²·x ≤ max² of a rate limit, plus x ≥ 0. A limit
/// that is +∞ gives no row.
fn stage_rows(
    path: &JointPath,
    st: &Stage,
    limits: &Limits,
    speed2: &[f64],
    rates: &[RateLimit<'_>],
) -> Vec<Row> {
    let mut rows = Vec::with_capacity(6 * path.dof() + 2 * rates.len() + 1);
    rows.push(Row {
        p: 0.0,
        r: -1.0,
        b: 0.0,
    });
    for (k, sigma) in [(0, 0.0), (RATE_POINTS - 1, st.delta)] {
        for j in 0..path.dof() {
            joint_rows(
                path,
                st.s0,
                sigma,
                j,
                (true, true),
                limits,
                speed2,
                &mut rows,
            );
        }
        for (i, r) in rates.iter().enumerate() {
            first_order(sigma, st.rate_w2[i][k], r.max * r.max, &mut rows);
        }
    }
    rows
}

/// The row of a first-order limit w²·x(σ) ≤ b (none if w = 0 or b = +∞).
fn first_order(sigma: f64, w2: f64, b: f64, rows: &mut Vec<Row>) {
    if w2 > 0.0 && b.is_finite() {
        rows.push(Row {
            p: 2.0 * sigma * w2,
            r: w2,
            b,
        });
    }
}

/// Joint `j`'s speed and/or acceleration rows at σ of the stage from `s0`.
#[allow(clippy::too_many_arguments)]
fn joint_rows(
    path: &JointPath,
    s0: f64,
    sigma: f64,
    j: usize,
    (speed, acceleration): (bool, bool),
    limits: &Limits,
    speed2: &[f64],
    rows: &mut Vec<Row>,
) {
    let (_, d1, d2) = path.joint(path.locate(s0 + sigma), j);
    let a = limits.max_joint_acceleration[j];
    if acceleration && a.is_finite() {
        let (p, r) = (d1 + 2.0 * sigma * d2, d2);
        rows.push(Row { p, r, b: a });
        rows.push(Row { p: -p, r: -r, b: a });
    }
    if speed {
        first_order(sigma, d1 * d1, speed2[j], rows);
    }
}

/// The rows of one cut.
fn cut_rows(
    path: &JointPath,
    s0: f64,
    c: Cut,
    limits: &Limits,
    speed2: &[f64],
    rates: &[RateLimit<'_>],
    rows: &mut Vec<Row>,
) {
    match c.kind {
        CutKind::Speed(j) => joint_rows(path, s0, c.sigma, j, (true, false), limits, speed2, rows),
        CutKind::Acceleration(j) => {
            joint_rows(path, s0, c.sigma, j, (false, true), limits, speed2, rows);
        }
        CutKind::Rate(i, w2) => {
            let m = rates[i].max;
            first_order(c.sigma, w2, m * m, rows);
        }
    }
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
pub(super) fn project(rows: &[Row]) -> Option<(f64, f64)> {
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

/// The controllable sets K_0..K_N, backward from K_N = {x_end}. A stage whose rows and
/// K_{i+1} are those of the last round keeps its K_i (the same numbers).
fn controllable_sets(
    stages: &mut [Stage],
    grid: &[f64],
    x_end: f64,
    end_speed: f64,
) -> Result<Vec<(f64, f64)>, TimingError> {
    let n = stages.len();
    let mut sets = vec![(0.0, 0.0); n + 1];
    sets[n] = (x_end, x_end);
    let mut rows = Vec::new();
    for i in (0..n).rev() {
        let st = &mut stages[i];
        let (lo, hi) = sets[i + 1];
        if let Some((next, count, set)) = st.projected {
            if next == (lo, hi) && count == st.rows.len() {
                sets[i] = set;
                continue;
            }
        }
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
        st.projected = Some(((lo, hi), st.rows.len(), sets[i]));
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
