//! Tests of the online method's window DP.

use super::*;
use crate::resolver::cost::{step_cost, Weights};
use crate::trajectory::{PathKind, Trajectory, Waypoint};
use std::f64::consts::PI;

impl OnlineResolver {
    /// V of the window's last row by a plain DP: every column of every row, the scalar
    /// cell, from the emitted sample (its row-0 values from `dp`'s own seeding).
    fn reference_last_v(&self, pinned: usize) -> Vec<f64> {
        let m = self.settings.grid;
        let k = self.k_win as isize;
        let w = &self.settings.weights;
        let scale = (self.n_ref - 1) as f64;
        let per_sample = w.manipulability / self.omega_ref / self.n_ref as f64;
        let speed = self.settings.qp.max_joint_speed;
        let dphi = 2.0 * PI / m as f64;
        let smooth: Vec<f64> = (-k..=k)
            .map(|d| w.smoothness * (d as f64 * dphi) * (d as f64 * dphi))
            .collect();
        let mut v = vec![f64::INFINITY; m];
        self.seed_first_row(pinned, &mut v);
        for j in pinned + 1..self.rows.len() {
            let (prev, cur) = (&self.rows[j - 1], &self.rows[j]);
            let limit = joint_step_limit_dt(cur.sample.t - prev.sample.t, speed);
            let mut next = vec![f64::INFINITY; m];
            for col in 0..m {
                if cur.cells[col] != Cell::Admissible {
                    continue;
                }
                let edges = ScalarEdges {
                    smooth: &smooth,
                    weights: w,
                    scale,
                    speed_step: limit,
                    k,
                    m,
                };
                let (b, _) = edges.cell(&v, prev, cur, col);
                if b.is_finite() {
                    next[col] = b - per_sample * cur.omega[col];
                }
            }
            v = next;
        }
        v
    }
}

/// The window DP relaxes only the cone reachable from the emitted sample, resets only
/// each row's band, and runs the vectorised kernel; a DP over every column with the
/// scalar cells must give the same V in the window's last row, to the bit, at every
/// push (with and without speed limits, a θ2 weight, and H larger than the cone needs
/// to wrap the circle).
#[test]
fn window_dp_is_the_full_width_scalar_dp_to_the_bit() {
    let w = |t, x, r| Waypoint {
        t,
        pose: [x, 10.0, 10.0, 0.6, 0.4, r],
    };
    let samples = Trajectory::new(
        PathKind::CubicSpline,
        &[w(0.0, 30.0, 1.2), w(5.0, 26.0, 0.2), w(10.0, 32.0, 1.0)],
    )
    .unwrap()
    .sample(90)
    .unwrap();
    let base = ResolverSettings::builder().grid(180).build().unwrap();
    let cases = [
        (base.clone(), 12),
        (
            base.modified(|b| b.qp.max_joint_speed = Some([0.3; 7]))
                .unwrap(),
            12,
        ),
        (
            base.modified(|b| {
                b.weights.theta2_hold = 0.5;
                b.max_phi_step = 0.2;
            })
            .unwrap(),
            30,
        ),
        // The band wraps through ±π after a few rows, and the speed limit leaves cells
        // of it unreached: the reset of the wrapped part is what keeps them at ∞.
        (
            base.modified(|b| {
                b.max_phi_step = 0.2;
                b.qp.max_joint_speed = Some([0.5; 7]);
            })
            .unwrap(),
            30,
        ),
    ];
    for (settings, horizon) in cases {
        let online = OnlineSettings {
            horizon,
            auto: None,
        };
        let mut r = OnlineResolver::new(&Arm::paper(), &settings, online, samples.len()).unwrap();
        let mut checked = 0;
        for s in &samples {
            r.push(*s).unwrap();
            let pinned = r.emitted_rows();
            if pinned == 0 || r.rows.len() == pinned {
                continue;
            }
            r.dp(pinned).unwrap();
            let want = r.reference_last_v(pinned);
            for (col, (a, b)) in r.v.columns().iter().zip(&want).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "column {col}: {a} vs {b}");
            }
            checked += 1;
        }
        assert!(checked > 50, "{checked} windows checked");
    }
}

/// The window DP's edges with the scalar `step_cost` (exact for any joint values): the
/// smoothness term of each offset d = −K..=K, the weights, the cost scale N − 1, the
/// step's joint-speed limit, K and M.
struct ScalarEdges<'a> {
    smooth: &'a [f64],
    weights: &'a Weights,
    scale: f64,
    speed_step: [f64; 7],
    k: isize,
    m: usize,
}

impl ScalarEdges<'_> {
    /// One cell: the least V + edge over the window into column `col` of `cur` from `prev`
    /// (whose V is `v`), and its offset.
    fn cell(&self, v: &[f64], prev: &Row, cur: &Row, col: usize) -> (f64, f64) {
        let (k, m, scale, w) = (self.k, self.m, self.scale, self.weights);
        let qk = &cur.joints[col];
        let mut best = f64::INFINITY;
        let mut best_d = 0.0;
        for (off, &sm) in self.smooth.iter().enumerate() {
            let d = off as isize - k;
            let kp = (col as isize + d).rem_euclid(m as isize) as usize;
            let vp = v[kp];
            if !vp.is_finite() || !within_step(&prev.joints[kp], qk, &self.speed_step) {
                continue;
            }
            let e = scale * (step_cost(w, &prev.joints[kp], qk) + sm);
            if vp + e < best {
                best = vp + e;
                best_d = d as f64;
            }
        }
        (best, best_d)
    }
}
