//! Weighted sums of cost terms.

use nalgebra::SVector;
use sinew_dynamics::Scalar;

use crate::{Cost, CostDerivatives, TerminalDerivatives};

/// The sum of two costs `a + b` (weight a term with [`CostExt::scaled`]).
///
/// Each term keeps its own (analytic or AD) derivatives and reads the same absolute knot.
/// Build it with [`CostExt::plus`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sum<A, B> {
    /// First term.
    pub a: A,
    /// Second term.
    pub b: B,
}

/// A cost multiplied by a constant weight (dimensionless). Build it with [`CostExt::scaled`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaled<C> {
    /// The term.
    pub cost: C,
    /// Its weight.
    pub weight: f64,
}

/// Combinators for building sums of weighted terms.
///
/// ```
/// use sinew_costs::{Cost, CostExt, QuadraticCost, StateLimitBarrier};
/// use sinew_dynamics::{SMatrix, SVector};
///
/// let tracking = QuadraticCost::<2, 1>::new(SMatrix::identity(), SMatrix::identity());
/// let limits = StateLimitBarrier::new(SVector::from([-1.0, -10.0]), SVector::from([1.0, 10.0]));
/// // The barrier is a cost for any NU, so its `scaled` needs the dimensions spelled out.
/// let cost = tracking.plus(CostExt::<2, 1>::scaled(limits, 100.0));
/// let x = SVector::from([1.5_f64, 0.0]);
/// // ½·1.5² + 100 · ½ (1.5 − 1)²
/// assert!((cost.running(0, &x, &SVector::zeros()) - (1.125 + 12.5)).abs() < 1e-12);
/// ```
pub trait CostExt<const NX: usize, const NU: usize>: Cost<NX, NU> + Sized {
    /// `self + other`.
    fn plus<B: Cost<NX, NU>>(self, other: B) -> Sum<Self, B> {
        Sum { a: self, b: other }
    }
    /// `weight · self`.
    fn scaled(self, weight: f64) -> Scaled<Self> {
        Scaled { cost: self, weight }
    }
}

impl<const NX: usize, const NU: usize, C: Cost<NX, NU>> CostExt<NX, NU> for C {}

impl<const NX: usize, const NU: usize, A, B> Cost<NX, NU> for Sum<A, B>
where
    A: Cost<NX, NU>,
    B: Cost<NX, NU>,
{
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        self.a.running(k, x, u) + self.b.running(k, x, u)
    }
    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        self.a.terminal(k, x) + self.b.terminal(k, x)
    }
    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        self.a.running_derivatives(k, x, u, out);
        let mut other = CostDerivatives::default();
        self.b.running_derivatives(k, x, u, &mut other);
        out.add_scaled(1.0, &other);
    }
    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        self.a.terminal_derivatives(k, x, out);
        let mut other = TerminalDerivatives::default();
        self.b.terminal_derivatives(k, x, &mut other);
        out.add_scaled(1.0, &other);
    }
}

impl<const NX: usize, const NU: usize, C: Cost<NX, NU>> Cost<NX, NU> for Scaled<C> {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        self.cost.running(k, x, u) * self.weight
    }
    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        self.cost.terminal(k, x) * self.weight
    }
    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        let mut term = CostDerivatives::default();
        self.cost.running_derivatives(k, x, u, &mut term);
        *out = CostDerivatives::default();
        out.add_scaled(self.weight, &term);
    }
    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        let mut term = TerminalDerivatives::default();
        self.cost.terminal_derivatives(k, x, &mut term);
        *out = TerminalDerivatives::default();
        out.add_scaled(self.weight, &term);
    }
}
