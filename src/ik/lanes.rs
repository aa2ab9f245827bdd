//! How the IK runs its independent atan2 calls: plain Rust lane arrays on any target, or
//! one AVX2 vector behind a token that only `unsafe` code can make.

use crate::fastmath::atan2_lanes;

/// How the IK runs its independent atan2 calls side by side (the same bits either way).
pub(super) trait Atan2Lanes: Copy {
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2];
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4];
}

/// Lane arrays in plain Rust ([`atan2_lanes`]), for any target.
#[derive(Clone, Copy)]
pub(super) struct PlainLanes;

impl Atan2Lanes for PlainLanes {
    #[inline(always)]
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2] {
        atan2_lanes(y, x)
    }
    #[inline(always)]
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
        atan2_lanes(y, x)
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use avx_lanes::AvxLanes;

#[cfg(target_arch = "x86_64")]
mod avx_lanes {
    /// One AVX vector ([`crate::fastmath::atan2_x4`]; two pairs are padded with (1, 1)).
    /// A token: its field is private to this module, so the only way to get one is the
    /// unsafe [`AvxLanes::new`].
    #[derive(Clone, Copy)]
    pub(in crate::ik) struct AvxLanes(());

    impl AvxLanes {
        /// # Safety
        /// The CPU must support AVX2.
        #[inline(always)]
        pub(in crate::ik) unsafe fn new() -> Self {
            AvxLanes(())
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Atan2Lanes for AvxLanes {
    #[inline(always)]
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2] {
        let [a, b, _, _] = self.atan2_4([y[0], y[1], 1.0, 1.0], [x[0], x[1], 1.0, 1.0]);
        [a, b]
    }
    #[inline(always)]
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
        // SAFETY: an `AvxLanes` exists only where the CPU has AVX2 (`AvxLanes::new`).
        unsafe { crate::fastmath::atan2_x4(y, x) }
    }
}
