//! The candidate grid's question along one row: the candidates of a sample, in φ order,
//! each asked [`Scene::first_below`], with the same answers but most pairs never measured.
//!
//! Each pair keeps a *slack*: a lower bound of its signed distance at the current
//! candidate. A measured distance (or the gap of the two boxes) sets it; moving on to the
//! next candidate lowers it by how far the pair's links can have moved, bounded from the
//! change of the joints alone ([`Reach`]: no FK). A pair whose slack stays at least the
//! threshold (plus a round-off margin, [`RowSweep::new`]) cannot be below it and is
//! skipped; a candidate whose every pair is skipped costs no FK and no distance query. The
//! pairs left are measured exactly as [`Scene::first_below`] measures them (the same
//! skeleton, the same order of box bounds, the same parry queries), so the answer is the
//! same bit for bit (tested below against [`Scene::first_below`]).
//!
//! A signed distance between two link capsules (or a capsule and a fixed obstacle) moves
//! by at most the largest displacement of the ends of each link: every point of a segment
//! is a convex combination of its ends.

use super::elbow::near_pairs;
use super::scene::LinkCore;
use super::{CollisionError, Link, Pair, Scene, Skeleton};
use crate::fk::dh_table;
use crate::joints::wrap_to_pi;
use crate::robot::Robot;

/// How far each skeleton point (O, S, A, E, W, TCP) can move when the model's joints
/// change from θ to θ' (no FK: a few sums of the joint changes).
///
/// In the modified D-H table of [`crate::fk`] frame i's origin is o_i = o_{i−1} +
/// R_{i−1}·p_i, p_i = (a, −sin α·d, cos α·d) fixed, so |Δo_i| ≤ |Δo_{i−1}| + |p_i|·∠ΔR_{i−1}
/// (∠ the angle of R'·Rᵀ). R_i = R_{i−1}·RotX(α_i)·RotZ(θ_i): over a run of rows with
/// α = 0 (parallel axes: joints 2, 3, 4 of this arm) the rotations add up, R = C·RotZ(Σθ),
/// so ∠ΔR_i ≤ Σ over the runs up to i of |Σ Δθ_j| (each Δθ_j wrapped to (−π, π]). The TCP
/// is o_7 + R_7·t (t the tool's offset), one more |t|·∠ΔR_7; the base frame is rigid.
/// With θ1 fixed (one row) this is the sum of how far each link's direction turns, times
/// its length: A turns with θ2 only, E with θ2 + θ3, W's bound adds θ2 + θ3 + θ4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reach {
    /// |p_i| of the seven rows.
    len: [f64; 7],
    /// Whether row i starts a run (α_i ≠ 0, or the first row).
    starts: [bool; 7],
    /// The tool's offset |t|, mm.
    tool: f64,
    /// The longest chain from the base to the TCP, mm (the scale of the round-off margin).
    scale: f64,
}

impl Reach {
    /// The bound of a nominal robot; `None` for a robot with a true chain (its points are
    /// not those of the D-H table).
    pub(crate) fn of(robot: &Robot) -> Option<Reach> {
        if robot.chain().is_some() {
            return None;
        }
        let table = dh_table(robot.model_arm().geometry());
        let len = table.map(|r| r.a.hypot(r.d));
        let starts: [bool; 7] = std::array::from_fn(|i| i == 0 || table[i].alpha_half_pi);
        let tool = robot.tool().position().norm();
        Some(Reach {
            len,
            starts,
            tool,
            scale: len.iter().sum::<f64>() + tool,
        })
    }

    /// The lengths |SA|, |AE|, |EW| of the links that move along a row, mm.
    pub(crate) fn lens(&self) -> [f64; 3] {
        [self.len[2], self.len[3], self.len[4]]
    }

    /// The longest chain from the base to the TCP, mm.
    pub(crate) fn scale(&self) -> f64 {
        self.scale
    }

    /// The bound of each point's displacement from the model's joints `a` to `b`.
    pub(crate) fn moves(&self, a: &[f64; 7], b: &[f64; 7]) -> [f64; 6] {
        // ang[i]: the bound of ∠ΔR_i (R_0 the base: 0); org[i]: of |Δo_i|.
        let (mut ang, mut org) = ([0.0; 8], [0.0; 8]);
        let (mut closed, mut run) = (0.0, 0.0);
        for i in 0..7 {
            if self.starts[i] {
                closed += f64::abs(run);
                run = 0.0;
            }
            run += wrap_to_pi(b[i] - a[i]);
            ang[i + 1] = closed + f64::abs(run);
            org[i + 1] = org[i] + self.len[i] * ang[i];
        }
        // O, S (frame 2), A (3), E (4), W (5), the TCP (7 and the tool).
        [
            0.0,
            org[2],
            org[3],
            org[4],
            org[5],
            org[7] + self.tool * ang[7],
        ]
    }
}

/// One row's sweep ([`Scene::first_below`] for its candidates in order, the module docs).
pub(crate) struct RowSweep<'a> {
    scene: &'a Scene,
    reach: Option<Reach>,
    pairs: Vec<Pair>,
    /// Per pair, its links' indices (the second `None` for an obstacle).
    links: Vec<(usize, Option<usize>)>,
    /// Per pair, a lower and an upper bound of its signed distance at the current
    /// candidate, mm (−∞ and +∞: nothing known).
    lower: Vec<f64>,
    upper: Vec<f64>,
    prev: Option<[f64; 7]>,
    /// The pairs the row checks ([`Self::start_row`]), in [`Scene::pairs`] order.
    active: Vec<usize>,
    order: Vec<(f64, usize)>,
    refresh: Vec<usize>,
    /// How far above the threshold a pair is worth measuring once the skeleton is at
    /// hand (a twentieth of the arm's length), mm.
    cushion: f64,
    /// The round-off margin a bound must clear the threshold by, mm.
    margin: f64,
}

impl<'a> RowSweep<'a> {
    /// A sweep of `scene`, its points moving as `reach` bounds (`None`: every candidate
    /// measures every pair, as [`Scene::first_below`]). The margin is 10⁻⁶ mm plus 10⁻¹²
    /// of the arm's length: far above the round-off of the IK and FK of one row (its
    /// fixed points S, W, TCP differ by ~10⁻¹⁴ mm between candidates) and of the distances.
    pub(crate) fn new(scene: &'a Scene, reach: Option<Reach>) -> Self {
        let pairs = scene.pairs();
        let n = pairs.len();
        let links = pairs
            .iter()
            .map(|p| match *p {
                Pair::Obstacle { link, .. } => (link.index(), None),
                Pair::SelfCollision { a, b } => (a.index(), Some(b.index())),
            })
            .collect();
        RowSweep {
            scene,
            reach,
            pairs,
            links,
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            prev: None,
            active: (0..n).collect(),
            order: Vec::with_capacity(n),
            refresh: Vec::with_capacity(n),
            cushion: reach.map_or(0.0, |r| r.scale / 20.0),
            margin: 1e-6 + 1e-12 * reach.map_or(0.0, |r| r.scale),
        }
    }

    /// Start a new row: nothing known.
    fn reset(&mut self) {
        self.lower.fill(f64::NEG_INFINITY);
        self.upper.fill(f64::INFINITY);
        self.prev = None;
    }

    /// Start a new row whose skeleton at one candidate is `s`: nothing known, and the pairs
    /// that no candidate of the row can bring below `threshold` are left out of it.
    ///
    /// ([`near_pairs`]: along a row O, S, W and the TCP stand still, A stays |SA| from S
    /// and E stays |EW| from W.) On a robot with a true chain (no [`Reach`]) every pair is
    /// kept.
    pub(crate) fn start_row(&mut self, s: &Skeleton, threshold: f64) -> Result<(), CollisionError> {
        self.reset();
        self.active.clear();
        let Some(reach) = self.reach else {
            self.active.extend(0..self.pairs.len());
            return Ok(());
        };
        near_pairs(
            self.scene,
            &self.pairs,
            reach.lens(),
            s,
            threshold + self.margin,
            &mut self.active,
        )?;
        let mut keep = self.active.iter().copied().peekable();
        for k in 0..self.pairs.len() {
            if keep.peek() == Some(&k) {
                keep.next();
            } else {
                self.lower[k] = f64::INFINITY;
            }
        }
        Ok(())
    }

    /// Move on to the candidate at the model's joints `q`: every bound widens by how far
    /// its pair's links can have moved. Returns the least lower bound and the pair of the
    /// least upper bound (the first of equal ones) with that bound.
    fn step(&mut self, q: &[f64; 7]) -> (f64, Option<(usize, f64)>) {
        let moves = match (&self.reach, &self.prev) {
            (Some(reach), Some(prev)) => Some(reach.moves(prev, q)),
            _ => None,
        };
        self.prev = Some(*q);
        let Some(m) = moves.filter(|m| m.iter().all(|v| v.is_finite())) else {
            self.reset();
            self.prev = Some(*q);
            return (f64::NEG_INFINITY, None);
        };
        let link: [f64; 5] = std::array::from_fn(|l| m[l].max(m[l + 1]));
        let mut least = f64::INFINITY;
        let mut below: Option<(usize, f64)> = None;
        for &k in &self.active {
            let (a, b) = self.links[k];
            let d = link[a] + b.map_or(0.0, |b| link[b]);
            self.lower[k] -= d;
            self.upper[k] += d;
            least = least.min(self.lower[k]);
            if below.is_none_or(|(_, u)| self.upper[k] < u) {
                below = Some((k, self.upper[k]));
            }
        }
        (least, below)
    }

    /// The grid's question at the next candidate of the row (the model's joints `q`): a
    /// pair below `threshold` and an upper bound of its distance, or `None` when every pair
    /// is at least `threshold` apart — the same `None`s as [`Scene::first_below`].
    ///
    /// A pair whose bound from its last measurement is below the threshold (by the margin)
    /// is returned without measuring, with that bound. Otherwise, when some pair's lower
    /// bound is not clear of the threshold, the skeleton is computed (`skeleton`) and the
    /// pairs are measured as [`Scene::first_below`] measures them: its pair and its
    /// distance, bit for bit. Then, at a clear candidate, the pairs within the cushion of
    /// the threshold are measured too (the skeleton is at hand): the candidates after it
    /// are skipped longer.
    pub(crate) fn first_below(
        &mut self,
        q: &[f64; 7],
        threshold: f64,
        skeleton: impl FnOnce() -> Result<Skeleton, CollisionError>,
    ) -> Result<Option<(Pair, f64)>, CollisionError> {
        let bar = threshold + self.margin;
        let (least, below) = self.step(q);
        if let Some((k, u)) = below.filter(|&(_, u)| u < threshold - self.margin) {
            return Ok(Some((self.pairs[k], u)));
        }
        if least >= bar {
            return Ok(None);
        }
        let s = skeleton()?;
        let links = Link::ALL.map(|l| LinkCore::new(&s, self.scene.radii(), l));
        self.order.clear();
        self.refresh.clear();
        let cushion = bar + self.cushion;
        for &k in &self.active {
            if self.lower[k] >= cushion {
                continue;
            }
            let lb = self.scene.bound(&links, self.pairs[k]);
            if lb < threshold {
                self.order.push((lb, k));
            } else {
                self.lower[k] = self.lower[k].max(lb);
                if self.lower[k] < cushion {
                    self.refresh.push(k);
                }
            }
        }
        self.order
            .sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for i in 0..self.order.len() {
            let k = self.order[i].1;
            // The distance whatever its size (the bounds of the candidates after this
            // one); parry's value does not depend on the cutoff when within it.
            if let Some(d) = self.measure(&links, k)? {
                if d < threshold {
                    return Ok(Some((self.pairs[k], d)));
                }
            }
        }
        // Clear: the pairs near the threshold (by their boxes) are measured too.
        for i in 0..self.refresh.len() {
            self.measure(&links, self.refresh[i])?;
        }
        Ok(None)
    }

    /// Measure pair `k` (its exact distance, both bounds).
    fn measure(&mut self, links: &[LinkCore; 5], k: usize) -> Result<Option<f64>, CollisionError> {
        let d = self
            .scene
            .measure(links, self.pairs[k], f64::INFINITY)?
            .map(|(d, _, _)| d);
        self.lower[k] = d.unwrap_or(f64::NEG_INFINITY);
        self.upper[k] = d.unwrap_or(f64::INFINITY);
        Ok(d)
    }
}

/// The reach bound against the FK, and the sweep against [`Scene::first_below`] bit for
/// bit, over rows of random poses with random obstacles near the arm.
#[cfg(test)]
mod tests {
    use super::{Reach, RowSweep};
    use crate::collision::tests::{random_row, robots, RandomRow};
    use crate::collision::Skeleton;
    use crate::joints::Joints;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;

    #[test]
    fn the_reach_bounds_every_point_s_displacement() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for robot in robots() {
            let reach = Reach::of(&robot).unwrap();
            let (mut tight, mut n) = (0.0f64, 0);
            for _ in 0..2000 {
                let a: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
                let step = [1e-3, 0.05, 1.0, 3.0][rng.gen_range(0..4)];
                let b: [f64; 7] = std::array::from_fn(|j| a[j] + rng.gen_range(-step..step));
                let sk = |q: &[f64; 7]| {
                    let user = robot.to_user(&Joints::new_unchecked(*q));
                    *Skeleton::of(&robot, &user).unwrap().points()
                };
                let (pa, pb) = (sk(&a), sk(&b));
                // The grid's one-pass points are Skeleton::of's, bit for bit.
                let user = robot.to_user(&Joints::new_unchecked(a));
                let bits = |p: [Vector3<f64>; 6]| p.map(|v| v.map(f64::to_bits));
                assert_eq!(bits(robot.nominal_points(&user)), bits(pa));
                let m = reach.moves(&a, &b);
                for k in 0..6 {
                    let moved = (pb[k] - pa[k]).norm();
                    assert!(
                        moved <= m[k] + 1e-9,
                        "point {k}: moved {moved} > bound {}",
                        m[k]
                    );
                    if m[k] > 0.0 {
                        tight = tight.max(moved / m[k]);
                        n += 1;
                    }
                }
            }
            // Not vacuous: the bound is within a few times the true displacements.
            assert!(n > 0 && tight > 0.5, "tightest ratio {tight}");
        }
    }

    #[test]
    fn the_sweep_gives_first_below_s_answers() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut candidates, mut measured, mut below, mut bounded) = (0, 0, 0, 0);
        for robot in robots() {
            let reach = Reach::of(&robot);
            for _ in 0..40 {
                let Some(RandomRow {
                    prob,
                    scene,
                    threshold,
                    branch,
                }) = random_row(&mut rng, &robot)
                else {
                    continue;
                };
                let mut sweep = RowSweep::new(&scene, reach);
                let mut started = false;
                for k in 0..720 {
                    let phi = -PI + (k as f64 + 0.5) * (2.0 * PI / 720.0);
                    let Ok(sol) = prob.solve(phi, branch) else {
                        continue;
                    };
                    let q = sol.joints.to_array();
                    let sk = || Skeleton::of(&robot, &robot.to_user(&Joints::new_unchecked(q)));
                    if !started {
                        sweep.start_row(&sk().unwrap(), threshold).unwrap();
                        started = true;
                    }
                    let want = scene.first_below(&sk().unwrap(), threshold).unwrap();
                    let mut called = false;
                    let got = sweep
                        .first_below(&q, threshold, || {
                            called = true;
                            sk()
                        })
                        .unwrap();
                    let bits =
                        |c: Option<(crate::collision::Pair, f64)>| c.map(|(p, d)| (p, d.to_bits()));
                    let want = want.map(|c| (c.pair, c.distance));
                    if called {
                        // Measured: first_below's pair and distance, bit for bit.
                        assert_eq!(bits(got), bits(want), "phi {phi}");
                    } else {
                        // Decided by the bounds: the same answer, and a true bound.
                        assert_eq!(got.is_some(), want.is_some(), "phi {phi}");
                        if let Some((pair, u)) = got {
                            let d = scene.distance(&sk().unwrap(), pair).unwrap().distance;
                            assert!(d <= u + 1e-9 && u < threshold, "{pair}: {d} > {u}");
                            bounded += 1;
                        }
                    }
                    candidates += 1;
                    measured += usize::from(called);
                    below += usize::from(want.is_some());
                }
            }
        }
        println!(
            "{candidates} candidates, {measured} measured, {below} below ({bounded} by a bound)"
        );
        // Not vacuous: both answers occur, and most candidates are decided unmeasured.
        assert!(
            below > 1000 && candidates - below > 1000,
            "{below} of {candidates}"
        );
        assert!(
            2 * measured < candidates,
            "{measured} of {candidates} measured"
        );
        assert!(2 * bounded > below, "{bounded} of {below} below by a bound");
    }
}
