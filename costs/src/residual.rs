//! Weighted-residual costs with Gauss–Newton Hessians.

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::DualSVec64;
use sinew_dynamics::seed::dual as seeded;
use sinew_dynamics::Scalar;

use crate::quadratic::dot;
use crate::{Cost, CostDerivatives, TerminalDerivatives};

/// A residual vector r ∈ ℝ^NR whose weighted square is a cost (see [`ResidualCost`]).
pub trait Residual<const NX: usize, const NU: usize, const NR: usize> {
    /// The running residual r(k, x, u) at absolute knot k.
    fn running<S: Scalar>(
        &self,
        k: usize,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
    ) -> SVector<S, NR>;
    /// The terminal residual r_T(k, x) at absolute knot k (rows that do not apply should be
    /// zero or weighted zero).
    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> SVector<S, NR>;
}

/// l = ½ Σᵢ wᵢ rᵢ(k, x, u)², l_T = ½ Σᵢ w_T,ᵢ r_T,ᵢ(x)².
///
/// Derivatives are Gauss–Newton: l_x = r_xᵀWr, l_xx = r_xᵀWr_x (the residual curvature is
/// dropped, which keeps the Hessian positive semi-definite). The residual Jacobians come by AD.
///
/// ```
/// use sinew_costs::{Cost, CostDerivatives, Residual, ResidualCost, Scalar};
/// use sinew_dynamics::SVector;
///
/// /// r = [sin x₀ − 0.5, u₀].
/// struct Reach;
/// impl Residual<1, 1, 2> for Reach {
///     fn running<S: Scalar>(&self, _k: usize, x: &SVector<S, 1>, u: &SVector<S, 1>) -> SVector<S, 2> {
///         SVector::from([x[0].sin() - 0.5, u[0]])
///     }
///     fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, 1>) -> SVector<S, 2> {
///         SVector::from([x[0].sin() - 0.5, S::from(0.0)])
///     }
/// }
/// let cost = ResidualCost::new(Reach, SVector::from([1.0, 0.1]), SVector::from([10.0, 0.0]));
/// let mut d = CostDerivatives::default();
/// cost.running_derivatives(0, &SVector::from([0.0]), &SVector::from([1.0]), &mut d);
/// assert!((d.value - (0.125 + 0.05)).abs() < 1e-15);
/// assert!((d.l_xx[(0, 0)] - 1.0).abs() < 1e-15); // Gauss–Newton: cos²(0)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualCost<R, const NR: usize> {
    /// The residual.
    pub residual: R,
    /// Running weights wᵢ (≥ 0).
    pub weights: SVector<f64, NR>,
    /// Terminal weights w_T,ᵢ (≥ 0).
    pub terminal_weights: SVector<f64, NR>,
}

impl<R, const NR: usize> ResidualCost<R, NR> {
    /// A residual cost with running and terminal weights.
    pub fn new(residual: R, weights: SVector<f64, NR>, terminal_weights: SVector<f64, NR>) -> Self {
        Self {
            residual,
            weights,
            terminal_weights,
        }
    }
}

fn weighted_square<S: Scalar, const NR: usize>(r: &SVector<S, NR>, w: &SVector<f64, NR>) -> S {
    dot(&r.component_mul(r), w) * 0.5
}

fn jacobian_rows<const NR: usize, const N: usize>(
    r: &SVector<DualSVec64<N>, NR>,
) -> (SVector<f64, NR>, SMatrix<f64, NR, N>) {
    let mut value = SVector::<f64, NR>::zeros();
    let mut jac = SMatrix::<f64, NR, N>::zeros();
    for i in 0..NR {
        value[i] = r[i].re;
        let row = r[i].eps.unwrap_generic(Const::<N>, U1);
        jac.row_mut(i).copy_from(&row.transpose());
    }
    (value, jac)
}

impl<R, const NX: usize, const NU: usize, const NR: usize> Cost<NX, NU> for ResidualCost<R, NR>
where
    R: Residual<NX, NU, NR>,
{
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        weighted_square(&self.residual.running(k, x, u), &self.weights)
    }

    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        weighted_square(&self.residual.terminal(k, x), &self.terminal_weights)
    }

    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        let (r, r_x) = jacobian_rows(&self.residual.running(
            k,
            &seeded(x),
            &u.map(DualSVec64::<NX>::from_re),
        ));
        let (_, r_u) = jacobian_rows(&self.residual.running(
            k,
            &x.map(DualSVec64::<NU>::from_re),
            &seeded(u),
        ));
        let wr = r.component_mul(&self.weights);
        let w = SMatrix::<f64, NR, NR>::from_diagonal(&self.weights);
        out.value = 0.5 * r.dot(&wr);
        out.l_x = r_x.transpose() * wr;
        out.l_u = r_u.transpose() * wr;
        out.l_xx = r_x.transpose() * w * r_x;
        out.l_uu = r_u.transpose() * w * r_u;
        out.l_ux = r_u.transpose() * w * r_x;
    }

    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        let rt = <R as Residual<NX, NU, NR>>::terminal(&self.residual, k, &seeded(x));
        let (r, r_x) = jacobian_rows(&rt);
        let wr = r.component_mul(&self.terminal_weights);
        let w = SMatrix::<f64, NR, NR>::from_diagonal(&self.terminal_weights);
        out.value = 0.5 * r.dot(&wr);
        out.l_x = r_x.transpose() * wr;
        out.l_xx = r_x.transpose() * w * r_x;
    }
}
