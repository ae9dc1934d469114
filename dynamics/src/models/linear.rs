use nalgebra::{SMatrix, SVector};

use crate::{Dynamics, Linearization, Scalar, SecondOrder};

/// Linear discrete-time dynamics x⁺ = A x + B u + c.
///
/// Derivatives are analytic (f_x = A, f_u = B, no second-order terms), so this model is also
/// the reference the AD defaults are tested against.
///
/// ```
/// use sinew_dynamics::{models::LinearDynamics, Dynamics, SMatrix, SVector};
///
/// // crocoddyl's ActionModelLQR(4, 1) defaults: A = I, B = [1 0 0 0]ᵀ, c = 0.
/// let lqr = LinearDynamics::<4, 1>::new(SMatrix::identity(), SMatrix::identity(), SVector::zeros());
/// let x1 = lqr.step(&SVector::from([1.0, 2.0, 3.0, 4.0]), &SVector::from([0.5]));
/// assert_eq!(x1, SVector::from([1.5, 2.0, 3.0, 4.0]));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearDynamics<const NX: usize, const NU: usize> {
    /// State matrix A (NX × NX).
    pub a: SMatrix<f64, NX, NX>,
    /// Input matrix B (NX × NU).
    pub b: SMatrix<f64, NX, NU>,
    /// Constant drift c (NX).
    pub c: SVector<f64, NX>,
}

impl<const NX: usize, const NU: usize> LinearDynamics<NX, NU> {
    /// x⁺ = A x + B u + c.
    pub fn new(a: SMatrix<f64, NX, NX>, b: SMatrix<f64, NX, NU>, c: SVector<f64, NX>) -> Self {
        Self { a, b, c }
    }
}

impl<const NX: usize, const NU: usize> Dynamics<NX, NU> for LinearDynamics<NX, NU> {
    #[inline]
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        SVector::from_fn(|i, _| {
            let mut acc = S::from(self.c[i]);
            for j in 0..NX {
                acc += x[j] * self.a[(i, j)];
            }
            for j in 0..NU {
                acc += u[j] * self.b[(i, j)];
            }
            acc
        })
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        // The step's own arithmetic: solvers use f as the next state of their rollouts.
        out.f = self.step(x, u);
        out.f_x = self.a;
        out.f_u = self.b;
    }

    fn contract_second_order(
        &self,
        _x: &SVector<f64, NX>,
        _u: &SVector<f64, NU>,
        _lambda: &SVector<f64, NX>,
        out: &mut SecondOrder<NX, NU>,
    ) {
        *out = SecondOrder::default();
    }
}
