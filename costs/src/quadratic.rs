//! The general quadratic cost with cross and linear terms.

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::Scalar;

use crate::{Cost, CostDerivatives, TerminalDerivatives};

/// l(x, u) = ½xᵀQx + ½uᵀRu + xᵀNu + qᵀx + rᵀu,  l_T(x) = ½xᵀQ_T x + q_Tᵀx,
/// with analytic derivatives. This is crocoddyl's `ActionModelLQR` cost.
///
/// ```
/// use sinew_costs::{Cost, QuadraticCost};
/// use sinew_dynamics::{SMatrix, SVector};
///
/// // crocoddyl's unicycle: ½‖10·x‖² + ½‖u‖², terminal ½‖10·x‖².
/// let cost = QuadraticCost::<3, 2>::new(SMatrix::identity() * 100.0, SMatrix::identity())
///     .with_terminal(SMatrix::identity() * 100.0, SVector::zeros());
/// let l = cost.running(0, &SVector::from([1.0, 0.0, 0.0]), &SVector::from([0.0, 2.0]));
/// assert_eq!(l, 52.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadraticCost<const NX: usize, const NU: usize> {
    /// State weight Q (symmetric).
    pub q_xx: SMatrix<f64, NX, NX>,
    /// Control weight R (symmetric).
    pub r_uu: SMatrix<f64, NU, NU>,
    /// Cross weight N (NX × NU).
    pub n_xu: SMatrix<f64, NX, NU>,
    /// Linear state term q.
    pub q_x: SVector<f64, NX>,
    /// Linear control term r.
    pub r_u: SVector<f64, NU>,
    /// Terminal state weight Q_T (symmetric).
    pub terminal_q_xx: SMatrix<f64, NX, NX>,
    /// Terminal linear term q_T.
    pub terminal_q_x: SVector<f64, NX>,
}

impl<const NX: usize, const NU: usize> QuadraticCost<NX, NU> {
    /// ½xᵀQx + ½uᵀRu, no cross, linear or terminal terms.
    pub fn new(q_xx: SMatrix<f64, NX, NX>, r_uu: SMatrix<f64, NU, NU>) -> Self {
        Self {
            q_xx,
            r_uu,
            n_xu: SMatrix::zeros(),
            q_x: SVector::zeros(),
            r_u: SVector::zeros(),
            terminal_q_xx: SMatrix::zeros(),
            terminal_q_x: SVector::zeros(),
        }
    }

    /// Sets the cross term N.
    pub fn with_cross(mut self, n_xu: SMatrix<f64, NX, NU>) -> Self {
        self.n_xu = n_xu;
        self
    }

    /// Sets the linear terms q, r.
    pub fn with_linear(mut self, q_x: SVector<f64, NX>, r_u: SVector<f64, NU>) -> Self {
        self.q_x = q_x;
        self.r_u = r_u;
        self
    }

    /// Sets the terminal cost ½xᵀQ_T x + q_Tᵀx.
    pub fn with_terminal(mut self, q_xx: SMatrix<f64, NX, NX>, q_x: SVector<f64, NX>) -> Self {
        self.terminal_q_xx = q_xx;
        self.terminal_q_x = q_x;
        self
    }
}

/// ½ aᵀ M b for matrices of f64 and vectors of any scalar.
#[inline]
pub(crate) fn bilinear<S: Scalar, const R: usize, const C: usize>(
    a: &SVector<S, R>,
    m: &SMatrix<f64, R, C>,
    b: &SVector<S, C>,
) -> S {
    let mut acc = S::from(0.0);
    for i in 0..R {
        let mut row = S::from(0.0);
        for j in 0..C {
            row += b[j] * m[(i, j)];
        }
        acc += a[i] * row;
    }
    acc
}

#[inline]
pub(crate) fn dot<S: Scalar, const N: usize>(a: &SVector<S, N>, w: &SVector<f64, N>) -> S {
    let mut acc = S::from(0.0);
    for i in 0..N {
        acc += a[i] * w[i];
    }
    acc
}

impl<const NX: usize, const NU: usize> Cost<NX, NU> for QuadraticCost<NX, NU> {
    fn running<S: Scalar>(&self, _k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        (bilinear(x, &self.q_xx, x) + bilinear(u, &self.r_uu, u)) * 0.5
            + bilinear(x, &self.n_xu, u)
            + dot(x, &self.q_x)
            + dot(u, &self.r_u)
    }

    fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, NX>) -> S {
        bilinear(x, &self.terminal_q_xx, x) * 0.5 + dot(x, &self.terminal_q_x)
    }

    fn running_derivatives(
        &self,
        _k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        let qx = self.q_xx * x;
        let ru = self.r_uu * u;
        let nu = self.n_xu * u;
        out.value =
            0.5 * (x.dot(&qx) + u.dot(&ru)) + x.dot(&nu) + self.q_x.dot(x) + self.r_u.dot(u);
        out.l_x = qx + nu + self.q_x;
        out.l_u = ru + self.n_xu.transpose() * x + self.r_u;
        out.l_xx = self.q_xx;
        out.l_uu = self.r_uu;
        out.l_ux = self.n_xu.transpose();
    }

    fn terminal_derivatives(
        &self,
        _k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        let qx = self.terminal_q_xx * x;
        out.value = 0.5 * x.dot(&qx) + self.terminal_q_x.dot(x);
        out.l_x = qx + self.terminal_q_x;
        out.l_xx = self.terminal_q_xx;
    }
}
