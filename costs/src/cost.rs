//! The cost trait and its derivative blocks.

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::Scalar;

use crate::autodiff;

/// Value, gradient and Hessian of a running cost l(k, x, u) at one knot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostDerivatives<const NX: usize, const NU: usize> {
    /// l (cost units).
    pub value: f64,
    /// ∂l/∂x.
    pub l_x: SVector<f64, NX>,
    /// ∂l/∂u.
    pub l_u: SVector<f64, NU>,
    /// ∂²l/∂x².
    pub l_xx: SMatrix<f64, NX, NX>,
    /// ∂²l/∂u².
    pub l_uu: SMatrix<f64, NU, NU>,
    /// ∂²l/∂u∂x (NU × NX).
    pub l_ux: SMatrix<f64, NU, NX>,
}

impl<const NX: usize, const NU: usize> Default for CostDerivatives<NX, NU> {
    fn default() -> Self {
        Self {
            value: 0.0,
            l_x: SVector::zeros(),
            l_u: SVector::zeros(),
            l_xx: SMatrix::zeros(),
            l_uu: SMatrix::zeros(),
            l_ux: SMatrix::zeros(),
        }
    }
}

impl<const NX: usize, const NU: usize> CostDerivatives<NX, NU> {
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.value.is_finite()
            && self
                .l_x
                .iter()
                .chain(self.l_u.iter())
                .chain(self.l_xx.iter())
                .chain(self.l_uu.iter())
                .chain(self.l_ux.iter())
                .all(|v| v.is_finite())
    }

    /// `self += weight · other`.
    pub fn add_scaled(&mut self, weight: f64, other: &Self) {
        self.value += weight * other.value;
        self.l_x += other.l_x * weight;
        self.l_u += other.l_u * weight;
        self.l_xx += other.l_xx * weight;
        self.l_uu += other.l_uu * weight;
        self.l_ux += other.l_ux * weight;
    }
}

/// Value, gradient and Hessian of a terminal cost l_T(x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerminalDerivatives<const NX: usize> {
    /// l_T (cost units).
    pub value: f64,
    /// ∂l_T/∂x.
    pub l_x: SVector<f64, NX>,
    /// ∂²l_T/∂x².
    pub l_xx: SMatrix<f64, NX, NX>,
}

impl<const NX: usize> Default for TerminalDerivatives<NX> {
    fn default() -> Self {
        Self {
            value: 0.0,
            l_x: SVector::zeros(),
            l_xx: SMatrix::zeros(),
        }
    }
}

impl<const NX: usize> TerminalDerivatives<NX> {
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.value.is_finite()
            && self
                .l_x
                .iter()
                .chain(self.l_xx.iter())
                .all(|v| v.is_finite())
    }

    /// `self += weight · other`.
    pub fn add_scaled(&mut self, weight: f64, other: &Self) {
        self.value += weight * other.value;
        self.l_x += other.l_x * weight;
        self.l_xx += other.l_xx * weight;
    }
}

/// The objective of an optimal-control problem over a horizon of T knots:
/// J = Σ_{k=0}^{T−1} l(k, x_k, u_k) + l_T(x_T). No dt factor is applied: put it in the weights.
///
/// Implement [`running`](Cost::running) and [`terminal`](Cost::terminal) generic over the
/// scalar; the derivative methods default to forward-mode AD and may be overridden.
pub trait Cost<const NX: usize, const NU: usize> {
    /// Running cost l(k, x, u) at knot k ∈ [0, T).
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S;

    /// Terminal cost l_T(x) at knot T.
    fn terminal<S: Scalar>(&self, x: &SVector<S, NX>) -> S;

    /// Value, gradient and Hessian of the running cost. Default: three AD passes.
    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        autodiff::running(self, k, x, u, out);
    }

    /// Value, gradient and Hessian of the terminal cost. Default: one AD pass.
    fn terminal_derivatives(&self, x: &SVector<f64, NX>, out: &mut TerminalDerivatives<NX>) {
        autodiff::terminal(self, x, out);
    }

    /// Moves the time origin of time-varying references: knot k of the horizon reads the
    /// references at knot k + `offset` (the terminal one at T + `offset`). A receding-horizon
    /// controller calls this as time advances; it must not allocate. Default: nothing (a
    /// time-invariant cost).
    fn set_knot_offset(&mut self, offset: usize) {
        let _ = offset;
    }
}

impl<const NX: usize, const NU: usize, C: Cost<NX, NU> + ?Sized> Cost<NX, NU> for &C {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        (**self).running(k, x, u)
    }
    fn terminal<S: Scalar>(&self, x: &SVector<S, NX>) -> S {
        (**self).terminal(x)
    }
    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        (**self).running_derivatives(k, x, u, out)
    }
    fn terminal_derivatives(&self, x: &SVector<f64, NX>, out: &mut TerminalDerivatives<NX>) {
        (**self).terminal_derivatives(x, out)
    }
}
