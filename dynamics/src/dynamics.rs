//! The discrete-time dynamics trait, the derivative blocks it produces, and its forward-mode AD
//! defaults: x and u are differentiated in separate passes, since stable Rust cannot size a dual
//! vector by NX + NU (cheaper too: docs/design.md, measured facts).

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::{Dual2SVec64, DualNum, DualSVec64};

use crate::seed::{cross_u, cross_x, dual as seeded_dual, dual2 as seeded_dual2};
use crate::Scalar;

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
        self.entry_sum().is_finite()
            || all_finite(&[self.f.as_slice(), self.f_x.as_slice(), self.f_u.as_slice()])
    }

    /// The [`EntrySum`] of f, f_x and f_u.
    #[inline(always)]
    pub fn entry_sum(&self) -> EntrySum {
        EntrySum::default()
            .plus(self.f.as_slice())
            .plus(self.f_x.as_slice())
            .plus(self.f_u.as_slice())
    }
}

/// True when every entry of `parts` is finite, with one test on their sum (see [`EntrySum`]);
/// a non-finite sum (which finite entries give only by overflow) is settled entry by entry.
/// Solvers check every derivative block of every knot with it.
///
/// ```
/// use sinew_dynamics::all_finite;
/// assert!(all_finite(&[&[1.0, -2.0], &[f64::MAX, f64::MIN_POSITIVE / 2.0]]));
/// assert!(all_finite(&[&[f64::MAX, f64::MAX, f64::MAX, f64::MAX, f64::MAX]])); // sum overflows
/// assert!(!all_finite(&[&[1.0], &[0.0, f64::NAN]]));
/// assert!(!all_finite(&[&[f64::NEG_INFINITY]]));
/// assert!(!all_finite(&[&[f64::INFINITY, f64::NEG_INFINITY]]));
/// ```
#[inline]
pub fn all_finite(parts: &[&[f64]]) -> bool {
    let sum = parts
        .iter()
        .fold(EntrySum::default(), |sum, part| sum.plus(part));
    sum.is_finite() || parts.iter().all(|part| part.iter().all(|v| v.is_finite()))
}

/// A sum of f64 entries for finiteness checks: a NaN or ±∞ entry makes the sum NaN or ±∞, so a
/// finite sum means finite entries (the converse fails only by overflow: check the entries
/// then). It runs in four lanes, which vectorise; add fixed-size blocks one call each, so that
/// each call unrolls.
///
/// ```
/// use sinew_dynamics::EntrySum;
/// assert!(EntrySum::default().plus(&[1.0, 2.0, 3.0, 4.0, 5.0]).plus(&[-1e300]).is_finite());
/// assert!(!EntrySum::default().plus(&[1.0]).plus(&[f64::NAN, 0.0]).is_finite());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EntrySum {
    lanes: [f64; 4],
}

impl EntrySum {
    /// The sum with `part`'s entries added.
    #[inline(always)]
    #[must_use]
    pub fn plus(mut self, part: &[f64]) -> Self {
        let mut chunks = part.chunks_exact(4);
        for chunk in &mut chunks {
            for (lane, v) in self.lanes.iter_mut().zip(chunk) {
                *lane += v;
            }
        }
        for (lane, v) in self.lanes.iter_mut().zip(chunks.remainder()) {
            *lane += v;
        }
        self
    }

    /// True when the sum is finite: then every entry added is.
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        let [a, b, c, d] = self.lanes;
        ((a + b) + (c + d)).is_finite()
    }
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
        linearize(self, x, u, out);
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
        contract_second_order(self, x, u, lambda, out);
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

pub(crate) fn linearize<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    out: &mut Linearization<NX, NU>,
) where
    M: Dynamics<NX, NU> + ?Sized,
{
    let fx = model.step(&seeded_dual(x), &u.map(DualSVec64::<NX>::from_re));
    for (i, fi) in fx.iter().enumerate() {
        out.f[i] = fi.re;
        let row = fi.eps.unwrap_generic(Const::<NX>, U1);
        out.f_x.row_mut(i).copy_from(&row.transpose());
    }
    let fu = model.step(&x.map(DualSVec64::<NU>::from_re), &seeded_dual(u));
    for (i, fi) in fu.iter().enumerate() {
        let row = fi.eps.unwrap_generic(Const::<NU>, U1);
        out.f_u.row_mut(i).copy_from(&row.transpose());
    }
}

pub(crate) fn contract_second_order<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    lambda: &SVector<f64, NX>,
    out: &mut SecondOrder<NX, NU>,
) where
    M: Dynamics<NX, NU> + ?Sized,
{
    // λᵀf with second-order duals on x.
    let fxx = model.step(&seeded_dual2(x), &u.map(Dual2SVec64::<NX>::from_re));
    let cx = contract(&fxx, lambda);
    out.xx = cx.v2.unwrap_generic(Const::<NX>, Const::<NX>);

    let fuu = model.step(&x.map(Dual2SVec64::<NU>::from_re), &seeded_dual2(u));
    let cu = contract(&fuu, lambda);
    out.uu = cu.v2.unwrap_generic(Const::<NU>, Const::<NU>);

    // Mixed partials, forward over forward: the inner dual carries ∂/∂x, the outer one ∂/∂u_j,
    // so the outer derivative's inner part is row j of ∂²(λᵀf)/∂u∂x. NU cheap passes instead of
    // one hyper-dual pass (measured 2–3× faster for NU = 1).
    let xh = cross_x(x);
    for j in 0..NU {
        let uh = cross_u::<NX, NU>(u, j);
        let fux = model.step(&xh, &uh);
        let row = contract(&fux, lambda)
            .eps
            .eps
            .unwrap_generic(Const::<NX>, U1);
        out.ux.row_mut(j).copy_from(&row.transpose());
    }
}

#[inline]
fn contract<D: DualNum<Primitive = f64> + Copy, const NX: usize>(
    f: &SVector<D, NX>,
    lambda: &SVector<f64, NX>,
) -> D {
    let mut acc = D::from(0.0);
    for i in 0..NX {
        acc += f[i] * lambda[i];
    }
    acc
}
