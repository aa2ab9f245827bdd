//! The vector operations of [`relax_simd`](super::relax_simd), one implementation per
//! instruction set. The implementing types are tokens: they are built only inside
//! functions compiled for (and called only on CPUs with) their instruction set, which
//! makes the intrinsics sound.

use std::arch::x86_64::*;

/// The widest vector, in f64 lanes.
pub(super) const MAX_LANES: usize = 8;

pub(super) trait Simd: Copy {
    /// f64 lanes per vector (≤ [`MAX_LANES`]).
    const LANES: usize;
    type V: Copy;
    /// A lane mask (a vector of all-ones/zero lanes, or a mask register).
    type M: Copy;
    fn splat(self, x: f64) -> Self::V;
    /// # Safety
    /// `p` must be valid for reading `LANES` values.
    unsafe fn load(self, p: *const f64) -> Self::V;
    /// # Safety
    /// `p` must be valid for writing `LANES` values.
    unsafe fn store(self, p: *mut f64, v: Self::V);
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    fn abs(self, a: Self::V) -> Self::V;
    /// a > b (ordered: false with a NaN).
    fn gt(self, a: Self::V, b: Self::V) -> Self::M;
    /// a < b (ordered).
    fn lt(self, a: Self::V, b: Self::V) -> Self::M;
    /// Not (a ≤ b) (unordered: true with a NaN).
    fn not_le(self, a: Self::V, b: Self::V) -> Self::M;
    /// No lane set.
    fn none(self) -> Self::M;
    fn or(self, a: Self::M, b: Self::M) -> Self::M;
    fn and(self, a: Self::M, b: Self::M) -> Self::M;
    /// a and not b.
    fn and_not(self, a: Self::M, b: Self::M) -> Self::M;
    /// `b` where `m` is set, else `a`.
    fn select(self, m: Self::M, a: Self::V, b: Self::V) -> Self::V;
}

/// AVX2: four lanes, masks as vectors. A token (its field is private to this module):
/// made only by the unsafe [`Avx2::new`].
#[derive(Clone, Copy)]
pub(super) struct Avx2(());

/// AVX-512F: eight lanes, masks in mask registers. A token, as [`Avx2`].
#[derive(Clone, Copy)]
pub(super) struct Avx512(());

impl Avx2 {
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    pub(super) unsafe fn new() -> Self {
        Avx2(())
    }
}

impl Avx512 {
    /// # Safety
    /// The CPU must support AVX-512F.
    #[inline(always)]
    pub(super) unsafe fn new() -> Self {
        Avx512(())
    }
}

/// The arithmetic of a [`Simd`] impl, the same for every vector type but for the
/// intrinsics' names.
macro_rules! vector_ops {
    ($v:ty, $set1:ident, $load:ident, $store:ident, $add:ident, $sub:ident, $mul:ident) => {
        #[inline(always)]
        fn splat(self, x: f64) -> $v {
            // SAFETY: `self` is a token of this instruction set, made only where the CPU
            // has it (its unsafe `new`).
            unsafe { $set1(x) }
        }
        #[inline(always)]
        unsafe fn load(self, p: *const f64) -> $v {
            // SAFETY: `self` is a token of this instruction set (made only where the CPU
            // has it), and the caller guarantees that `p` is valid for `LANES` values (this
            // function's contract).
            unsafe { $load(p) }
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64, v: $v) {
            // SAFETY: `self` is a token of this instruction set (made only where the CPU
            // has it), and the caller guarantees that `p` is valid for `LANES` values (this
            // function's contract).
            unsafe { $store(p, v) }
        }
        #[inline(always)]
        fn add(self, a: $v, b: $v) -> $v {
            // SAFETY: `self` is a token of this instruction set, made only where the CPU
            // has it (its unsafe `new`).
            unsafe { $add(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: $v, b: $v) -> $v {
            // SAFETY: `self` is a token of this instruction set, made only where the CPU
            // has it (its unsafe `new`).
            unsafe { $sub(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: $v, b: $v) -> $v {
            // SAFETY: `self` is a token of this instruction set, made only where the CPU
            // has it (its unsafe `new`).
            unsafe { $mul(a, b) }
        }
    };
}

// Every `unsafe` block below: an `Avx2` / `Avx512` exists only where the CPU has the
// instruction set (their unsafe `new`); loads and stores are unaligned and their pointers
// are the callers' obligation.
impl Simd for Avx2 {
    const LANES: usize = 4;
    type V = __m256d;
    type M = __m256d;
    vector_ops!(
        __m256d,
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd
    );
    #[inline(always)]
    fn abs(self, a: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_and_pd(a, _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX))) }
    }
    #[inline(always)]
    fn gt(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(a, b) }
    }
    #[inline(always)]
    fn lt(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(a, b) }
    }
    #[inline(always)]
    fn not_le(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_cmp_pd::<_CMP_NLE_UQ>(a, b) }
    }
    #[inline(always)]
    fn none(self) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_setzero_pd() }
    }
    #[inline(always)]
    fn or(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_or_pd(a, b) }
    }
    #[inline(always)]
    fn and(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_and_pd(a, b) }
    }
    #[inline(always)]
    fn and_not(self, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_andnot_pd(b, a) }
    }
    #[inline(always)]
    fn select(self, m: __m256d, a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: `self` is an `Avx2`, made only where the CPU has AVX2 (`Avx2::new`).
        unsafe { _mm256_blendv_pd(a, b, m) }
    }
}

impl Simd for Avx512 {
    const LANES: usize = 8;
    type V = __m512d;
    type M = __mmask8;
    vector_ops!(
        __m512d,
        _mm512_set1_pd,
        _mm512_loadu_pd,
        _mm512_storeu_pd,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd
    );
    #[inline(always)]
    fn abs(self, a: __m512d) -> __m512d {
        // SAFETY: `self` is an `Avx512`, made only where the CPU has AVX-512F
        // (`Avx512::new`).
        unsafe { _mm512_abs_pd(a) }
    }
    #[inline(always)]
    fn gt(self, a: __m512d, b: __m512d) -> __mmask8 {
        // SAFETY: `self` is an `Avx512`, made only where the CPU has AVX-512F
        // (`Avx512::new`).
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b) }
    }
    #[inline(always)]
    fn lt(self, a: __m512d, b: __m512d) -> __mmask8 {
        // SAFETY: `self` is an `Avx512`, made only where the CPU has AVX-512F
        // (`Avx512::new`).
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b) }
    }
    #[inline(always)]
    fn not_le(self, a: __m512d, b: __m512d) -> __mmask8 {
        // SAFETY: `self` is an `Avx512`, made only where the CPU has AVX-512F
        // (`Avx512::new`).
        unsafe { _mm512_cmp_pd_mask::<_CMP_NLE_UQ>(a, b) }
    }
    #[inline(always)]
    fn none(self) -> __mmask8 {
        0
    }
    #[inline(always)]
    fn or(self, a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    fn and(self, a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    fn and_not(self, a: __mmask8, b: __mmask8) -> __mmask8 {
        a & !b
    }
    #[inline(always)]
    fn select(self, m: __mmask8, a: __m512d, b: __m512d) -> __m512d {
        // SAFETY: `self` is an `Avx512`, made only where the CPU has AVX-512F
        // (`Avx512::new`).
        unsafe { _mm512_mask_blend_pd(m, a, b) }
    }
}
