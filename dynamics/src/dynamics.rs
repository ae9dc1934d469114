//! The discrete-time dynamics trait and the derivative blocks it produces.

use nalgebra::{SMatrix, SVector};

use crate::{autodiff, Scalar};

/// The first-order expansion of x⁺ = f(x, u) about one (x, u): f, f_x, f_u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization<const NX: usize, const NU: usize> {
    /// f(x, u): the next state, in the model's state units.
    pub f: SVector<f64, NX>,
    /// ∂f/∂x (NX × NX).
    pub f_x: SMatrix<f64, NX, NX>,
    /// ∂f/∂u (NX × NU).
    pub f_u: SMatrix<f64, NX, NU>,
}

impl<const NX: usize, const NU: usize> Default for Linearization<NX, NU> {
    fn default() -> Self {
        Self {
            f: SVector::zeros(),
            f_x: SMatrix::zeros(),
            f_u: SMatrix::zeros(),
        }
    }
}

impl<const NX: usize, const NU: usize> Linearization<NX, NU> {
    /// True when every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        all_finite(&[self.f.as_slice(), self.f_x.as_slice(), self.f_u.as_slice()])
    }
}

/// True when every entry of `parts` is finite, without a branch per entry: an entry is NaN or
/// ±∞ exactly when its exponent bits are all ones, and the OR of those tests vectorises.
/// Solvers check every derivative block of every knot with it.
///
/// ```
/// use sinew_dynamics::all_finite;
/// assert!(all_finite(&[&[1.0, -2.0], &[f64::MAX, f64::MIN_POSITIVE / 2.0]]));
/// assert!(!all_finite(&[&[1.0], &[0.0, f64::NAN]]));
/// assert!(!all_finite(&[&[f64::NEG_INFINITY]]));
/// ```
#[inline]
pub fn all_finite(parts: &[&[f64]]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let mut non_finite = false;
    for part in parts {
        for v in *part {
            non_finite |= v.to_bits() & EXPONENT == EXPONENT;
        }
    }
    !non_finite
}

/// The second-order terms of full DDP: the Hessian of the contraction λᵀf(x, u)
/// (paper eq. 11–13, "the contraction of a tensor with a vector"), where λ = V'_x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrder<const NX: usize, const NU: usize> {
    /// ∂²(λᵀf)/∂x² (NX × NX, symmetric).
    pub xx: SMatrix<f64, NX, NX>,
    /// ∂²(λᵀf)/∂u∂x (NU × NX).
    pub ux: SMatrix<f64, NU, NX>,
    /// ∂²(λᵀf)/∂u² (NU × NU, symmetric).
    pub uu: SMatrix<f64, NU, NU>,
}

impl<const NX: usize, const NU: usize> Default for SecondOrder<NX, NU> {
    fn default() -> Self {
        Self {
            xx: SMatrix::zeros(),
            ux: SMatrix::zeros(),
            uu: SMatrix::zeros(),
        }
    }
}

impl<const NX: usize, const NU: usize> SecondOrder<NX, NU> {
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.xx
            .iter()
            .chain(self.ux.iter())
            .chain(self.uu.iter())
            .all(|v| v.is_finite())
    }
}

/// A discrete-time model x_{k+1} = f(x_k, u_k) with NX states and NU controls.
///
/// Implement [`step`](Dynamics::step) once, generic over the [`Scalar`]; the derivatives come by
/// forward-mode automatic differentiation. Override [`linearize`](Dynamics::linearize) or
/// [`contract_second_order`](Dynamics::contract_second_order) with analytic code where that is
/// faster; [`crate::check`] compares an override with finite differences.
///
/// Models are immutable during a solve (crocoddyl's model/data split): any scratch memory lives
/// in the solver.
pub trait Dynamics<const NX: usize, const NU: usize> {
    /// The next state f(x, u), evaluated in any scalar type.
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX>;

    /// f, f_x and f_u at (x, u). Default: two forward-mode AD passes (x, then u).
    ///
    /// `f` must be [`step`](Dynamics::step)`(x, u)`: solvers take it as the next state when they
    /// linearise along a rollout.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        autodiff::linearize(self, x, u, out);
    }

    /// The Hessian blocks of λᵀf(x, u) for a given λ (NX). Default: three AD passes (second-order
    /// duals on x and on u, a hyper-dual for the cross term).
    fn contract_second_order(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        out: &mut SecondOrder<NX, NU>,
    ) {
        autodiff::contract_second_order(self, x, u, lambda, out);
    }
}

impl<const NX: usize, const NU: usize, D: Dynamics<NX, NU> + ?Sized> Dynamics<NX, NU> for &D {
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        (**self).step(x, u)
    }
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        (**self).linearize(x, u, out)
    }
    fn contract_second_order(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        out: &mut SecondOrder<NX, NU>,
    ) {
        (**self).contract_second_order(x, u, lambda, out)
    }
}
