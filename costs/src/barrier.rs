//! Soft state limits.

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::Scalar;

use crate::{Cost, CostDerivatives, TerminalDerivatives};

/// A soft box on the state: l = ½ Σᵢ wᵢ [max(0, xᵢ − upperᵢ)² + max(0, lowerᵢ − xᵢ)²],
/// zero inside the box and quadratic outside (crocoddyl's `ActivationModelQuadraticBarrier`).
/// It applies at every running knot and, unless disabled, at the terminal knot.
///
/// The penalty is C¹ (its Hessian jumps at the limit), which Gauss–Newton DDP handles well.
/// Infinite limits switch a side off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateLimitBarrier<const NX: usize> {
    /// Lower limits (state units; −∞ for none).
    pub lower: SVector<f64, NX>,
    /// Upper limits (state units; +∞ for none).
    pub upper: SVector<f64, NX>,
    /// Weights wᵢ (cost per state unit²), 1 by default.
    pub weights: SVector<f64, NX>,
    /// Whether the barrier also applies to x_T (default true).
    pub terminal: bool,
}

impl<const NX: usize> StateLimitBarrier<NX> {
    /// A barrier with unit weights on `lower ≤ x ≤ upper`.
    pub fn new(lower: SVector<f64, NX>, upper: SVector<f64, NX>) -> Self {
        Self {
            lower,
            upper,
            weights: SVector::repeat(1.0),
            terminal: true,
        }
    }

    /// Sets per-component weights.
    pub fn with_weights(mut self, weights: SVector<f64, NX>) -> Self {
        self.weights = weights;
        self
    }

    fn penalty<S: Scalar>(&self, x: &SVector<S, NX>) -> S {
        let mut acc = S::from(0.0);
        for i in 0..NX {
            let excess = if x[i] > self.upper[i] {
                x[i] - self.upper[i]
            } else if x[i] < self.lower[i] {
                x[i] - self.lower[i]
            } else {
                continue;
            };
            acc += excess * excess * (0.5 * self.weights[i]);
        }
        acc
    }

    /// Value, gradient and (diagonal) Hessian of the penalty.
    fn derivatives(&self, x: &SVector<f64, NX>) -> (f64, SVector<f64, NX>, SMatrix<f64, NX, NX>) {
        let (mut value, mut grad, mut hess) = (0.0, SVector::zeros(), SMatrix::zeros());
        for i in 0..NX {
            let excess = if x[i] > self.upper[i] {
                x[i] - self.upper[i]
            } else if x[i] < self.lower[i] {
                x[i] - self.lower[i]
            } else {
                continue;
            };
            value += 0.5 * self.weights[i] * excess * excess;
            grad[i] = self.weights[i] * excess;
            hess[(i, i)] = self.weights[i];
        }
        (value, grad, hess)
    }
}

impl<const NX: usize, const NU: usize> Cost<NX, NU> for StateLimitBarrier<NX> {
    fn running<S: Scalar>(&self, _k: usize, x: &SVector<S, NX>, _u: &SVector<S, NU>) -> S {
        self.penalty(x)
    }

    fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, NX>) -> S {
        if self.terminal {
            self.penalty(x)
        } else {
            S::from(0.0)
        }
    }

    fn running_derivatives(
        &self,
        _k: usize,
        x: &SVector<f64, NX>,
        _u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        *out = CostDerivatives::default();
        (out.value, out.l_x, out.l_xx) = self.derivatives(x);
    }

    fn terminal_derivatives(
        &self,
        _k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        *out = TerminalDerivatives::default();
        if self.terminal {
            (out.value, out.l_x, out.l_xx) = self.derivatives(x);
        }
    }
}
