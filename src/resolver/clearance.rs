//! Collision-aware resolution: the candidates closer than the minimum clearance are
//! excluded from the grid ([`Cell::Collision`], with the pair), and every resolved sample's
//! clearance is recomputed from its joints, independently of the optimiser, and checked.
//!
//! Nothing here runs unless a [`ClearanceSettings`] is given
//! ([`super::resolve_with`]): an obstacle-free plan costs nothing extra.
//!
//! The base column O–S and the tool W–TCP do not move with φ (S is on the joint-1 axis,
//! W and the TCP are fixed by the pose): their pairs are checked once per sample, and one
//! below the minimum is [`ResolveError::PathBlocked`] (no φ can avoid it).
//!
//! A row's candidates are checked in φ order as soon as the row is evaluated (its joints
//! still in the worker's buffer: `candidates::evaluate_with`). On a nominal robot from the
//! row's closed-form points (`collision::ElbowSweep`: A on its circle about S, E where the
//! triangle closes, the pairs culled per row, each measurement held while the links move
//! less than its slack); elsewhere by the joint-based sweep (`collision::RowSweep`). Either
//! way most candidates cost no FK and no distance query, and the cells are those of asking
//! [`Scene::first_below`] at every candidate.
//!
//! Moving obstacles ([`crate::collision::Motion`]) are placed at each sample's time
//! ([`ClearanceSettings::scene_at`]): the grid's row, the SQP's rows and checks and the
//! verification of sample i measure the scene at t_i (the obstacle's placement there is
//! fixed: ∂d/∂φ is the arm's alone). A static scene is used as it is.

use super::candidates::{CandidateGrid, Cell, RowStats};
use super::clearance_chain::{chain_point_velocities, placed};
use super::{Resolution, SettingField};
use crate::collision::{
    Clearance, CollisionError, ElbowSweep, Link, Pair, Reach, RowSweep, Scene, Skeleton,
};
use crate::joints::Joints;
use crate::resolver::error::{ResolveError, Result};
use crate::robot::Robot;
use crate::trajectory::Sample;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::borrow::Cow;

mod grid;
mod row_joints;

pub(crate) use grid::{soft_total, verify, CollisionPairs, RowPairs};
pub(crate) use row_joints::OnDemand;
use row_joints::RowJoints;

/// What a collision-aware run checks: the scene (link radii, obstacles, self-collision
/// pairs) and the least clearance every sample keeps, mm.
///
/// ```
/// use redres::collision::{LinkRadii, Scene};
/// use redres::resolver::ClearanceSettings;
/// let s = ClearanceSettings::new(Scene::new(LinkRadii::DEFAULT, vec![]), 1.0).unwrap();
/// assert_eq!(s.min_clearance(), 1.0);
/// assert!(ClearanceSettings::new(Scene::new(LinkRadii::DEFAULT, vec![]), f64::NAN).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct ClearanceSettings {
    scene: Scene,
    min_clearance: f64,
    /// The soft cost's (band mm, weight), when its weight is > 0 ([`Self::with_soft_cost`]).
    soft: Option<(f64, f64)>,
}

impl ClearanceSettings {
    /// Checked: `min_clearance` finite and ≥ 0 mm, and the scene checks at least one pair.
    pub fn new(scene: Scene, min_clearance: f64) -> Result<Self> {
        if !(min_clearance.is_finite() && min_clearance >= 0.0) {
            return Err(ResolveError::InvalidSetting {
                field: SettingField::MinClearance,
                index: None,
                value: min_clearance,
                expected: "must be finite and >= 0 mm".into(),
            });
        }
        if scene.pairs().is_empty() {
            return Err(ResolveError::Unsupported {
                what: "a minimum clearance",
                reason: "the scene checks no pair (no obstacle and no self-collision pair)",
            });
        }
        Ok(ClearanceSettings {
            scene,
            min_clearance,
            soft: None,
        })
    }

    /// With the soft clearance cost w_c·J_c, J_c = Δs·Σ_i max(0, (band − d_i)/band)²
    /// (d_i the sample's clearance, mm; Δs = 1/(N−1)): unitless, independent of N and of
    /// the arm's size. Checked: `weight` finite and ≥ 0, `band` finite and ≥ 0, and when
    /// `weight` > 0, `band` > the minimum clearance (else the term is 0 on every
    /// admissible φ). `weight` = 0 is no term at all.
    pub fn with_soft_cost(mut self, band: f64, weight: f64) -> Result<Self> {
        let bad = |field, value, expected: &str| ResolveError::InvalidSetting {
            field,
            index: None,
            value,
            expected: expected.into(),
        };
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(bad(
                SettingField::WeightClearance,
                weight,
                "must be finite and >= 0",
            ));
        }
        if !(band.is_finite() && band >= 0.0) {
            return Err(bad(
                SettingField::ClearanceBand,
                band,
                "must be finite and >= 0 mm",
            ));
        }
        if weight > 0.0 && band <= self.min_clearance {
            return Err(bad(
                SettingField::ClearanceBand,
                band,
                "must be > the minimum clearance when the clearance weight is > 0",
            ));
        }
        self.soft = (weight > 0.0).then_some((band, weight));
        Ok(self)
    }

    /// The soft cost's band (mm) and weight, when it is on.
    #[must_use]
    pub fn soft_cost(&self) -> Option<(f64, f64)> {
        self.soft
    }

    /// The weighted soft cost of one sample at clearance `d` (mm) on an `n`-sample path:
    /// w_c·Δs·max(0, (band − d)/band)², and its derivative in d; 0 when the term is off.
    pub(crate) fn soft_term(&self, d: f64, n: usize) -> (f64, f64) {
        let Some((band, w)) = self.soft else {
            return (0.0, 0.0);
        };
        let c = w / (n.max(2) - 1) as f64;
        let r = ((band - d) / band).max(0.0);
        (c * r * r, -2.0 * c * r / band)
    }

    /// The scene (its moving obstacles as given: [`Self::scene_at`] places them).
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene at time `t` (s): [`Scene::at`], the scene itself when it is static.
    pub fn scene_at(&self, t: f64) -> std::result::Result<Cow<'_, Scene>, CollisionError> {
        self.scene.at(t)
    }

    /// The least clearance every sample keeps, mm.
    #[must_use]
    pub fn min_clearance(&self) -> f64 {
        self.min_clearance
    }
}

/// The clearance of the model's candidates: the robot places them in the world.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridClearance<'a> {
    pub(crate) robot: &'a Robot,
    pub(crate) settings: &'a ClearanceSettings,
    /// The samples the joints passed to it are of (sample i's moving obstacles are placed
    /// at its time); unused with a static scene.
    pub(crate) samples: &'a [Sample],
}

/// What one row's check found.
pub(crate) enum RowCheck {
    /// At least one candidate is clear (or none passed the other checks).
    Fine,
    /// A pair no φ moves is too close.
    Blocked(Pair, f64),
    /// Every candidate that passed the other checks is too close; the closest pair and
    /// clearance of the best of them (the largest clearance).
    AllBlocked(Pair, f64),
}

/// One row's check's outcome, in the row order of the grid.
pub(crate) type RowOutcome = std::result::Result<RowCheck, CollisionError>;

/// A worker's buffers for checking rows: the row's joints and the sweeps (the elbow's on a
/// nominal robot, the joints' where its points do not apply) of the static scene.
pub(crate) struct RowWorker<'a> {
    joints: Vec<[f64; 7]>,
    phis: Vec<f64>,
    reach: Option<Reach>,
    sweep: RowSweep<'a>,
    elbow: Option<ElbowSweep<'a>>,
}

impl RowWorker<'_> {
    /// The buffer the row's joints go into (one per grid φ).
    pub(crate) fn joints(&mut self) -> &mut [[f64; 7]] {
        &mut self.joints
    }

    /// Check row `i`, whose joints are in the buffer (or computed when asked: `on_demand`),
    /// against the scene at its sample's time: its admissible cells closer than the minimum
    /// become [`Cell::Collision`], with their pair in `pairs`. A moving scene is the row's
    /// own, with sweeps of its own.
    pub(crate) fn row(
        &mut self,
        check: &GridClearance,
        i: usize,
        cells: &mut [Cell],
        pairs: &mut RowPairs,
        on_demand: Option<OnDemand>,
    ) -> RowOutcome {
        let mut joints = match on_demand {
            None => RowJoints::Stored(&self.joints),
            Some(d) => RowJoints::OnDemand(d, &mut self.joints),
        };
        match check.scene_of(i)? {
            Cow::Borrowed(scene) => check.row(
                scene,
                cells,
                &mut joints,
                pairs,
                &mut self.sweep,
                self.elbow.as_mut(),
            ),
            Cow::Owned(scene) => {
                let mut sweep = RowSweep::new(&scene, self.reach);
                let mut elbow = self
                    .reach
                    .map(|r| ElbowSweep::new(&scene, &self.phis, r.lens(), r.scale()));
                check.row(
                    &scene,
                    cells,
                    &mut joints,
                    pairs,
                    &mut sweep,
                    elbow.as_mut(),
                )
            }
        }
    }
}

impl<'a> GridClearance<'a> {
    /// A worker's buffers for rows over the grid `phis`.
    pub(crate) fn worker(&self, phis: &[f64]) -> RowWorker<'a> {
        let reach = Reach::of(self.robot);
        let scene = &self.settings.scene;
        RowWorker {
            joints: vec![[0.0; 7]; phis.len()],
            phis: phis.to_vec(),
            reach,
            sweep: RowSweep::new(scene, reach),
            elbow: reach.map(|r| ElbowSweep::new(scene, phis, r.lens(), r.scale())),
        }
    }

    /// The scene at sample i's time ([`ClearanceSettings::scene_at`]); a static scene
    /// whatever i.
    fn scene_of(&self, i: usize) -> std::result::Result<Cow<'a, Scene>, CollisionError> {
        let scene = &self.settings.scene;
        if scene.is_static() {
            return Ok(Cow::Borrowed(scene));
        }
        match self.samples.get(i) {
            Some(s) => scene.at(s.t),
            None => Err(CollisionError::MotionPath {
                reason: format!("no time for sample {i} to place the obstacles at"),
            }),
        }
    }
    /// The skeleton of the model's joints `q` at the robot's joints [`placed`] (`to_user(q)`
    /// on an ideal robot, whose points come from one pass of the frames:
    /// [`Robot::nominal_points`], the same numbers as [`Skeleton::of`], half its work).
    fn skeleton(&self, q: &[f64; 7]) -> std::result::Result<Skeleton, CollisionError> {
        if self.robot.chain().is_some() {
            return Skeleton::of(self.robot, &placed(self.robot, q)?);
        }
        let user = self.robot.to_user(&Joints::new_unchecked(*q));
        Skeleton::from_points(self.robot.nominal_points(&user))
    }

    /// The closest of the pairs that no φ moves, at this skeleton.
    fn fixed(
        &self,
        scene: &Scene,
        s: &Skeleton,
    ) -> std::result::Result<Option<Clearance>, CollisionError> {
        let mut pairs: Vec<Pair> = Vec::new();
        for link in [Link::BaseShoulder, Link::WristTcp] {
            pairs.extend(
                (0..scene.obstacles().len()).map(|obstacle| Pair::Obstacle { link, obstacle }),
            );
        }
        let fixed_self = (Link::BaseShoulder, Link::WristTcp);
        if scene.self_pairs().contains(&fixed_self) {
            pairs.push(Pair::SelfCollision {
                a: fixed_self.0,
                b: fixed_self.1,
            });
        }
        let mut best: Option<Clearance> = None;
        for p in pairs {
            let c = scene.distance(s, p)?;
            if best.is_none_or(|b| c.distance < b.distance) {
                best = Some(c);
            }
        }
        Ok(best)
    }

    /// Check one row against `scene` (the row's): mark its admissible cells closer than
    /// the minimum as collisions.
    fn row(
        &self,
        scene: &Scene,
        cells: &mut [Cell],
        joints: &mut RowJoints,
        pairs: &mut RowPairs,
        sweep: &mut RowSweep,
        elbow: Option<&mut ElbowSweep>,
    ) -> std::result::Result<RowCheck, CollisionError> {
        let min = self.settings.min_clearance;
        if self.robot.is_calibrated() {
            super::clearance_chain::mark_unplaced(self.robot, cells, joints.all());
        }
        let Some(first) = cells.iter().position(|c| *c == Cell::Admissible) else {
            return Ok(RowCheck::Fine);
        };
        let s = self.skeleton(&joints.get(first))?;
        if let Some(c) = self.fixed(scene, &s)? {
            if c.distance < min {
                return Ok(RowCheck::Blocked(c.pair, c.distance));
            }
        }
        let mut free = false;
        let axis = self.robot.base().rotation().column(2).into_owned();
        let axis = parry3d_f64::math::Vector::new(axis.x, axis.y, axis.z);
        let elbow = match elbow {
            Some(e) => e.start_row(&s, first, axis, min)?.then_some(e),
            None => None,
        };
        if let Some(e) = elbow {
            // (One joint vector per cell: the worker's buffer.)
            let n = cells.len().min(joints.len());
            let row = (&mut cells[..n], Cell::Admissible, Cell::Collision);
            let mark = |k, pair, d| pairs.set(k, pair, d);
            free = e.check_row(first, row, mark, |k| self.skeleton(&joints.get(k)))?;
        } else {
            let joints = joints.all();
            sweep.start_row(&s, min)?;
            let list = scene.pairs();
            for k in first..cells.len() {
                if cells[k] != Cell::Admissible {
                    continue;
                }
                let q = &joints[k];
                let Some(c) = sweep.first_below(q, min, || self.skeleton(q))? else {
                    free = true;
                    continue;
                };
                cells[k] = Cell::Collision;
                if let Some(p) = list.iter().position(|p| *p == c.0) {
                    pairs.set(k, p, c.1);
                }
            }
        }
        if free {
            return Ok(RowCheck::Fine);
        }
        // Every candidate is blocked (an error follows): the best of them by its true
        // clearance (the closest pair), in column order on ties.
        let mut best: Option<(Pair, f64)> = None;
        for k in (first..cells.len()).filter(|&k| cells[k] == Cell::Collision) {
            if let Some(c) = scene.clearance(&self.skeleton(&joints.get(k))?)? {
                if best.is_none_or(|b| c.distance > b.1) {
                    best = Some((c.pair, c.distance));
                }
            }
        }
        Ok(match best {
            Some((p, d)) => RowCheck::AllBlocked(p, d),
            None => RowCheck::Fine,
        })
    }
}

/// The velocity along the self-motion (per unit φ) of the link's core point nearest
/// `core` on segment a–b whose ends move at `va`, `vb`.
fn point_velocity(core: Vector3<f64>, (a, b): (V3, V3), (va, vb): (V3, V3)) -> V3 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let s = if l2 > 0.0 {
        ((core - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    va * (1.0 - s) + vb * s
}

type V3 = Vector3<f64>;

impl GridClearance<'_> {
    /// [`Self::slope_in`] in the scene as given (the tests' static scenes).
    #[cfg(test)]
    pub(crate) fn slope(
        &self,
        q: &[f64; 7],
        dq: &[f64; 7],
    ) -> std::result::Result<Option<(Clearance, f64)>, CollisionError> {
        self.slope_in(&self.settings.scene, q, dq)
    }

    /// The clearance at the model's joints `q` and its derivative along the self-motion,
    /// dd/dφ, from the witness points and the Jacobian: with `dq` = ∂θ/∂φ (model joints),
    /// each skeleton point P moves at Σ_j dq_j z_j × (P − o_j) over the joints j before it
    /// (z_j, o_j the axis and origin of joint j in the world); a witness point on a link's
    /// core moves as the point of its segment it is on; and dd/dφ = n·(v₂ − v₁), n the unit
    /// vector from the first witness to the second (the envelope theorem: the witness
    /// points' own motion along the surfaces does not change d to first order).
    ///
    /// On a calibrated robot the skeleton and its motion are the true chain's at the placed
    /// joints, and `dq` is not used ([`super::clearance_chain`]).
    ///
    /// `None` where nothing is checked or the shapes touch or overlap (no unique normal).
    ///
    /// `scene` is the sample's: its obstacles placed at the sample's time, fixed there, so
    /// the slope is the arm's motion alone.
    fn slope_in(
        &self,
        scene: &Scene,
        q: &[f64; 7],
        dq: &[f64; 7],
    ) -> std::result::Result<Option<(Clearance, f64)>, CollisionError> {
        let user = placed(self.robot, q)?;
        let s = Skeleton::of(self.robot, &user)?;
        let Some(c) = scene.clearance(&s)? else {
            return Ok(None);
        };
        let gap = c.witness[1] - c.witness[0];
        let len = gap.norm();
        if !(c.distance > 0.0 && len > 0.0) {
            return Ok(None);
        }
        let n = gap / len;
        let f = self.robot.frames_world(&user);
        let p = s.points();
        // Point k of the skeleton (O, S, A, E, W, TCP) is moved by the joints before it:
        // S = origin of frame 2 by joint 1, A (frame 3) by 1-2, E (4) by 1-3, W (5) by
        // 1-4, the TCP by all seven; O by none.
        let moved_by = [0, 1, 2, 3, 4, 7];
        let v: [V3; 6] = std::array::from_fn(|k| {
            (0..moved_by[k]).fold(V3::zeros(), |acc, j| {
                let z = f[j].rotation.column(2).into_owned();
                acc + z.cross(&(p[k] - f[j].origin)) * dq[j]
            })
        });
        // On a calibrated robot: the true chain's points moving along its self-motion.
        let v = match (
            self.robot.is_calibrated(),
            chain_point_velocities(self.robot, &user),
        ) {
            (false, _) => v,
            (true, Some(v)) => v,
            (true, None) => return Ok(None),
        };
        let radius = |l: Link| self.settings.scene.radii().get(l);
        let link_v = |l: Link, core: V3| {
            let i = l.index();
            point_velocity(core, (p[i], p[i + 1]), (v[i], v[i + 1]))
        };
        let v1 = match c.pair {
            Pair::Obstacle { link, .. } | Pair::SelfCollision { a: link, .. } => {
                link_v(link, c.witness[0] - n * radius(link))
            }
        };
        let v2 = match c.pair {
            Pair::Obstacle { .. } => V3::zeros(),
            Pair::SelfCollision { b, .. } => link_v(b, c.witness[1] + n * radius(b)),
        };
        Ok(Some((c, n.dot(&(v2 - v1)))))
    }
}

impl GridClearance<'_> {
    /// The linearised clearance rows of an SQP iteration at the model's joints `joints`
    /// with the derivatives `derivs` (∂θ/∂φ first): per sample (in parallel, collected in
    /// order) whose closest pair has a slope ([`Self::slope_in`]), (sample, ∂d/∂φ, d − d_min)
    /// with d − d_min at least 0, so that δ = 0 stays feasible. A sample with no slope (a
    /// query error, or shapes touching) has no row: every step is checked on the true
    /// clearance anyway ([`Self::path_clear`]), and the result by [`verify`].
    pub(crate) fn linear_rows(
        &self,
        joints: &[[f64; 7]],
        derivs: &[([f64; 7], f64, f64)],
    ) -> Vec<(usize, f64, f64)> {
        let min = self.settings.min_clearance;
        let rows: Vec<Option<(usize, f64, f64)>> = joints
            .par_iter()
            .zip(derivs)
            .enumerate()
            .map(
                |(i, (q, d))| match self.scene_of(i).and_then(|sc| self.slope_in(&sc, q, &d.0)) {
                    Ok(Some((c, slope))) => Some((i, slope, (c.distance - min).max(0.0))),
                    _ => None,
                },
            )
            .collect();
        rows.into_iter().flatten().collect()
    }

    /// The soft clearance cost's model at an SQP iterate (Gauss–Newton): per sample whose
    /// closest pair has a slope s = ∂d/∂φ ([`Self::slope_in`], the clearance rows' own) and
    /// lies inside the band, (sample, gradient, curvature) of w_c·Δs·r(δ)², with
    /// r(δ) = (band − d − s·δ)/band linear in δ: gradient −2w_cΔs·r·s/band, curvature
    /// 2w_cΔs·s²/band². Empty when the term is off.
    pub(crate) fn soft_model(
        &self,
        joints: &[[f64; 7]],
        derivs: &[([f64; 7], f64, f64)],
        n_ref: usize,
    ) -> Vec<(usize, f64, f64)> {
        let Some((band, w)) = self.settings.soft else {
            return Vec::new();
        };
        let c = w / (n_ref.max(2) - 1) as f64;
        let rows: Vec<Option<(usize, f64, f64)>> = joints
            .par_iter()
            .zip(derivs)
            .enumerate()
            .map(
                |(i, (q, d))| match self.scene_of(i).and_then(|sc| self.slope_in(&sc, q, &d.0)) {
                    Ok(Some((cl, slope))) if cl.distance < band => {
                        let (_, dv) = self.settings.soft_term(cl.distance, n_ref);
                        Some((i, dv * slope, 2.0 * c * slope * slope / (band * band)))
                    }
                    _ => None,
                },
            )
            .collect();
        rows.into_iter().flatten().collect()
    }

    /// The soft clearance cost of a path (the model's joints) on an `n_ref`-sample path,
    /// from each sample's true clearance (summed in order; +∞ on a query error); 0 off.
    pub(crate) fn soft_total(&self, joints: &[[f64; 7]], n_ref: usize) -> f64 {
        if self.settings.soft.is_none() {
            return 0.0;
        }
        let per: Vec<f64> = joints
            .par_iter()
            .enumerate()
            .map(|(i, q)| {
                match self
                    .skeleton(q)
                    .and_then(|s| self.scene_of(i)?.clearance(&s))
                {
                    Ok(Some(c)) => self.settings.soft_term(c.distance, n_ref).0,
                    Ok(None) => 0.0,
                    Err(_) => f64::INFINITY,
                }
            })
            .collect();
        per.iter().sum()
    }

    /// Whether every sample of a path (the model's joints) keeps the minimum clearance (a
    /// query error counts as not clear).
    pub(crate) fn path_clear(&self, joints: &[[f64; 7]]) -> bool {
        joints.par_iter().enumerate().all(|(i, q)| {
            let min = self.settings.min_clearance;
            matches!(
                self.skeleton(q)
                    .and_then(|s| self.scene_of(i)?.first_below(&s, min)),
                Ok(None)
            )
        })
    }
}

/// The soft clearance cost's gradient (the SQP's model) against differences of the true
/// cost through the IK, and the check refusing a perturbed gradient.
#[cfg(test)]
mod tests {
    #[test]
    fn soft_clearance_gradient_matches_finite_differences() {
        use super::{ClearanceSettings, GridClearance};
        use crate::joints::wrap_to_pi;
        use std::f64::consts::PI;
        // Within a relative 10⁻⁴ of the larger plus 10⁻⁶ (as the slope check in `checks`).
        let slope_agrees = |a: f64, fd: f64| (a - fd).abs() <= 1e-4 * a.abs().max(fd.abs()) + 1e-6;
        use crate::collision::{LinkRadii, Obstacle, Scene, Shape, Skeleton};
        use crate::ik::IkProblem;
        use crate::joints::Joints;
        use crate::robot::Robot;
        use nalgebra::Vector3;
        use rand::{Rng, SeedableRng};
        let robot = Robot::paper();
        let arm = robot.model_arm();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let (mut checked, mut refused) = (0, 0);
        for _ in 0..400 {
            let q0: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
            let pose = crate::fk::fk(&arm, &Joints::new_unchecked(q0));
            let Ok(prob) = IkProblem::new(&arm, &pose) else {
                continue;
            };
            let rec = crate::ik::recover(&arm, &Joints::new_unchecked(q0)).unwrap();
            let at = |phi: f64| {
                prob.solve_with_manipulability(phi, rec.branch)
                    .ok()
                    .map(|(s, _)| s.joints.to_array())
            };
            let (phi, h) = (rec.phi, 1e-5);
            let (Some(q), Some(qp), Some(qm)) = (at(phi), at(phi + h), at(phi - h)) else {
                continue;
            };
            let dq: [f64; 7] = std::array::from_fn(|j| wrap_to_pi(qp[j] - qm[j]) / (2.0 * h));
            if dq.iter().any(|v| v.abs() > 20.0) {
                continue;
            }
            let s = Skeleton::of(&robot, &robot.to_user(&Joints::new_unchecked(q))).unwrap();
            let centre = s.points()[rng.gen_range(1..6)]
                + Vector3::new(rng.gen_range(-15.0..15.0), rng.gen_range(-15.0..15.0), 0.0);
            let ball = Obstacle::new(Shape::Sphere {
                center: centre,
                radius: 2.0,
            })
            .unwrap();
            let scene = Scene::new(LinkRadii::DEFAULT, vec![ball]).without_self_collision();
            let Ok(Some(c)) = scene.clearance(&s) else {
                continue;
            };
            if c.distance <= 0.0 {
                continue;
            }
            let band = c.distance + rng.gen_range(1.0..10.0);
            let settings = ClearanceSettings::new(scene, 0.0)
                .unwrap()
                .with_soft_cost(band, 2.0)
                .unwrap();
            let check = GridClearance {
                robot: &robot,
                settings: &settings,
                samples: &[],
            };
            let n_ref = 11;
            let model = check.soft_model(&[q], &[(dq, 0.0, 0.0)], n_ref);
            let [(0, grad, _)] = model.as_slice() else {
                continue;
            };
            let eta = 1e-4 / (1.0 + dq.iter().fold(0.0f64, |m, v| m.max(v.abs())));
            let cost = |p: f64| at(p).map(|q| check.soft_total(&[q], n_ref));
            let (Some(cp), Some(cm), Some(cp2), Some(cm2)) = (
                cost(phi + eta),
                cost(phi - eta),
                cost(phi + eta / 2.0),
                cost(phi - eta / 2.0),
            ) else {
                continue;
            };
            let fd = (4.0 * (cp2 - cm2) / eta - (cp - cm) / (2.0 * eta)) / 3.0;
            assert!(
                slope_agrees(*grad, fd),
                "analytic {grad}, finite difference {fd}"
            );
            if fd.abs() > 1e-3 {
                assert!(!slope_agrees(grad * 1.01, fd) && !slope_agrees(-grad, fd));
                refused += 1;
            }
            checked += 1;
        }
        println!("soft clearance gradient: {checked} checked, {refused} perturbed refused");
        assert!(
            checked >= 30 && refused >= 20,
            "{checked} checked, {refused} refused"
        );
    }
}
