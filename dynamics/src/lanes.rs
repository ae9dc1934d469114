//! Two f64 lanes in one SSE2 register on x86-64 (two values in an array elsewhere): one row of
//! two tangent columns, or one Jacobian entry in both, for the integrators' chain rules. The
//! compiler's own vectoriser pairs the rows of one column instead (they are adjacent in
//! memory) and falls back to scalar code.

use crate::Linearization;

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod imp {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_unpackhi_pd,
    };

    // SAFETY (every `unsafe` block below): the intrinsics only need SSE2, which this module is
    // compiled for (`target_feature = "sse2"`, part of the x86-64 baseline); none touches memory.

    /// Two f64 lanes: lane-wise sums and products, in IEEE double precision like f64's.
    #[derive(Clone, Copy)]
    pub(crate) struct Lanes(__m128d);

    impl Lanes {
        /// The lanes `[first, second]`.
        #[inline(always)]
        pub(crate) fn new([first, second]: [f64; 2]) -> Self {
            Self(unsafe { _mm_set_pd(second, first) })
        }

        /// `value` in both lanes.
        #[inline(always)]
        pub(crate) fn splat(value: f64) -> Self {
            Self(unsafe { _mm_set1_pd(value) })
        }

        /// Lane-wise sum.
        #[inline(always)]
        pub(crate) fn plus(self, other: Self) -> Self {
            Self(unsafe { _mm_add_pd(self.0, other.0) })
        }

        /// Lane-wise product.
        #[inline(always)]
        pub(crate) fn times(self, other: Self) -> Self {
            Self(unsafe { _mm_mul_pd(self.0, other.0) })
        }

        /// The lanes as `[first, second]`.
        #[inline(always)]
        pub(crate) fn get(self) -> [f64; 2] {
            unsafe {
                [
                    _mm_cvtsd_f64(self.0),
                    _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)),
                ]
            }
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
mod imp {
    /// Two f64 lanes: lane-wise sums and products.
    #[derive(Clone, Copy)]
    pub(crate) struct Lanes([f64; 2]);

    impl Lanes {
        /// The lanes `[first, second]`.
        #[inline(always)]
        pub(crate) fn new(lanes: [f64; 2]) -> Self {
            Self(lanes)
        }

        /// `value` in both lanes.
        #[inline(always)]
        pub(crate) fn splat(value: f64) -> Self {
            Self([value, value])
        }

        /// Lane-wise sum.
        #[inline(always)]
        pub(crate) fn plus(self, other: Self) -> Self {
            Self([self.0[0] + other.0[0], self.0[1] + other.0[1]])
        }

        /// Lane-wise product.
        #[inline(always)]
        pub(crate) fn times(self, other: Self) -> Self {
            Self([self.0[0] * other.0[0], self.0[1] * other.0[1]])
        }

        /// The lanes as `[first, second]`.
        #[inline(always)]
        pub(crate) fn get(self) -> [f64; 2] {
            self.0
        }
    }
}

pub(crate) use imp::Lanes;

/// Entry (row, column) of the tangents [∂x/∂x₀ | ∂x/∂u] in `t`; 0 past the last column (the
/// spare lane of an odd column count).
#[inline(always)]
pub(crate) fn tangent<const NX: usize, const NU: usize>(
    t: &Linearization<NX, NU>,
    row: usize,
    column: usize,
) -> f64 {
    if column < NX {
        t.f_x[(row, column)]
    } else if column < NX + NU {
        t.f_u[(row, column - NX)]
    } else {
        0.0
    }
}

/// Sets entry (row, column) of the tangents in `t`; nothing past the last column.
#[inline(always)]
pub(crate) fn set_tangent<const NX: usize, const NU: usize>(
    t: &mut Linearization<NX, NU>,
    row: usize,
    column: usize,
    value: f64,
) {
    if column < NX {
        t.f_x[(row, column)] = value;
    } else if column < NX + NU {
        t.f_u[(row, column - NX)] = value;
    }
}
