//! `redres.Arm`: kinematics, IK, feasible φ, singular φ and the way back of a
//! [`redres::robot::Robot`] (the paper's arm with base, tool, joint conventions and limits),
//! one method per library entry point (`Robot::fk`, `Robot::jacobian_tcp`, `Robot::ik`,
//! `Robot::recover`, `ik::feasible_phi` and `singularity::predict` on the wrist pose,
//! `urdf::robot_to_urdf`). The class and its methods are here; the work of the larger
//! ones is in concept modules: [`build`] (the constructor), [`solve`] (IK) and
//! [`phi_sets`] (feasible and singular φ).

mod build;
mod collide;
mod fast;
mod phi_sets;
mod solve;

use crate::convert::{branch_tuple, joint_rows, joints, one_pose, pose_matrix};
use crate::error::{value, BindError};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use redres::collision::LinkRadii;
use redres::robot::Robot;
use redres::{jacobian, Branch, Pose};
use std::path::PathBuf;

/// The arm: link lengths d1..d4 (mm), where it stands (base), what it holds (tool), the
/// user's joint zeros and directions, and joint limits.
///
/// ``redres.Arm()`` is the paper's arm (d = 10, 20, 30, 20 mm, identity base and tool,
/// continuous joints). Angles are in radians, lengths in millimetres; a pose is a 4×4
/// homogeneous transform or a 6-vector ``[x, y, z, roll, pitch, yaw]`` with
/// R = Rz(yaw)·Ry(pitch)·Rx(roll).
///
/// Every method speaks the user's frames: poses are the tool centre point (TCP) in the
/// world, joints are the user's. FK is ``T_world_tcp = base · T_0_7(θ) · tool`` with the
/// model's joints θ_i = direction_i·q_i + offset_i; IK solves the model for the wrist pose
/// ``base⁻¹ · T · tool⁻¹`` (frame {7}, origin the wrist centre W) and maps the joints back.
/// The redundancy angle phi, the branch, the feasible and singular phi sets and ω are the
/// model's, at W (they do not depend on the tool).
///
/// >>> import numpy as np, redres
/// >>> arm = redres.Arm()
/// >>> arm.geometry
/// (10.0, 20.0, 30.0, 20.0)
/// >>> q = arm.ik([30, 0, 10, 0.2, 0.3, 0.5], 0.5)
/// >>> T = arm.fk(q)
/// >>> bool(np.allclose(T[:3, 3], [30, 0, 10], atol=1e-9))
/// True
/// >>> T2, phi, br = arm.recover(q)
/// >>> round(phi, 12), br
/// (0.5, (1, 1, 1))
///
/// ``Arm(geometry=None, *, tool=None, base=None, joint_offsets=None,
/// joint_directions=None, limits=None)``:
///
/// - ``geometry``: ``[d1, d2, d3, d4]`` in mm (default: the paper's 10, 20, 30, 20);
///   each finite, > 0 and ≤ 1e6.
/// - ``tool``: the TCP in frame {7} (whose origin is W), ``base``: frame {0} in the world;
///   each a (4, 4) transform or ``[x, y, z, roll, pitch, yaw]`` (default: identity).
/// - ``joint_offsets``: 7 angles, rad, and ``joint_directions``: 7 signs (1 or -1): the
///   model's joint i is ``direction_i * q_i + offset_i`` (default: 0 and 1).
/// - ``limits``: per joint ``[min, max]`` in rad in the user's joint space (any finite
///   range, e.g. ±2π) or ``None`` for a continuous joint; a list of 7 such entries or a
///   (7, 2) array in which a row ``[-inf, inf]`` is a continuous joint (default: all
///   continuous). IK returns, per joint, the 2π-representative within the limits nearest
///   the seed (default 0).
///
/// >>> tool = [0, 0, 15, 0, 0, 0]                      # a 15 mm tool along z7
/// >>> a = redres.Arm(tool=tool, base=[100, 0, 50, 0, 0, np.pi / 2], limits=[(-4, 4)] * 7)
/// >>> q = a.ik([120, 30, 60, 0.1, 0.2, 0.3], 0.4)
/// >>> bool(np.allclose(a.fk(q), a.pose([120, 30, 60, 0.1, 0.2, 0.3]), atol=1e-9))
/// True
/// >>> redres.Arm([10, 20, 30, 25]).geometry
/// (10.0, 20.0, 30.0, 25.0)
/// >>> redres.Arm([10, -1, 30, 20])
/// Traceback (most recent call last):
/// ...
/// redres.RedresError: invalid geometry: d2 = -1 (each of d1..d4 must be finite, > 0 and ≤ 1e6 mm)
#[pyclass(name = "Arm", module = "redres", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyArm {
    pub robot: Robot,
    /// The link capsules' radii (O-S, S-A, A-E, E-W, W-TCP), mm: for `clearance` and plans.
    pub radii: LinkRadii,
}

pub use collide::radii_setting;

/// `recover`'s result: T, phi, branch.
type RecoverOut<'py> = (Bound<'py, PyAny>, f64, (i8, i8, i8));

/// Poses as one (4, 4) array, or (N, 4, 4) for a batch.
fn matrices<'py>(
    py: Python<'py>,
    mats: Vec<[f64; 16]>,
    batch: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let n = mats.len();
    if batch {
        let flat: Vec<f64> = mats.into_iter().flatten().collect();
        let a = Array3::from_shape_vec((n, 4, 4), flat).map_err(|e| value(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    } else {
        // One matrix: a copy into a fresh array is cheaper than handing over a Vec.
        let m = mats.first().copied().unwrap_or([f64::NAN; 16]);
        Ok(PyArray1::from_slice(py, &m).reshape([4, 4])?.into_any())
    }
}

/// `what[i]` in a batch, `what` alone otherwise.
fn where_(batch: bool, what: &str, i: usize) -> String {
    if batch {
        format!("{what}[{i}]")
    } else {
        what.to_string()
    }
}

#[pymethods]
impl PyArm {
    // Documented on the class (Python shows the class docstring for the constructor).
    #[new]
    #[pyo3(signature = (geometry=None, *, tool=None, base=None, joint_offsets=None, joint_directions=None, limits=None, link_radii=None))]
    fn new(
        geometry: Option<&Bound<'_, PyAny>>,
        tool: Option<&Bound<'_, PyAny>>,
        base: Option<&Bound<'_, PyAny>>,
        joint_offsets: Option<&Bound<'_, PyAny>>,
        joint_directions: Option<&Bound<'_, PyAny>>,
        limits: Option<&Bound<'_, PyAny>>,
        link_radii: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let radii = collide::link_radii(build::given(link_radii))?;
        Ok(PyArm {
            robot: build::robot(
                geometry,
                tool,
                base,
                joint_offsets,
                joint_directions,
                limits,
            )?,
            radii,
        })
    }

    /// The link capsules' radii, mm: ``(O-S, S-A, A-E, E-W, W-TCP)``.
    #[getter]
    fn link_radii(&self) -> (f64, f64, f64, f64, f64) {
        let [a, b, c, d, e] = self.radii.to_array();
        (a, b, c, d, e)
    }

    /// clearance(q, obstacles=None, *, ignore_pairs=None, self_collision=True)
    /// -> (distance, (name, name), (p, p))
    ///
    /// The least signed distance (mm; < 0: overlapping, by the penetration depth) between
    /// the arm's link capsules at the user's joints ``q`` (7,) and ``obstacles`` (a list of
    /// dicts, each a ``[[obstacles]]`` table of a config: ``shape`` and its keys), and
    /// between its non-adjacent links unless ``self_collision=False`` or the pair is in
    /// ``ignore_pairs`` (pairs of link names). Returns the distance, the pair (the link's
    /// name, then ``"obstacles[i]"`` or the other link's) and its witness points (two (3,)
    /// arrays, world mm: on the link, then on the other shape). Errors are the config's,
    /// naming the key (``obstacles[1].radius``). On a calibrated robot (``is_calibrated``)
    /// the capsules are around the true chain's points (docs/CONVENTIONS.md, "The true
    /// chain").
    ///
    /// >>> d, pair, (p, o) = redres.Arm().clearance(np.zeros(7), [{"shape": "half_space",
    /// ...     "point": [0, 0, -30], "normal": [0, 0, 1]}], self_collision=False)
    /// >>> round(d, 9), pair
    /// (18.0, ('E-W', 'obstacles[0]'))
    #[pyo3(signature = (q, obstacles=None, *, ignore_pairs=None, self_collision=true))]
    #[allow(clippy::type_complexity)]
    fn clearance<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        obstacles: Option<&Bound<'py, PyAny>>,
        ignore_pairs: Option<&Bound<'py, PyAny>>,
        self_collision: bool,
    ) -> PyResult<(
        f64,
        (String, String),
        (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>),
    )> {
        let c = collide::clearance(self, q, obstacles, ignore_pairs, self_collision)?;
        let [a, b] = c
            .witness
            .map(|w| PyArray1::from_slice(py, &[w.x, w.y, w.z]));
        Ok((c.distance, collide::pair_names(c.pair), (a, b)))
    }

    /// Arm.from_toml(path)
    ///
    /// The arm of a TOML file: a ``[robot]`` section (``geometry``, ``base``, ``tool``,
    /// ``joint_offsets``, ``joint_directions``, ``limits``; or ``urdf = "arm.urdf"``, a
    /// ``[robot.chain]`` table, a ``[robot.calibration]`` table) alone, or a whole plan config
    /// (then validated as ``redres plan`` does); errors name the file and the key. Its
    /// ``link_radii``: ``[robot] link_radii``, else its URDF's ``<collision>`` radii, else 2 mm.
    ///
    /// A robot whose true chain is not an ideal arm (``is_calibrated``) keeps both models:
    /// ``fk``, ``jacobian``, ``manipulability``, ``ik``, ``ik_all``, ``ik_batch``,
    /// ``recover`` and ``urdf`` are those of the true chain (IK: the nominal arm's closed
    /// form as the seed, then Newton / LM on the chain to 1e-12; a failure raises, nothing
    /// approximate is returned), while ``geometry``, ``base``, ``tool``, the joint
    /// conventions, ``feasible_phi`` and the singular sets are the nominal arm's
    /// (``nominal()``).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let (robot, radii) =
            redres::config::load_robot_file_with_radii(&path).map_err(BindError::from)?;
        Ok(PyArm { robot, radii })
    }

    /// Whether the arm has a true chain apart from its nominal arm (a ``[robot.calibration]``,
    /// a ``[robot.chain]`` or a URDF that is not ideal): then FK, the Jacobian, ω, IK and
    /// ``recover`` are those of the true chain.
    #[getter]
    fn is_calibrated(&self) -> bool {
        self.robot.is_calibrated()
    }

    /// nominal() -> Arm
    ///
    /// The nominal arm: the ideal arm fitted to the true chain (this arm itself when it is
    /// not calibrated). Its closed-form results are those the exact IK starts from.
    fn nominal(&self) -> Self {
        PyArm {
            robot: self.robot.nominal(),
            radii: self.radii,
        }
    }

    /// Link lengths ``(d1, d2, d3, d4)``, mm (the nominal arm's on a calibrated robot).
    #[getter]
    fn geometry(&self) -> (f64, f64, f64, f64) {
        let [a, b, c, d] = self.robot.arm().geometry().as_array();
        (a, b, c, d)
    }

    /// The TCP in frame {7} (origin W), (4, 4).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrices(py, vec![pose_matrix(self.robot.tool())], false)
    }

    /// Frame {0} in the world, (4, 4).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrices(py, vec![pose_matrix(self.robot.base())], false)
    }

    /// Joint offsets (7,), rad: model joint i = direction_i·q_i + offset_i.
    #[getter]
    fn joint_offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let o: Vec<f64> = self.robot.joint_maps().iter().map(|m| m.offset()).collect();
        PyArray1::from_vec(py, o)
    }

    /// Joint directions, 7 ints (1 or -1).
    #[getter]
    fn joint_directions(&self) -> Vec<i8> {
        self.robot
            .joint_maps()
            .iter()
            .map(|m| m.direction().as_i8())
            .collect()
    }

    /// Joint limits as a (7, 2) array ``[min, max]``, rad, in the user's joint space;
    /// ``[-inf, inf]`` for a continuous joint (``Arm(limits=arm.limits)`` is the same arm).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut a = Array2::zeros((7, 2));
        for (j, l) in self.robot.limits().iter().enumerate() {
            let (lo, hi) = l.map_or((f64::NEG_INFINITY, f64::INFINITY), |l| (l.min(), l.max()));
            a[[j, 0]] = lo;
            a[[j, 1]] = hi;
        }
        a.into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        let r = &self.robot;
        let [a, b, c, d] = r.arm().geometry().as_array();
        let mut s = format!("redres.Arm(geometry=[{a}, {b}, {c}, {d}]");
        let plain = Robot::new(*r.arm().geometry());
        if r.tool() != plain.tool() {
            s.push_str(", tool=...");
        }
        if r.base() != plain.base() {
            s.push_str(", base=...");
        }
        if r.joint_maps() != plain.joint_maps() {
            s.push_str(", joint_offsets=..., joint_directions=...");
        }
        if r.limits().iter().any(Option::is_some) {
            s.push_str(", limits=...");
        }
        if r.is_calibrated() {
            s.push_str(", chain=...");
        }
        s + ")"
    }

    /// fk(q, *, wrist=False) -> T
    ///
    /// Forward kinematics of the user's joints: q of shape (7,) gives the (4, 4) transform
    /// of the TCP in the world (mm); q of shape (N, 7) gives (N, 4, 4). With
    /// ``wrist=True``, frame {7} (origin W) in the world instead.
    ///
    /// >>> redres.Arm().fk(np.zeros(7))[:3, 3].tolist()
    /// [50.0, 0.0, -10.0]
    #[pyo3(signature = (q, *, wrist=false))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        wrist: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let jr = joint_rows(q, "q")?;
        let mut out = Vec::with_capacity(jr.rows.len());
        for (i, row) in jr.rows.iter().enumerate() {
            let qj = joints(row).map_err(|e| e.at(&where_(jr.batch, "q", i)))?;
            let f = self.robot.fk(&qj);
            out.push(pose_matrix(if wrist { &f.wrist } else { &f.tcp }));
        }
        matrices(py, out, jr.batch)
    }

    /// jacobian(q) -> J
    ///
    /// Geometric Jacobian at the TCP in the world frame, columns for the user's joints, as
    /// the library: rows 0-2 the angular velocity (unitless), rows 3-5 the linear velocity
    /// of the TCP (mm/rad); (6, 7) for q of shape (7,), (N, 6, 7) for (N, 7). (The
    /// Robotics Toolbox's ``jacob0`` puts the linear rows first.)
    ///
    /// >>> redres.Arm().jacobian(np.zeros(7))[:3, 0].tolist()
    /// [0.0, 0.0, 1.0]
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let jr = joint_rows(q, "q")?;
        let n = jr.rows.len();
        let mut flat = Vec::with_capacity(n * 42);
        for (i, row) in jr.rows.iter().enumerate() {
            let qj = joints(row).map_err(|e| e.at(&where_(jr.batch, "q", i)))?;
            let j = self.robot.jacobian_tcp(&qj);
            for r in 0..6 {
                for c in 0..7 {
                    flat.push(j[(r, c)]);
                }
            }
        }
        if jr.batch {
            Ok(Array3::from_shape_vec((n, 6, 7), flat)
                .map_err(|e| value(e.to_string()))?
                .into_pyarray(py)
                .into_any())
        } else {
            Ok(Array2::from_shape_vec((6, 7), flat)
                .map_err(|e| value(e.to_string()))?
                .into_pyarray(py)
                .into_any())
        }
    }

    /// manipulability(q) -> float or (N,) array
    ///
    /// ω = √det(J Jᵀ) in mm³, from its closed form (exactly 0 on the singular set), as in
    /// ``redres fk`` and ``trajectory.csv``. The same number at W and at the TCP, in any
    /// base frame and for any joint directions (the Jacobians differ by a factor of
    /// determinant 1). On a calibrated robot (``is_calibrated``): √det(J Jᵀ) of the true
    /// chain's Jacobian at its W, computed numerically (no closed form exists there).
    fn manipulability<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let jr = joint_rows(q, "q")?;
        let mut out = Vec::with_capacity(jr.rows.len());
        for (i, row) in jr.rows.iter().enumerate() {
            let qj = joints(row).map_err(|e| e.at(&where_(jr.batch, "q", i)))?;
            out.push(if self.robot.is_calibrated() {
                // The true chain has no closed form: √det(J Jᵀ) of its Jacobian at W.
                self.robot.dexterity(&qj).manipulability
            } else {
                let model = self.robot.to_model(&qj);
                jacobian::manipulability_closed_form(self.robot.arm(), &model)
            });
        }
        if jr.batch {
            Ok(Array1::from(out).into_pyarray(py).into_any())
        } else {
            Ok(out[0].into_pyobject(py)?.into_any())
        }
    }

    /// ik(T, phi, branch=(1, 1, 1), *, seed=None, out=None) -> q
    ///
    /// Closed-form IK: the 7 user joints (rad) that put the TCP at the pose T ((4, 4) or
    /// ``[x, y, z, roll, pitch, yaw]``, in the world) with redundancy angle ``phi`` (rad) on
    /// ``branch`` = (GK1, GK2, GK3), each ±1. Each joint is the 2π-representative within
    /// its limits nearest ``seed`` (7 angles; default 0), so in (−π, π] for continuous
    /// joints and no seed. Raises RedresError when the pose is out of reach, W is on the
    /// joint-1 axis, phi is outside ``feasible_phi(T)``, a joint has no angle within its
    /// limits, or the input is bad.
    ///
    /// >>> q = redres.Arm().ik(np.eye(4) + [[0, 0, 0, 40], [0, 0, 0, 10], [0, 0, 0, 10], [0, 0, 0, 0]], 0.3, (1, -1, 1))
    /// >>> q.shape
    /// (7,)
    /// >>> redres.Arm().ik([30, 10, 10, 0.6, 0.4, 1.2], 3.0)
    /// Traceback (most recent call last):
    /// ...
    /// redres.RedresError: phi = 3.000000 rad is outside the feasible set [-2.625241, 2.625241] of this pose
    ///
    /// ``out``: a preallocated C-contiguous, writeable float64 array of shape (7,) to write
    /// q into (then returned, no new array is made); a wrong dtype is a TypeError, a wrong
    /// shape, a non-contiguous or read-only array a RedresError, raised before anything
    /// is written. On a failed solve ``out`` is left as it was. A ``numpy.ndarray``
    /// ``T`` of shape (4, 4), native float64, C-contiguous and aligned (what ``np.array``,
    /// ``np.eye`` and ``fk`` make), and a Python float ``phi`` are read directly (the
    /// fastest call); any other array-like (lists, other dtypes or strides, subclasses)
    /// gives the same result, or raises the same error, through the general conversion.
    ///
    /// >>> a, q = redres.Arm(), np.empty(7)
    /// >>> a.ik([30, 0, 10, 0.2, 0.3, 0.5], 0.5, out=q) is q
    /// True
    /// >>> bool(np.array_equal(q, a.ik([30, 0, 10, 0.2, 0.3, 0.5], 0.5)))
    /// True
    /// >>> a.ik([30, 0, 10, 0.2, 0.3, 0.5], 0.5, out=np.empty(8))
    /// Traceback (most recent call last):
    /// ...
    /// redres.RedresError: out: expected shape (7,), got (8,)
    #[pyo3(signature = (pose, phi, branch=None, *, seed=None, out=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        phi: &Bound<'py, PyAny>,
        branch: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        solve::ik(&self.robot, py, pose, phi, branch, seed, out)
    }

    /// ik_all(T, phi, *, seed=None, out=None) -> (8, 7) array
    ///
    /// The joints of all 8 branches at ``phi``, rows in the order of ``Arm.branches()``;
    /// a row is NaN when one of its joints has no angle within its limits (never with
    /// continuous joints). ``out``: a preallocated C-contiguous, writeable float64 (8, 7)
    /// array to write into and return, checked as in ``ik``.
    ///
    /// >>> Q = np.empty((8, 7))
    /// >>> redres.Arm().ik_all(redres.Arm.pose([30, 0, 10, 0.2, 0.3, 0.5]), 0.5, out=Q) is Q
    /// True
    /// >>> redres.Arm().ik_all([30, 0, 10, 0.2, 0.3, 0.5], 0.5, out=np.empty((8, 7), np.float32))
    /// Traceback (most recent call last):
    /// ...
    /// TypeError: out: expected a numpy float64 array of shape (8, 7), got an array of dtype float32
    #[pyo3(signature = (pose, phi, *, seed=None, out=None))]
    fn ik_all<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        phi: &Bound<'py, PyAny>,
        seed: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        solve::ik_all(&self.robot, py, pose, phi, seed, out)
    }

    /// ik_batch(Ts, phis, branch=(1, 1, 1), *, out=None) -> (Q, ok)
    ///
    /// IK for N poses at once, in parallel (rayon) with the GIL released. ``Ts``: (N, 4, 4)
    /// or (N, 6); ``phis``: (N,) or one number for all. Returns Q (N, 7) and ok (N,) bool;
    /// rows that have no solution (out of reach, phi infeasible, outside the limits, a
    /// non-finite number, not a rotation) are NaN with ok False — ``ik(Ts[i], phis[i],
    /// branch)`` raises with the reason. Row i equals ``ik(Ts[i], phis[i], branch)`` bit
    /// for bit. ``out``: a preallocated C-contiguous, writeable float64 (N, 7) array that
    /// becomes Q (checked as in ``ik``; every row is written, NaN where not ok); it is
    /// written with the GIL released, so no other thread may use it during the call.
    /// A native float64 C-contiguous ``Ts`` is read in place with the GIL released too
    /// (no copy; copied first when ``out`` shares its memory), so no other thread may
    /// write it during the call either.
    ///
    /// >>> Ts = redres.Arm().fk(np.full((3, 7), 0.4))
    /// >>> Q = np.empty((3, 7))
    /// >>> Q2, ok = redres.Arm().ik_batch(Ts, 0.1, out=Q)
    /// >>> Q2 is Q, ok.tolist()
    /// (True, [True, True, True])
    #[pyo3(signature = (poses, phis, branch=None, *, out=None))]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        phis: &Bound<'py, PyAny>,
        branch: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<solve::BatchOut<'py>> {
        solve::ik_batch(&self.robot, py, poses, phis, branch, out)
    }

    /// feasible_phi(T) -> list of (lo, hi)
    ///
    /// The feasible redundancy angles of the TCP pose as closed intervals within [−π, π],
    /// in increasing order (they depend on the position of W only). On a calibrated robot
    /// these are the nominal arm's (``nominal().feasible_phi``): the true chain's feasible
    /// set differs from them by about its deviation, and ``ik`` near a bound may raise.
    ///
    /// >>> [(round(a, 6), round(b, 6)) for a, b in redres.Arm().feasible_phi([30, 10, 10, 0.6, 0.4, 1.2])]
    /// [(-2.625241, 2.625241)]
    fn feasible_phi(&self, pose: &Bound<'_, PyAny>) -> PyResult<Vec<(f64, f64)>> {
        phi_sets::feasible_phi(&self.robot, pose)
    }

    /// singular_phis(T) -> list of dict
    ///
    /// The predicted singular redundancy angles of the TCP pose, sorted by phi: dicts with
    /// ``phi`` (rad), ``condition`` (1-4), ``type`` ("I" or "II") and ``branches`` (the
    /// (g1, g2, g3) that are singular there). Conditions holding at every phi (e.g. W on
    /// the joint-1 axis) are in ``singular_set(T)["pose_conditions"]``. On a calibrated
    /// robot: the nominal arm's predictions (the true chain's singular φ are near them).
    ///
    /// >>> s = redres.Arm().singular_phis([30, 0, 10, 0.2, 0.3, 0.5])  # the paper's X_e2
    /// >>> [(d["phi"], d["condition"], d["type"], len(d["branches"])) for d in s]
    /// [(0.0, 4, 'II', 8), (3.141592653589793, 4, 'II', 8)]
    fn singular_phis<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        phi_sets::singular_phis(&self.robot, py, pose)
    }

    /// singular_set(T) -> dict
    ///
    /// ``{"singular_phis": [...], "pose_conditions": [...]}``, as ``redres singular --json``:
    /// the list of ``singular_phis(T)`` plus the conditions (1-4) that hold at every phi.
    fn singular_set<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        phi_sets::singular_set(&self.robot, py, pose)
    }

    /// recover(q) -> (T, phi, branch)
    ///
    /// The way back: the TCP pose (4, 4) in the world, redundancy angle and branch of a
    /// user joint vector, so that ``ik(T, phi, branch)`` gives q back (mod 2π, or exactly
    /// with ``seed=q``). Raises when W is on the joint-1 axis (phi undefined).
    fn recover<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<RecoverOut<'py>> {
        let jr = joint_rows(q, "q")?;
        let (false, Some(row)) = (jr.batch, jr.rows.first()) else {
            return Err(value(format!(
                "q: recover takes one joint vector (7,), got {} rows",
                jr.rows.len()
            ))
            .into());
        };
        let qj = joints(row).map_err(|e| e.at("q"))?;
        let r = self.robot.recover(&qj).map_err(BindError::from)?;
        Ok((
            matrices(py, vec![pose_matrix(&r.tcp)], false)?,
            r.phi,
            branch_tuple(r.branch),
        ))
    }

    /// branches() -> list of (g1, g2, g3)
    ///
    /// The 8 branches in the library's order (the rows of ``ik_all``).
    ///
    /// >>> redres.Arm.branches()[:3]
    /// [(1, 1, 1), (1, 1, -1), (1, -1, 1)]
    #[staticmethod]
    fn branches() -> Vec<(i8, i8, i8)> {
        Branch::ALL.iter().map(|b| branch_tuple(*b)).collect()
    }

    /// urdf() -> str
    ///
    /// The arm as a URDF robot description (the library's ``urdf::robot_to_urdf``):
    /// metres; joint i is the user's q_i (limited joints ``revolute`` with their limits,
    /// the others ``continuous``); link ``base_link`` is the world, ``tip`` frame {7} at W,
    /// ``tool`` the TCP.
    fn urdf(&self) -> String {
        redres::urdf::robot_to_urdf(&self.robot)
    }

    /// A pose (4, 4) from ``[x, y, z, roll, pitch, yaw]`` (mm, rad), checked.
    ///
    /// >>> redres.Arm.pose([1, 2, 3, 0, 0, 0])[:3, 3].tolist()
    /// [1.0, 2.0, 3.0]
    #[staticmethod]
    fn pose<'py>(py: Python<'py>, xyzrpy: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let p: Pose = one_pose(xyzrpy, "pose")?;
        matrices(py, vec![pose_matrix(&p)], false)
    }
}
