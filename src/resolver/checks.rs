//! Unit-level checks that the optimiser is right, not only its end results:
//! - the QP model's gradient at δ = 0 against central differences of the true cost
//!   (`cost::evaluate` with the closed-form IK), and its Hessian against differences of
//!   the cost of the linearised path (θ̄ + gδ, ω̄ + ω′δ + ½min(ω″, 0)δ²), which the model
//!   must reproduce exactly;
//! - the DP against brute force over every path of a 6 × 10 grid;
//! - the linearised joint limits of the assembled QP against the IK at φ̄ + δ;
//! - the clearance's slope along the self-motion (witness points and the joints' motion,
//!   `clearance::GridClearance::slope`) against differences of the distance through the
//!   IK, and the check refusing a perturbed slope.

use super::candidates::{self, CandidateGrid, Cell};
use super::cost::{self, step_cost, Weights};
use super::dp::{self, StartPath};
use super::qp::model::{self, Bounds, Derivs, Linearisation};
use super::qp::{derivatives, evaluate_path};
use super::{ResolverSettings, ResolverSettingsBuilder};
use crate::arm::{Arm, JointLimit};
use crate::joints::wrap_to_pi;
use crate::trajectory::{PathKind, Sample, Trajectory, Waypoint};
use std::f64::consts::PI;

/// A short curved path of `n` samples (a spline through three poses of Case 3's kind).
fn samples(n: usize) -> Vec<Sample> {
    let w = |t, pose| Waypoint { t, pose };
    Trajectory::new(
        PathKind::CubicSpline,
        &[
            w(0.0, [30.0, 20.0, 10.0, 0.0, 0.6, 0.4]),
            w(1.0, [32.0, 15.0, 12.0, 0.3, 0.5, 0.8]),
            w(2.0, [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]),
        ],
    )
    .unwrap()
    .sample(n)
    .unwrap()
}

fn weights() -> Weights {
    Weights {
        manipulability: 1.0,
        travel: 1.0,
        joint_weights: [1.0, 0.5, 1.0, 2.0, 1.0, 0.7, 1.0],
        theta2_hold: 0.5,
        smoothness: 1e-3,
    }
}

/// Grid, DP start path and ω_ref for `arm` along `samples`.
fn start(
    arm: &Arm,
    samples: &[Sample],
    b: ResolverSettingsBuilder,
) -> (ResolverSettings, CandidateGrid, StartPath, f64) {
    let settings = b.build().unwrap();
    let (problems, singular) = candidates::prepare(arm, samples).unwrap();
    let branch = settings.branch.branches(arm)[0];
    let grid = candidates::evaluate(
        arm,
        samples,
        &problems,
        &singular,
        &settings,
        branch,
        &|| {},
    );
    let omega_ref = grid.omega_ref();
    let path =
        dp::dynamic_programming(&grid, samples, &settings.weights, &settings, omega_ref).unwrap();
    (settings, grid, path, omega_ref)
}

fn settings_builder() -> ResolverSettingsBuilder {
    let mut b = ResolverSettings::builder();
    b.grid = 360;
    b.singular_margin = 0.02;
    b.min_manipulability = 0.0;
    b.max_phi_step = 0.2;
    b.weights = weights();
    b.qp.proximal = 0.0;
    b
}

/// The true cost at `phi` (closed-form IK at every sample).
fn true_cost(grid: &CandidateGrid, w: &Weights, phi: &[f64], omega_ref: f64) -> f64 {
    window_cost(grid, w, phi, omega_ref, 0.0)
}

/// The online window's true cost: [`cost::evaluate_window`] with a terminal weight.
fn window_cost(
    grid: &CandidateGrid,
    w: &Weights,
    phi: &[f64],
    omega_ref: f64,
    terminal: f64,
) -> f64 {
    let mut joints = Vec::new();
    let mut omega = Vec::new();
    for (i, &p) in phi.iter().enumerate() {
        let (sol, om) = grid.problems[i]
            .solve_with_manipulability(p, grid.branch)
            .unwrap();
        joints.push(sol.joints.to_array());
        omega.push(om);
    }
    cost::evaluate_window(w, phi, &joints, &omega, omega_ref, phi.len(), terminal).total
}

/// The linearisation at the start path: joints, ω and derivatives per sample.
fn linearise(
    arm: &Arm,
    settings: &ResolverSettings,
    grid: &CandidateGrid,
    phi: &[f64],
) -> (Vec<[f64; 7]>, Vec<f64>, Vec<Derivs>) {
    let ev = evaluate_path(arm, grid.path_rows(), settings, phi)
        .unwrap_or_else(|(i, c)| panic!("sample {i}: {c:?}"));
    let d = (0..phi.len())
        .map(|i| derivatives(grid.path_rows(), i, phi[i], &ev.joints[i], ev.omega[i]))
        .collect();
    (ev.joints, ev.omega, d)
}

/// Full symmetric Hessian from the upper-triangle triplets.
fn dense(n: usize, p: &[(usize, usize, f64)]) -> Vec<Vec<f64>> {
    let mut h = vec![vec![0.0; n]; n];
    for &(r, c, v) in p {
        h[r][c] += v;
        if r != c {
            h[c][r] += v;
        }
    }
    h
}

#[test]
fn qp_gradient_and_hessian_match_finite_differences_of_the_cost() {
    let arm = Arm::paper();
    let s = samples(6);
    let (settings, grid, path, omega_ref) = start(&arm, &s, settings_builder());
    let w = settings.weights;
    let phi = &path.phi;
    let n = phi.len();
    let (joints, omega, derivs) = linearise(&arm, &settings, &grid, phi);
    let lin = Linearisation {
        phi,
        joints: &joints,
        derivs: &derivs,
        gk1: grid.branch.gk1.as_f64(),
        n_ref: phi.len(),
        terminal: 0.0,
    };
    let obj = model::objective(&w, &settings.qp, omega_ref, &lin);

    // Gradient: q against central differences of the true cost.
    let h = 1e-6;
    for i in 0..n {
        let at = |d: f64| {
            let mut p = phi.clone();
            p[i] += d;
            true_cost(&grid, &w, &p, omega_ref)
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        assert!(
            (fd - obj.q[i]).abs() <= 1e-6 * fd.abs().max(1.0),
            "∂J/∂φ_{i}: model {} vs FD {fd}",
            obj.q[i]
        );
    }

    // The same with the online window's terminal term (the last ω counted 37 more times).
    let terminal = 37.0;
    let obj_t = model::objective(
        &w,
        &settings.qp,
        omega_ref,
        &Linearisation { terminal, ..lin },
    );
    for i in 0..n {
        let at = |d: f64| {
            let mut p = phi.clone();
            p[i] += d;
            window_cost(&grid, &w, &p, omega_ref, terminal)
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        assert!(
            (fd - obj_t.q[i]).abs() <= 1e-6 * fd.abs().max(1.0),
            "terminal {terminal}: ∂J/∂φ_{i}: model {} vs FD {fd}",
            obj_t.q[i]
        );
    }

    // Hessian: P against second differences of the cost of the linearised path.
    let model_cost = |delta: &[f64]| {
        let p: Vec<f64> = phi.iter().zip(delta).map(|(a, d)| a + d).collect();
        let q: Vec<[f64; 7]> = (0..n)
            .map(|i| std::array::from_fn(|j| joints[i][j] + derivs[i].0[j] * delta[i]))
            .collect();
        let om: Vec<f64> = (0..n)
            .map(|i| {
                omega[i] + derivs[i].1 * delta[i] + 0.5 * derivs[i].2.min(0.0) * delta[i] * delta[i]
            })
            .collect();
        cost::evaluate(&w, &p, &q, &om, omega_ref).total
    };
    let hmod = dense(n, &obj.p);
    let scale = hmod.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let e = 1e-3;
    for i in 0..n {
        for j in 0..n {
            let at = |a: f64, b: f64| {
                let mut d = vec![0.0; n];
                d[i] += a;
                d[j] += b;
                model_cost(&d)
            };
            let fd = (at(e, e) - at(e, -e) - at(-e, e) + at(-e, -e)) / (4.0 * e * e);
            assert!(
                (fd - hmod[i][j]).abs() <= 1e-6 * scale,
                "H[{i}][{j}]: model {} vs FD {fd}",
                hmod[i][j]
            );
        }
    }
}

/// The least-cost path over every path of admissible cells with circular steps of at most
/// `k_win` cells, by enumeration: (cost, columns, number of admissible paths).
fn brute_force(
    grid: &CandidateGrid,
    w: &Weights,
    omega_ref: f64,
    k_win: i64,
) -> (f64, Vec<usize>, usize) {
    let (n, m) = (grid.rows(), grid.cols());
    let dphi = 2.0 * PI / m as f64;
    let scale = (n - 1) as f64;
    let node =
        |i: usize, k: usize| -w.manipulability * grid.omega[grid.idx(i, k)] / omega_ref / n as f64;
    let mut best = (f64::INFINITY, vec![0usize; n]);
    let mut cols = vec![0usize; n];
    let mut feasible = 0usize;
    'paths: for code in 0..m.pow(n as u32) {
        let mut c = code;
        for col in cols.iter_mut() {
            *col = c % m;
            c /= m;
        }
        let mut cost = 0.0;
        for i in 0..n {
            if !grid.admissible(i, cols[i]) {
                continue 'paths;
            }
            cost += node(i, cols[i]);
            if i > 0 {
                let d = (cols[i] as i64 - cols[i - 1] as i64).rem_euclid(m as i64);
                let d = if d > m as i64 / 2 { d - m as i64 } else { d };
                if d.abs() > k_win {
                    continue 'paths;
                }
                let step = d as f64 * dphi;
                let qa = grid.joints_at(i - 1, cols[i - 1]);
                let qb = grid.joints_at(i, cols[i]);
                cost += scale * (step_cost(w, &qa, &qb) + w.smoothness * step * step);
            }
        }
        feasible += 1;
        if cost < best.0 {
            best = (cost, cols.clone());
        }
    }
    (best.0, best.1, feasible)
}

/// A 6 × 10 grid with random ω, joints and excluded cells (seeded), on real samples.
fn random_grid(arm: &Arm, s: &[Sample], seed: u64) -> CandidateGrid {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (problems, singular) = candidates::prepare(arm, s).unwrap();
    let (n, m) = (s.len(), 10);
    let cells: Vec<Cell> = (0..n * m)
        .map(|_| {
            if rng.gen_bool(0.15) {
                Cell::LowManipulability
            } else {
                Cell::Admissible
            }
        })
        .collect();
    let omega: Vec<f64> = (0..n * m).map(|_| rng.gen_range(0.0..100.0)).collect();
    let row_stats = cells
        .chunks(m)
        .zip(omega.chunks(m))
        .map(|(c, w)| candidates::RowStats::of(c, w))
        .collect();
    let phis = candidates::phi_grid(m);
    CandidateGrid {
        branch: crate::ik::Branch::ALL[0],
        batch: crate::ik::PhiBatch::new(&phis),
        phis,
        rows: n,
        omega,
        joints: (0..n * m)
            .map(|_| std::array::from_fn(|_| rng.gen_range(-PI..PI)))
            .collect(),
        cells,
        singular,
        problems,
        row_stats,
        collisions: Default::default(),
        soft: Vec::new(),
    }
}

#[test]
fn dp_finds_the_least_cost_path_of_brute_force() {
    let arm = Arm::paper();
    let s = samples(6);
    // From ω alone (the optimum jumps as far as the window lets it) to travel and
    // smoothness alone (it stays), so that nodes, edges and the window all decide.
    let sets = [
        (1.0, 0.0, 0.0),
        (1.0, 0.002, 0.0),
        (1.0, 0.0, 0.01),
        (1.0, 0.01, 0.01),
        (0.0, 1.0, 1e-3),
    ];
    let mut largest_step = 0;
    for seed in 0..4 {
        let grid = random_grid(&arm, &s, seed);
        for (manipulability, travel, smoothness) in sets {
            let mut b = settings_builder();
            b.grid = 10;
            b.max_phi_step = 1.3; // two cells of 0.63 rad either way
            b.weights = Weights {
                manipulability,
                travel,
                smoothness,
                theta2_hold: 0.0,
                ..weights()
            };
            let settings = b.build().unwrap();
            let omega_ref = grid.omega_ref();
            let path = dp::dynamic_programming(&grid, &s, &settings.weights, &settings, omega_ref)
                .unwrap();
            let (cost, cols, feasible) = brute_force(&grid, &settings.weights, omega_ref, 2);
            assert!(
                feasible > 1000,
                "only {feasible} admissible paths: the check would be weak"
            );
            let tag = format!(
                "seed {seed}, weights ω {manipulability}, travel {travel}, smoothness {smoothness}"
            );
            assert!(
                (path.cost - cost).abs() <= 1e-12 * cost.abs().max(1.0),
                "{tag}: DP cost {} vs brute force {cost}",
                path.cost
            );
            let dp_cols: Vec<usize> = path
                .phi
                .iter()
                .map(|&p| {
                    grid.phis()
                        .iter()
                        .position(|&g| wrap_to_pi(g - p).abs() < 1e-9)
                        .unwrap()
                })
                .collect();
            assert_eq!(
                dp_cols, cols,
                "{tag}: DP path differs from the brute-force optimum"
            );
            for c in cols.windows(2) {
                let d = (c[1] as i64 - c[0] as i64).rem_euclid(10);
                largest_step = largest_step.max(d.min(10 - d));
            }
        }
    }
    assert_eq!(
        largest_step, 2,
        "no optimum uses the whole window: the check would be weak"
    );
}

#[test]
fn linearised_joint_limits_agree_with_the_ik() {
    let limits: [JointLimit; 7] =
        std::array::from_fn(|j| JointLimit::new(j + 1, -3.1, 3.1).unwrap());
    let arm = Arm::paper().with_limits(limits);
    let s = samples(6);
    let (settings, grid, path, omega_ref) = start(&arm, &s, settings_builder());
    let phi = &path.phi;
    let n = phi.len();
    let (joints, _, derivs) = linearise(&arm, &settings, &grid, phi);
    let lin = Linearisation {
        phi,
        joints: &joints,
        derivs: &derivs,
        gk1: grid.branch.gk1.as_f64(),
        n_ref: phi.len(),
        terminal: 0.0,
    };
    let bounds = Bounds {
        intervals: &path.intervals,
        trust: 0.05,
        steps: &vec![0.4; n - 1],
        pinned: 0,
    };
    let ctx = super::context::Context {
        arm: &arm,
        weights: &settings.weights,
        settings: &settings,
        omega_ref,
        collision: None,
    };
    let m = model::assemble(&ctx, &lin, &bounds);
    // Rows: 2n interval/trust rows, then (max, min) pairs per limited joint and sample.
    assert_eq!(m.rows, 2 * n + 2 * 7 * n);
    let worst = |size: f64| {
        let delta: Vec<f64> = (0..n)
            .map(|i| size * if i % 2 == 0 { 1.0 } else { -0.7 })
            .collect();
        let mut ad = vec![0.0; m.rows];
        for c in 0..n {
            for k in m.a.colptr[c]..m.a.colptr[c + 1] {
                ad[m.a.rowval[k]] += m.a.nzval[k] * delta[c];
            }
        }
        let mut err = 0.0f64;
        for j in 0..7 {
            for i in 0..n {
                let row = 2 * n + 2 * (j * n + i);
                let (sol, _) = grid.problems[i]
                    .solve_with_manipulability(phi[i] + delta[i], grid.branch)
                    .unwrap();
                let theta = sol.joints.to_array()[j];
                // Slack of the max row is max − θ_lin, of the min row θ_lin − min.
                let up = m.b[row] - ad[row];
                let dn = m.b[row + 1] - ad[row + 1];
                err = err.max(wrap_to_pi(up - (3.1 - theta)).abs());
                err = err.max(wrap_to_pi(dn - (theta + 3.1)).abs());
            }
        }
        err
    };
    let (e1, e2) = (worst(1e-3), worst(5e-4));
    assert!(e1 < 1e-4, "linearisation error {e1} at |δ| = 1e-3");
    // Second order: halving δ quarters the error.
    assert!(e2 < 0.35 * e1, "error {e1} → {e2} when δ halves: not O(δ²)");
}

/// Whether an analytic slope agrees with a (Richardson) central difference: within a
/// relative 10⁻⁴ of the larger plus 10⁻⁶ mm/rad.
fn slope_agrees(analytic: f64, fd: f64) -> bool {
    (analytic - fd).abs() <= 1e-4 * analytic.abs().max(fd.abs()) + 1e-6
}

#[test]
fn clearance_slope_along_the_self_motion_matches_finite_differences() {
    use super::clearance::{ClearanceSettings, GridClearance};
    use crate::collision::{LinkRadii, Obstacle, Scene, Shape, Skeleton};
    use crate::ik::IkProblem;
    use crate::joints::Joints;
    use crate::robot::Robot;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    // A robot with a base and a tool frame, so that the world placement is exercised.
    let robot = Robot::paper()
        .with_base(crate::Pose::from_xyz_rpy([5.0, -3.0, 2.0, 0.1, -0.2, 0.3]).unwrap())
        .with_tool(crate::Pose::from_xyz_rpy([0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap());
    let arm = robot.model_arm();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let (mut checked, mut obstacle_pairs, mut self_pairs) = (0, 0, 0);
    let mut perturbed_fails = 0;
    for _ in 0..400 {
        let q0: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
        let pose = crate::fk::fk(&arm, &Joints::new_unchecked(q0));
        let Ok(prob) = IkProblem::new(&arm, &pose) else {
            continue;
        };
        let rec = crate::ik::recover(&arm, &Joints::new_unchecked(q0)).unwrap();
        let branch = rec.branch;
        let at = |phi: f64| {
            prob.solve_with_manipulability(phi, branch)
                .ok()
                .map(|(s, _)| s.joints.to_array())
        };
        let phi = rec.phi;
        let h = 1e-5;
        let (Some(q), Some(qp), Some(qm)) = (at(phi), at(phi + h), at(phi - h)) else {
            continue;
        };
        let dq: [f64; 7] = std::array::from_fn(|j| wrap_to_pi(qp[j] - qm[j]) / (2.0 * h));
        if dq.iter().any(|v| v.abs() > 20.0) {
            continue; // near a singular φ (which the resolver keeps away from): dq/dφ is
                      // large and its own difference inaccurate
        }
        // A random ball near the arm, and the arm's own non-adjacent links.
        let s = Skeleton::of(&robot, &robot.to_user(&Joints::new_unchecked(q))).unwrap();
        let k = rng.gen_range(1..6);
        let centre = s.points()[k]
            + Vector3::new(
                rng.gen_range(-15.0..15.0),
                rng.gen_range(-15.0..15.0),
                rng.gen_range(-15.0..15.0),
            );
        let ball = Obstacle::new(Shape::Sphere {
            center: centre,
            radius: rng.gen_range(0.5..4.0),
        })
        .unwrap();
        let radii = LinkRadii::try_new(std::array::from_fn(|_| rng.gen_range(0.2..2.0))).unwrap();
        let settings = ClearanceSettings::new(Scene::new(radii, vec![ball]), 0.0).unwrap();
        let check = GridClearance {
            robot: &robot,
            settings: &settings,
            samples: &[],
        };
        let Some((c, slope)) = check.slope(&q, &dq).unwrap() else {
            continue;
        };
        // The same pair's distance at φ ± η and φ ± η/2, through the IK (Richardson: the
        // difference's error is O(η⁴); near a singular pose dq/dφ is large and d curves
        // fast: η shrinks with |dq/dφ|).
        let eta = 1e-4 / (1.0 + dq.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        let d_at = |p: f64| {
            at(p).map(|q| {
                let s = Skeleton::of(&robot, &robot.to_user(&Joints::new_unchecked(q))).unwrap();
                settings.scene().distance(&s, c.pair).unwrap().distance
            })
        };
        let (Some(dp), Some(dm), Some(dp2), Some(dm2)) = (
            d_at(phi + eta),
            d_at(phi - eta),
            d_at(phi + eta / 2.0),
            d_at(phi - eta / 2.0),
        ) else {
            continue;
        };
        if dp.min(dm) <= 0.0 {
            continue; // touching: no unique normal
        }
        let fd = (4.0 * (dp2 - dm2) / eta - (dp - dm) / (2.0 * eta)) / 3.0;
        assert!(
            slope_agrees(slope, fd),
            "pair {}: analytic {slope}, finite difference {fd}",
            c.pair
        );
        // The check is seen failing on a perturbed gradient (where the slope is not ~0).
        if fd.abs() > 1e-2 {
            assert!(!slope_agrees(slope * 1.01, fd));
            assert!(!slope_agrees(-slope, fd));
            perturbed_fails += 1;
        }
        checked += 1;
        match c.pair {
            crate::collision::Pair::Obstacle { .. } => obstacle_pairs += 1,
            crate::collision::Pair::SelfCollision { .. } => self_pairs += 1,
        }
    }
    println!(
        "clearance slope: {checked} checked ({obstacle_pairs} obstacle, {self_pairs} self pairs), {perturbed_fails} perturbed gradients refused"
    );
    assert!(
        obstacle_pairs >= 30 && self_pairs >= 30 && perturbed_fails >= 50,
        "checked {checked}: {obstacle_pairs} obstacle pairs, {self_pairs} self pairs, {perturbed_fails} perturbed"
    );
}
