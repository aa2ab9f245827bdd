//! The instruction sets the vectorised kernels (the batched IK, the DP's row relaxation,
//! the scalar IK's atan2 lanes) are compiled for, chosen at run time. Every copy of a kernel computes the same IEEE
//! operations in the same order (no fused multiply-add: Rust never contracts a·b + c), so
//! all copies give the same bits; the tests run each copy the CPU has.

/// An instruction set a kernel has a copy for, fastest first in [`Isa::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// x86-64 with AVX-512F (8 f64 per vector).
    Avx512,
    /// x86-64 with AVX2 (4 f64 per vector).
    Avx2,
    /// Any target: plain Rust, vectorised as far as the default target allows.
    Portable,
}

impl Isa {
    /// Every instruction set, fastest first.
    pub(crate) const ALL: [Isa; 3] = [Isa::Avx512, Isa::Avx2, Isa::Portable];

    /// Whether this CPU runs the copy for `self`.
    pub(crate) fn available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            Isa::Portable => true,
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest instruction set this CPU runs.
    pub(crate) fn best() -> Isa {
        Isa::ALL
            .into_iter()
            .find(|i| i.available())
            .unwrap_or(Isa::Portable)
    }

    /// The instruction sets this CPU runs, fastest first (for the tests).
    #[cfg(test)]
    pub(crate) fn available_all() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.available()).collect()
    }
}
