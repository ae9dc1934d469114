//! Quadratic tracking of time-varying state and control references.

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::{lift, Scalar};

use crate::quadratic::bilinear;
use crate::{Cost, CostDerivatives, Reference, TerminalDerivatives};

/// l(k, x, u) = ½(x − x_ref(k))ᵀQ(x − x_ref(k)) + ½(u − u_ref(k))ᵀR(u − u_ref(k)),
/// l_T(k, x) = ½(x − x_ref(k))ᵀQ_T(x − x_ref(k)), with analytic derivatives.
///
/// The references are any [`Reference`]: a constant vector, a step, a sampled trajectory or a
/// closure, read at the absolute knot k the caller passes (see [`Cost`]): the terminal
/// reference of a horizon of T knots starting at knot s is x_ref(s + T).
///
/// ```
/// use sinew_costs::{Cost, StepReference, TrackingCost};
/// use sinew_dynamics::{SMatrix, SVector};
///
/// // Track a joint angle q (state 0) stepping from 0 to 0.5 rad at knot 10, effort weight 1e-3.
/// let q_ref = StepReference { before: SVector::from([0.0, 0.0]), after: SVector::from([0.5, 0.0]), step_knot: 10 };
/// let cost = TrackingCost::new(
///     SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([2.0, 0.0])),
///     q_ref,
///     SMatrix::<f64, 1, 1>::from_element(2e-3),
///     SVector::<f64, 1>::zeros(),
/// );
/// assert_eq!(cost.running(20, &SVector::from([0.0, 0.0]), &SVector::from([0.0])), 0.25);
/// assert_eq!(cost.running(5, &SVector::from([0.0, 0.0]), &SVector::from([0.0])), 0.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingCost<const NX: usize, const NU: usize, RX, RU> {
    /// State weight Q (symmetric).
    pub state_weight: SMatrix<f64, NX, NX>,
    /// State reference x_ref(k).
    pub state_reference: RX,
    /// Control weight R (symmetric).
    pub control_weight: SMatrix<f64, NU, NU>,
    /// Control reference u_ref(k).
    pub control_reference: RU,
    /// Terminal state weight Q_T (symmetric); defaults to Q.
    pub terminal_weight: SMatrix<f64, NX, NX>,
}

impl<const NX: usize, const NU: usize, RX, RU> TrackingCost<NX, NU, RX, RU>
where
    RX: Reference<NX>,
    RU: Reference<NU>,
{
    /// Tracking with terminal weight Q_T = Q.
    pub fn new(
        state_weight: SMatrix<f64, NX, NX>,
        state_reference: RX,
        control_weight: SMatrix<f64, NU, NU>,
        control_reference: RU,
    ) -> Self {
        Self {
            state_weight,
            state_reference,
            control_weight,
            control_reference,
            terminal_weight: state_weight,
        }
    }

    /// Sets the terminal weight Q_T.
    pub fn with_terminal_weight(mut self, terminal_weight: SMatrix<f64, NX, NX>) -> Self {
        self.terminal_weight = terminal_weight;
        self
    }
}

impl<const NX: usize, const NU: usize, RX, RU> Cost<NX, NU> for TrackingCost<NX, NU, RX, RU>
where
    RX: Reference<NX>,
    RU: Reference<NU>,
{
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        let dx = x - lift::<S, NX>(&self.state_reference.at(k));
        let du = u - lift::<S, NU>(&self.control_reference.at(k));
        (bilinear(&dx, &self.state_weight, &dx) + bilinear(&du, &self.control_weight, &du)) * 0.5
    }

    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        let dx = x - lift::<S, NX>(&self.state_reference.at(k));
        bilinear(&dx, &self.terminal_weight, &dx) * 0.5
    }

    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        let dx = x - self.state_reference.at(k);
        let du = u - self.control_reference.at(k);
        out.l_x = self.state_weight * dx;
        out.l_u = self.control_weight * du;
        out.value = 0.5 * (dx.dot(&out.l_x) + du.dot(&out.l_u));
        out.l_xx = self.state_weight;
        out.l_uu = self.control_weight;
        out.l_ux = SMatrix::zeros();
    }

    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        let dx = x - self.state_reference.at(k);
        out.l_x = self.terminal_weight * dx;
        out.value = 0.5 * dx.dot(&out.l_x);
        out.l_xx = self.terminal_weight;
    }
}
