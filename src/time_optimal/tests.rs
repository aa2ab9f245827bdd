use super::*;
use std::f64::consts::PI;

/// One joint along q = L·s, s ∈ [0, 1], on `n` + 1 evenly spaced samples.
fn line(length: f64, n: usize) -> JointPath {
    let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let q: Vec<[f64; 1]> = s.iter().map(|&s| [length * s]).collect();
    JointPath::new(&s, &q).unwrap()
}

/// Seven joints along smooth curves with several zero-inertia points (q′_j = 0) each.
fn curve(n: usize) -> JointPath {
    let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let q: Vec<[f64; 7]> = s
        .iter()
        .map(|&s| {
            let mut q = [0.0; 7];
            for (j, qj) in q.iter_mut().enumerate() {
                let f = 1.0 + j as f64 * 0.5;
                *qj = 0.8 * (2.0 * PI * f * s + j as f64).sin() + 0.3 * (j as f64 - 3.0) * s;
            }
            q
        })
        .collect();
    JointPath::new(&s, &q).unwrap()
}

fn curve_limits() -> Limits {
    Limits::new(
        vec![1.0, 1.2, 0.9, 1.5, 2.0, 1.1, 1.3],
        vec![2.0, 3.0, 2.5, 4.0, 3.5, 2.2, 5.0],
    )
}

/// The largest |dq_j|/v_j and |ddq_j|/a_j by central differences of q(s(t)) on `m` + 1
/// evenly spaced times.
fn finite_difference_usage(
    path: &JointPath,
    law: &TimeLaw,
    limits: &Limits,
    m: usize,
) -> (f64, f64) {
    let dt = law.duration() / m as f64;
    let q: Vec<Vec<f64>> = (0..=m)
        .map(|k| path.joint_state(law.state_at(k as f64 * dt)).q)
        .collect();
    let (mut speed, mut acc) = (0.0f64, 0.0f64);
    for k in 1..m {
        for j in 0..path.dof() {
            let dq = (q[k + 1][j] - q[k - 1][j]) / (2.0 * dt);
            let ddq = (q[k + 1][j] - 2.0 * q[k][j] + q[k - 1][j]) / (dt * dt);
            speed = speed.max(dq.abs() / limits.max_joint_speed[j]);
            acc = acc.max(ddq.abs() / limits.max_joint_acceleration[j]);
        }
    }
    (speed, acc)
}

/// The fraction of `m` + 1 evenly spaced times where some limit is used to within 1 %
/// (analytic q̇, q̈ of the spline under the time law).
fn active_fraction(path: &JointPath, law: &TimeLaw, limits: &Limits, m: usize) -> f64 {
    let dt = law.duration() / m as f64;
    let active = (0..=m)
        .filter(|&k| {
            let js = path.joint_state(law.state_at(k as f64 * dt));
            (0..path.dof()).any(|j| {
                js.dq[j].abs() >= 0.99 * limits.max_joint_speed[j]
                    || js.ddq[j].abs() >= 0.99 * limits.max_joint_acceleration[j]
            })
        })
        .count();
    active as f64 / (m + 1) as f64
}

#[test]
fn trapezoid_duration_is_the_bang_bang_optimum() {
    // L = 1 rad, v = 0.5 rad/s, a = 1 rad/s²: L > v²/a, T = L/v + v/a = 2.5 s; the switches
    // (s = 0.125 and 0.875) fall on the grid of 80 stages, where the discrete optimum is exact.
    let (l, v, a) = (1.0, 0.5, 1.0);
    let path = line(l, 80);
    let limits = Limits::new(vec![v], vec![a]);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    let exact = l / v + v / a;
    assert!(
        (law.duration() - exact).abs() <= 1e-12 * exact,
        "{}",
        law.duration()
    );
    // Cruise at v in the middle, at rest at both ends, a bang at each end.
    assert!((law.sdot[40] * l - v).abs() < 1e-12);
    assert_eq!((law.sdot[0], law.sdot[80]), (0.0, 0.0));
    assert!((law.sddot[0] * l - a).abs() < 1e-9 && (law.sddot[79] * l + a).abs() < 1e-9);
    assert_eq!(law.binding[0].limit, Limit::Acceleration { joint: 1 });
    assert_eq!(law.binding[40].limit, Limit::Speed { joint: 1 });
    // Off the grid: never faster than the optimum, and the two kink stages cost little.
    let path = line(l, 77);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    assert!(
        law.duration() >= exact * (1.0 - 1e-12),
        "{}",
        law.duration()
    );
    assert!(law.duration() <= exact * (1.0 + 1e-3), "{}", law.duration());
}

#[test]
fn triangle_duration_when_the_speed_limit_is_never_reached() {
    // L < v²/a: accelerate to the middle, decelerate: T = 2·√(L/a).
    let (l, v, a) = (0.5, 2.0, 2.0);
    let path = line(l, 100);
    let law = parameterize(&path, &Limits::new(vec![v], vec![a]), path.knots()).unwrap();
    let exact = 2.0 * (l / a).sqrt();
    assert!(
        (law.duration() - exact).abs() <= 1e-12 * exact,
        "{}",
        law.duration()
    );
}

#[test]
fn a_curved_path_keeps_every_limit_between_grid_points() {
    let path = curve(1000);
    let limits = curve_limits();
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    let m = 10 * (law.s.len() - 1);
    let (speed, acc) = finite_difference_usage(&path, &law, &limits, m);
    assert!(speed <= 1.0 + 1e-6, "speed usage {speed}");
    assert!(acc <= 1.0 + 1e-6, "acceleration usage {acc}");
    // The grid alone would not do: cuts between grid points were needed.
    assert!(law.rounds > 0, "no refinement round");
    // Time-optimal: some limit is active almost everywhere.
    let active = active_fraction(&path, &law, &limits, m);
    assert!(active >= 0.95, "active fraction {active}");
    let stages = law.binding.iter().filter(|b| b.usage >= 0.99).count();
    assert!(
        stages as f64 >= 0.97 * law.binding.len() as f64,
        "{stages} active stages"
    );
    // At rest at both ends.
    for t in [0.0, law.duration()] {
        let js = path.joint_state(law.state_at(t));
        assert!(js.dq.iter().all(|&d| d == 0.0), "{:?}", js.dq);
    }
}

#[test]
fn the_analytic_derivatives_keep_the_limits_on_a_fine_resampling() {
    let path = curve(300);
    let limits = curve_limits();
    let law = parameterize(&path, &limits, &path.subdivided_grid(2)).unwrap();
    for ps in law.resample(law.duration() / 7919.0) {
        let js = path.joint_state(ps);
        for j in 0..7 {
            assert!(
                js.dq[j].abs() <= limits.max_joint_speed[j] * (1.0 + 1e-6),
                "t {} j {j}",
                ps.t
            );
            assert!(
                js.ddq[j].abs() <= limits.max_joint_acceleration[j] * (1.0 + 1e-6),
                "t {} j {j}: {}",
                ps.t,
                js.ddq[j]
            );
        }
    }
}

#[test]
fn a_path_at_rest_at_its_ends_in_s_has_a_bounded_first_stage() {
    // q′ = 0 at both ends for both joints (smoothstep): nothing bounds u at σ = 0 there.
    let n = 100;
    let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let q: Vec<[f64; 2]> = s
        .iter()
        .map(|&s| {
            let h = s * s * (3.0 - 2.0 * s);
            [h, -0.5 * h]
        })
        .collect();
    let path = JointPath::new(&s, &q).unwrap();
    let limits = Limits::new(vec![0.4, 0.4], vec![1.0, 1.0]);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    assert!(law.duration().is_finite() && law.duration() > 0.0);
    let (speed, acc) = finite_difference_usage(&path, &law, &limits, 10 * n);
    assert!(speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6, "{speed} {acc}");
    // The same joint motion as a line in s, whose optimum is 1/0.4 + 0.4 s: never faster,
    // and slower only by the first and last stages, where ṡ must start from 0 although the
    // joints could start at once (an O(Δ) cost that a finer grid removes).
    let exact = 1.0 / 0.4 + 0.4;
    assert!(
        law.duration() >= exact * (1.0 - 1e-12),
        "{}",
        law.duration()
    );
    let fine = parameterize(&path, &limits, &path.subdivided_grid(16)).unwrap();
    let rel = (fine.duration() - exact) / exact;
    assert!((0.0..2e-3).contains(&rel), "{} vs {exact}", fine.duration());
    assert!(fine.duration() < law.duration());
}

#[test]
fn zero_inertia_points_do_not_make_the_acceleration_chatter() {
    // q = sin(2πs): q′ = 0 at s = 1/4 and 3/4, where the acceleration limit bounds x only.
    let n = 400;
    let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let q: Vec<[f64; 1]> = s.iter().map(|&s| [(2.0 * PI * s).sin()]).collect();
    let path = JointPath::new(&s, &q).unwrap();
    let limits = Limits::new(vec![10.0], vec![1.0]);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    // q̈ is the limit or a smooth tangent of the boundary: its sign changes only a few times
    // (bang-bang through the two zero-inertia points), never from one stage to the next.
    let ddq: Vec<f64> = (0..n)
        .map(|i| {
            let t = 0.5 * (law.t[i] + law.t[i + 1]);
            path.joint_state(law.state_at(t)).ddq[0]
        })
        .collect();
    let flips: Vec<usize> = (1..n)
        .filter(|&i| ddq[i].signum() != ddq[i - 1].signum())
        .collect();
    assert!(
        flips.len() <= 6,
        "{} sign changes of q̈: {flips:?}",
        flips.len()
    );
    assert!(flips.windows(2).all(|w| w[1] - w[0] > 5), "{flips:?}");
    let (speed, acc) = finite_difference_usage(&path, &law, &limits, 10 * n);
    assert!(speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6, "{speed} {acc}");
}

#[test]
fn a_joint_that_never_moves_is_no_constraint() {
    // Joint 2 constant (q′ = q″ = 0 everywhere): the line's optimum is unchanged.
    let s: Vec<f64> = (0..=80).map(|k| k as f64 / 80.0).collect();
    let q: Vec<[f64; 2]> = s.iter().map(|&s| [s, 0.7]).collect();
    let path = JointPath::new(&s, &q).unwrap();
    let law = parameterize(
        &path,
        &Limits::new(vec![0.5, 1e-3], vec![1.0, 1e-3]),
        path.knots(),
    )
    .unwrap();
    assert!((law.duration() - 2.5).abs() < 1e-12, "{}", law.duration());
}

#[test]
fn end_speeds_are_met() {
    let path = line(1.0, 100);
    let mut limits = Limits::new(vec![0.5], vec![1.0]);
    limits.start_path_speed = 0.2;
    limits.end_path_speed = 0.3;
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    assert!((law.sdot[0] - 0.2).abs() < 1e-12 && (law.sdot[100] - 0.3).abs() < 1e-12);
    // Speed at most 0.5 rad/s: from ṡ = 0.6 the limit is broken at once, at either end.
    for (start, end, what) in [
        (0.6, 0.0, "Limits::start_path_speed"),
        (0.0, 0.6, "Limits::end_path_speed"),
    ] {
        limits.start_path_speed = start;
        limits.end_path_speed = end;
        let e = parameterize(&path, &limits, path.knots()).unwrap_err();
        match &e {
            TimingError::EndSpeedOverLimit {
                what: w,
                limit,
                value,
                max,
                ..
            } => {
                assert_eq!((*w, *limit), (what, Limit::Speed { joint: 1 }), "{e}");
                assert!((value - 0.6).abs() < 1e-12 && *max == 0.5, "{e}");
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().starts_with(what), "{e}");
    }
    // A short line (0.05 rad) entered at 0.45 rad/s: within the speed limit, but it cannot
    // stop in time (0.45²/2 = 0.10 rad at 1 rad/s²).
    let short = line(0.05, 100);
    limits.start_path_speed = 9.0;
    limits.end_path_speed = 0.0;
    let e = parameterize(&short, &limits, short.knots()).unwrap_err();
    assert!(matches!(e, TimingError::StartTooFast { .. }), "{e}");
    // Leaving at 0.45 rad/s: it cannot get that fast in time.
    limits.start_path_speed = 0.0;
    limits.end_path_speed = 9.0;
    let e = parameterize(&short, &limits, short.knots()).unwrap_err();
    assert!(matches!(e, TimingError::EndUnreachable { .. }), "{e}");
}

#[test]
fn an_infinite_limit_is_no_limit() {
    // Joint 2 moves, but with +∞ limits it does not constrain: the line's optimum of joint 1.
    let s: Vec<f64> = (0..=80).map(|k| k as f64 / 80.0).collect();
    let q: Vec<[f64; 2]> = s.iter().map(|&s| [s, 50.0 * s * s]).collect();
    let path = JointPath::new(&s, &q).unwrap();
    let limits = Limits::new(vec![0.5, f64::INFINITY], vec![1.0, f64::INFINITY]);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    assert!((law.duration() - 2.5).abs() < 1e-12, "{}", law.duration());
    // Speed limits only (no acceleration limit): ṡ jumps to the speed limit at once.
    let limits = Limits::new(vec![0.5, f64::INFINITY], vec![f64::INFINITY; 2]);
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    // The first and last stages start and end at rest (mean ṡ half the cruise).
    let exact = 2.0 + 2.0 * (1.0 / 80.0) / 0.5;
    assert!((law.duration() - exact).abs() < 1e-12, "{}", law.duration());
}

/// |w(s)| of a planar point driven by the two joints of [`two_link`] (unit links): the
/// speed of its tip per unit ṡ.
fn tip_rate(path: &JointPath, s: f64) -> f64 {
    let p = path.evaluate(s);
    let (a, b) = (p.q[0], p.q[0] + p.q[1]);
    let (da, db) = (p.dq[0], p.dq[0] + p.dq[1]);
    let vx = -a.sin() * da - b.sin() * db;
    let vy = a.cos() * da + b.cos() * db;
    vx.hypot(vy)
}

/// Two joints along smooth curves (a planar two-link arm's).
fn two_link(n: usize) -> JointPath {
    let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let q: Vec<[f64; 2]> = s
        .iter()
        .map(|&s| [1.5 * s + 0.3 * (4.0 * s).sin(), 0.4 + (3.0 * s).cos()])
        .collect();
    JointPath::new(&s, &q).unwrap()
}

#[test]
fn a_rate_limit_holds_between_grid_points_and_binds() {
    let path = two_link(400);
    let limits = Limits::new(vec![3.0, 3.0], vec![4.0, 4.0]);
    let free = parameterize(&path, &limits, path.knots()).unwrap();
    let rate = |s: f64| tip_rate(&path, s);
    let tip = RateLimit {
        max: 1.0,
        rate: &rate,
    };
    let law = parameterize_with(&path, &limits, &[tip], path.knots()).unwrap();
    assert!(
        law.duration() > free.duration() * 1.25,
        "{} vs {}",
        law.duration(),
        free.duration()
    );
    // On a resampling 10× finer than the grid: the tip speed |w(s)|·ṡ within the limit.
    let mut worst = 0.0f64;
    for ps in law.resample(law.duration() / (10.0 * 400.0)) {
        worst = worst.max(tip_rate(&path, ps.s) * ps.sdot);
    }
    println!("tip speed usage at most {worst}, {} rounds", law.rounds);
    assert!(worst <= 1.0 + 1e-6, "{worst}");
    assert!(worst >= 0.999, "{worst}");
    let rate_stages = law
        .binding
        .iter()
        .filter(|b| b.limit == Limit::Rate { index: 0 } && b.usage >= 0.99)
        .count();
    assert!(rate_stages > 100, "{rate_stages}");
    // Entering at a path speed that breaks it: the error names the rate limit.
    let mut fast = limits.clone();
    fast.start_path_speed = 2.0 / rate(0.0);
    let e = parameterize_with(&path, &fast, &[tip], path.knots()).unwrap_err();
    assert!(
        matches!(
            e,
            TimingError::EndSpeedOverLimit {
                limit: Limit::Rate { index: 0 },
                ..
            }
        ),
        "{e}"
    );
    // A bad maximum, and a rate that is not a number.
    let bad = RateLimit {
        max: 0.0,
        rate: &rate,
    };
    let e = parameterize_with(&path, &limits, &[bad], path.knots()).unwrap_err();
    assert!(e.to_string().contains("RateLimit::max[0] = 0"), "{e}");
    let nan = |_: f64| f64::NAN;
    let bad = RateLimit {
        max: 1.0,
        rate: &nan,
    };
    let e = parameterize_with(&path, &limits, &[bad], path.knots()).unwrap_err();
    assert!(
        matches!(e, TimingError::NonFinite { what: "rate", .. }),
        "{e}"
    );
}

#[test]
fn a_not_a_knot_spline_is_fourth_order_up_to_its_ends() {
    // q = e^s: q″ = e^s ≠ 0 at the ends, where a natural spline is only O(h²).
    let err = |n: usize, ends: Ends| {
        let s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
        let q: Vec<[f64; 1]> = s.iter().map(|&s| [s.exp()]).collect();
        let path = JointPath::with_ends(&s, &q, ends).unwrap();
        (0..n)
            .map(|k| {
                let x = (k as f64 + 0.5) / n as f64;
                (path.evaluate(x).q[0] - x.exp()).abs()
            })
            .fold(0.0f64, f64::max)
    };
    let (n1, n2) = (err(20, Ends::NotAKnot), err(40, Ends::NotAKnot));
    let (m1, m2) = (err(20, Ends::Natural), err(40, Ends::Natural));
    println!("not-a-knot {n1:.2e} -> {n2:.2e}, natural {m1:.2e} -> {m2:.2e}");
    assert!(n1 / n2 > 14.0, "{n1} {n2}");
    assert!(m1 / m2 < 5.0, "{m1} {m2}");
    assert!(n2 < m2 / 100.0);
    // Three samples: the parabola through them; a cubic is reproduced exactly.
    let p = JointPath::with_ends(&[0.0, 0.5, 2.0], &[[0.0], [0.25], [4.0]], Ends::NotAKnot)
        .unwrap()
        .evaluate(1.3);
    assert!((p.q[0] - 1.69).abs() < 1e-14 && (p.ddq[0] - 2.0).abs() < 1e-14);
    let s = [0.0, 0.3, 0.5, 0.9, 1.4];
    let q: Vec<[f64; 1]> = s.iter().map(|&s| [s * s * s - s]).collect();
    let path = JointPath::with_ends(&s, &q, Ends::NotAKnot).unwrap();
    for x in [0.05, 0.7, 1.35] {
        let p = path.evaluate(x);
        assert!((p.q[0] - (x * x * x - x)).abs() < 1e-13, "{x}");
        assert!((p.ddq[0] - 6.0 * x).abs() < 1e-12, "{x}");
    }
}

#[test]
fn the_resampling_inverts_the_time_law() {
    let path = curve(100);
    let law = parameterize(&path, &curve_limits(), path.knots()).unwrap();
    for i in [0, 1, 37, 99, 100] {
        let ps = law.state_at(law.t[i]);
        assert!(
            (ps.s - law.s[i]).abs() < 1e-12,
            "{i}: {} vs {}",
            ps.s,
            law.s[i]
        );
        assert!((ps.sdot - law.sdot[i]).abs() < 1e-9, "{i}");
    }
    let r = law.resample(0.01);
    assert_eq!(r[0].s, 0.0);
    assert_eq!(r[r.len() - 1].s, 1.0);
    assert!(r.windows(2).all(|w| w[1].t > w[0].t && w[1].s >= w[0].s));
}

#[test]
fn bad_input_is_a_typed_error_naming_the_field() {
    let path = line(1.0, 10);
    let grid = path.knots().to_vec();
    for (speed, acc, what, index) in [
        (0.0, 1.0, "Limits::max_joint_speed", 0),
        (-1.0, 1.0, "Limits::max_joint_speed", 0),
        (f64::NAN, 1.0, "Limits::max_joint_speed", 0),
        (1.0, 0.0, "Limits::max_joint_acceleration", 0),
        (1.0, f64::NAN, "Limits::max_joint_acceleration", 0),
    ] {
        let e = parameterize(&path, &Limits::new(vec![speed], vec![acc]), &grid).unwrap_err();
        match &e {
            TimingError::InvalidLimit {
                what: w, index: i, ..
            } => {
                assert_eq!((*w, *i), (what, index), "{e}")
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains(what), "{e}");
    }
    let e = parameterize(&path, &Limits::new(vec![1.0, 1.0], vec![1.0]), &grid).unwrap_err();
    assert!(
        matches!(
            e,
            TimingError::LengthMismatch {
                got: 2,
                expected: 1,
                ..
            }
        ),
        "{e}"
    );
    let mut limits = Limits::new(vec![1.0], vec![1.0]);
    limits.end_path_speed = -0.1;
    let e = parameterize(&path, &limits, &grid).unwrap_err();
    assert!(e.to_string().contains("Limits::end_path_speed"), "{e}");
    let limits = Limits::new(vec![1.0], vec![1.0]);
    let e = parameterize(&path, &limits, &grid[..5]).unwrap_err();
    assert!(matches!(e, TimingError::GridEnds { .. }), "{e}");
    let mut bad = grid.clone();
    bad.swap(3, 4);
    let e = parameterize(&path, &limits, &bad).unwrap_err();
    assert!(
        matches!(
            e,
            TimingError::NotIncreasing {
                what: "grid",
                index: 4,
                ..
            }
        ),
        "{e}"
    );
    let e = parameterize(&path, &limits, &[0.0, 1.0]).unwrap_err();
    assert!(matches!(e, TimingError::Stalled { .. }), "{e}");
    // The path itself.
    let e = JointPath::new(&[0.0], &[[1.0]]).unwrap_err();
    assert!(matches!(e, TimingError::TooFewSamples { got: 1 }), "{e}");
    let e = JointPath::new(&[0.0, 0.0], &[[1.0], [2.0]]).unwrap_err();
    assert!(
        matches!(
            e,
            TimingError::NotIncreasing {
                what: "s",
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = JointPath::new(&[0.0, 1.0], &[[1.0], [f64::NAN]]).unwrap_err();
    assert!(
        matches!(
            e,
            TimingError::NonFinite {
                what: "q",
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = JointPath::new(&[0.0, 1.0], &[vec![1.0], vec![2.0, 3.0]]).unwrap_err();
    assert!(matches!(e, TimingError::LengthMismatch { .. }), "{e}");
    // A path that does not move: nothing bounds ṡ.
    let still = JointPath::new(&[0.0, 0.5, 1.0], &[[1.0], [1.0], [1.0]]).unwrap();
    let e = parameterize(&still, &limits, still.knots()).unwrap_err();
    assert!(matches!(e, TimingError::Unbounded { .. }), "{e}");
}

#[test]
fn the_spline_interpolates_and_is_natural() {
    let path = curve(50);
    let knots = path.knots().to_vec();
    // Through every sample, exactly.
    for (k, &s) in knots.iter().enumerate() {
        let q = path.evaluate(s).q;
        for j in 0..7 {
            let f = 1.0 + j as f64 * 0.5;
            let want = 0.8 * (2.0 * PI * f * s + j as f64).sin() + 0.3 * (j as f64 - 3.0) * s;
            assert!((q[j] - want).abs() < 1e-15, "knot {k} joint {j}");
        }
    }
    let p0 = path.evaluate(knots[0]);
    let pn = path.evaluate(knots[50]);
    assert!(p0.ddq.iter().chain(&pn.ddq).all(|&d| d == 0.0));
    // q′ by central differences of the spline itself.
    let h = 1e-6;
    for &s in &[0.1234, 0.5051, 0.777] {
        let (a, b, c) = (path.evaluate(s - h), path.evaluate(s), path.evaluate(s + h));
        for j in 0..7 {
            assert!(((c.q[j] - a.q[j]) / (2.0 * h) - b.dq[j]).abs() < 1e-6);
            assert!(((c.dq[j] - a.dq[j]) / (2.0 * h) - b.ddq[j]).abs() < 1e-5);
        }
    }
}

#[test]
fn time_at_inverts_state_at() {
    let path = curve(200);
    let law = parameterize(&path, &curve_limits(), path.knots()).unwrap();
    for i in [0, 1, 57, 199, 200] {
        assert_eq!(law.time_at(law.s[i]), law.t[i], "{i}");
    }
    for k in 1..400 {
        let s = k as f64 / 400.0 + 1e-4;
        let t = law.time_at(s);
        let back = law.state_at(t).s;
        assert!((back - s).abs() < 1e-9, "{s}: {back}");
    }
}

#[test]
fn the_limit_curves_bound_the_time_optimal_path_speed() {
    let path = curve(300);
    let limits = curve_limits();
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    let c = limit_curves(&path, &limits, &[], &law.s).unwrap();
    let mut touches = 0;
    for i in 0..law.s.len() {
        let mvc = c.speed[i].min(c.acceleration[i]);
        assert!(
            law.sdot[i] <= mvc * (1.0 + 1e-9),
            "{i}: {} > {mvc}",
            law.sdot[i]
        );
        touches += usize::from(law.sdot[i] >= 0.999 * c.speed[i]);
    }
    // The speed curve is v_j/|q′_j| itself: it binds somewhere.
    assert!(touches > 10, "{touches}");
}
