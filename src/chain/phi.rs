//! The points S, A, W and the redundancy angle φ on the true chain (module docs of
//! [`super`]), with the derivative of φ for the IK's seventh equation.

use super::kin::ChainFrames;
use super::Chain;
use crate::joints::wrap_to_pi;
use nalgebra::Vector3;

/// The foot on line 1 (point p, unit direction u) of the common perpendicular with line 2,
/// or `None` if the lines are parallel to 1e-12.
pub(super) fn foot_on_first(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let w = p - q;
    let c = u.dot(v);
    let den = 1.0 - c * c;
    if !(den > 1e-12) {
        return None;
    }
    let s = (c * v.dot(&w) - u.dot(&w)) / den;
    Some(p + u * s)
}

/// A and the pieces of its derivative: A = o₃ + a₃·t, t = (S − o₃)·n/(a₃·n), n = a₂.
pub(super) fn point_a(f: &ChainFrames, s: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (o3, a3, n) = (f.origins[2], f.axes[2], f.axes[1]);
    let den = a3.dot(&n);
    if !(den.abs() > 1e-9) {
        return None;
    }
    Some(o3 + a3 * ((s - o3).dot(&n) / den))
}

/// φ and ∂φ/∂q₁, ∂φ/∂q₂ for the frames `f` and the wrist centre `w` held fixed.
pub(super) struct PhiGrad {
    pub(super) phi: f64,
    pub(super) d: [f64; 2],
}

impl Chain {
    /// φ at the frames `f` with W at `w` (module docs); `None` where it is undefined (A
    /// undefined, or W on axis 1: k undefined).
    pub(super) fn phi_at(&self, f: &ChainFrames, w: &Vector3<f64>) -> Option<PhiGrad> {
        let o = [f.origins[0], f.origins[1], f.origins[2]];
        let a = [f.axes[0], f.axes[1], f.axes[2]];
        self.phi_with(&o, &a, w, f64::atan2)
    }

    /// [`Self::phi_at`] from the origins `o` and axes `a` of joints 1-3 and with this
    /// `atan2` (the Newton step of [`super::solve`] passes [`crate::fastmath::atan2`]).
    #[inline(always)]
    pub(super) fn phi_with(
        &self,
        o: &[Vector3<f64>; 3],
        ax: &[Vector3<f64>; 3],
        w: &Vector3<f64>,
        atan2: impl Fn(f64, f64) -> f64,
    ) -> Option<PhiGrad> {
        let s = self.shoulder;
        let (o3, a3, n) = (o[2], ax[2], ax[1]);
        let den = a3.dot(&n);
        if !(den.abs() > 1e-9) {
            return None;
        }
        let num = (s - o3).dot(&n);
        let t = num / den;
        let a = o3 + a3 * t;
        let sw = w - s;
        let kx = sw.cross(&self.z0);
        let kn = kx.norm();
        if !(kn > 1e-9 * sw.norm().max(1e-300)) {
            return None;
        }
        let k = kx / kn;
        let sa = a - s;
        let ksw = k.cross(&sw);
        let fv = sa.dot(&ksw);
        let gv = sa.dot(&sw);
        let phi = atan2(fv, gv);
        let h = fv * fv + gv * gv;
        // dA for a rotation about joint j: points x → aⱼ × (x − oⱼ), vectors v → aⱼ × v.
        let mut d = [0.0; 2];
        for (j, dj) in d.iter_mut().enumerate() {
            let (aj, oj) = (ax[j], o[j]);
            let do3 = aj.cross(&(o3 - oj));
            let da3 = aj.cross(&a3);
            let dn = if j == 0 {
                aj.cross(&n)
            } else {
                Vector3::zeros()
            };
            let dnum = -do3.dot(&n) + (s - o3).dot(&dn);
            let dden = da3.dot(&n) + a3.dot(&dn);
            let dt = (dnum * den - num * dden) / (den * den);
            let da = do3 + da3 * t + a3 * dt;
            *dj = (gv * da.dot(&ksw) - fv * da.dot(&sw)) / h;
        }
        Some(PhiGrad { phi, d })
    }

    /// φ of the user's joints `q` on the true chain (W from q), wrapped to (−π, π]; `None`
    /// where it is undefined (W on axis 1).
    #[must_use]
    pub fn phi(&self, q: &[f64; 7]) -> Option<f64> {
        let f = self.frames(q);
        let w = f.tcp.apply(&self.wrist_in_tool);
        self.phi_at(&f, &w).map(|g| wrap_to_pi(g.phi))
    }

    /// The named points S, A, W at `q` (world, mm); A is `None` where undefined.
    #[must_use]
    pub fn points(&self, q: &[f64; 7]) -> (Vector3<f64>, Option<Vector3<f64>>, Vector3<f64>) {
        let f = self.frames(q);
        let w = f.tcp.apply(&self.wrist_in_tool);
        (self.shoulder, point_a(&f, &self.shoulder), w)
    }
}
