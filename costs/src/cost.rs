//! The cost trait, its derivative blocks and the trait's forward-mode AD defaults.

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::Dual2SVec64;
use sinew_dynamics::seed::{cross_u, cross_x, dual2 as seeded_dual2};
use sinew_dynamics::Scalar;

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
/// J = Σ_{k=0}^{T−1} l(s + k, x_k, u_k) + l_T(s + T, x_T), where s is the problem's start
/// knot. No dt factor is applied: put it in the weights.
///
/// **Knots are absolute.** The caller (the solver, through `Problem::start_knot`) passes the
/// absolute knot each term is evaluated at: knot k of a horizon that starts at knot s is
/// evaluated at s + k, the terminal state at s + T. A cost reads its time-varying references
/// at the knot it is given and holds no time origin of its own, so the same cost, owned,
/// borrowed (`&C`), shared or wrapped in a [`Sum`](crate::Sum), shifts with a receding horizon
/// without being told. A time-invariant cost ignores `k`.
///
/// Implement [`running`](Cost::running) and [`terminal`](Cost::terminal) generic over the
/// scalar; the derivative methods default to forward-mode AD and may be overridden.
///
/// ```
/// use sinew_costs::{Cost, Scalar};
/// use sinew_dynamics::SVector;
///
/// /// Track x₀ = 0.01·k (a ramp, one unit per 100 knots) with effort 0.1 u².
/// struct Ramp;
/// impl Cost<1, 1> for Ramp {
///     fn running<S: Scalar>(&self, k: usize, x: &SVector<S, 1>, u: &SVector<S, 1>) -> S {
///         let e = x[0] - 0.01 * k as f64;
///         e * e + u[0] * u[0] * 0.1
///     }
///     fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, 1>) -> S {
///         let e = x[0] - 0.01 * k as f64;
///         e * e * 10.0
///     }
/// }
/// // Knot 50 of the reference, whichever horizon knot that is: a borrow reads the same.
/// let x = SVector::from([0.5]);
/// assert_eq!(Ramp.running(50, &x, &SVector::zeros()), 0.0);
/// assert_eq!((&Ramp).terminal(40, &x), Ramp.terminal(40, &x));
/// ```
pub trait Cost<const NX: usize, const NU: usize> {
    /// Running cost l(k, x, u) at absolute knot k.
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S;

    /// Terminal cost l_T(k, x) of the final state, at absolute knot k (the horizon's start
    /// knot + T).
    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S;

    /// Value, gradient and Hessian of the running cost at absolute knot k. Default: three AD
    /// passes.
    ///
    /// `value` must be [`running`](Cost::running)`(k, x, u)` (up to rounding): solvers take it
    /// as the running cost when they linearise along a rollout.
    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        autodiff_running(self, k, x, u, out);
    }

    /// Value, gradient and Hessian of the terminal cost at absolute knot k. Default: one AD
    /// pass. `value` must be [`terminal`](Cost::terminal)`(k, x)` (up to rounding), which
    /// solvers take it for.
    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        autodiff_terminal(self, k, x, out);
    }
}

/// The default [`Cost::running_derivatives`]: x and u in separate passes (stable Rust cannot
/// size a dual by NX + NU), forward over forward for the cross term.
fn autodiff_running<C, const NX: usize, const NU: usize>(
    cost: &C,
    k: usize,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    out: &mut CostDerivatives<NX, NU>,
) where
    C: Cost<NX, NU> + ?Sized,
{
    let lx = cost.running(k, &seeded_dual2(x), &u.map(Dual2SVec64::<NX>::from_re));
    out.value = lx.re;
    out.l_x = lx.v1.unwrap_generic(U1, Const::<NX>).transpose();
    out.l_xx = lx.v2.unwrap_generic(Const::<NX>, Const::<NX>);

    let lu = cost.running(k, &x.map(Dual2SVec64::<NU>::from_re), &seeded_dual2(u));
    out.l_u = lu.v1.unwrap_generic(U1, Const::<NU>).transpose();
    out.l_uu = lu.v2.unwrap_generic(Const::<NU>, Const::<NU>);

    // Cross term forward over forward: inner dual ∂/∂x, outer ∂/∂u_j (one pass per control).
    let xh = cross_x(x);
    for j in 0..NU {
        let uh = cross_u::<NX, NU>(u, j);
        let row = cost
            .running(k, &xh, &uh)
            .eps
            .eps
            .unwrap_generic(Const::<NX>, U1);
        out.l_ux.row_mut(j).copy_from(&row.transpose());
    }
}

/// The default [`Cost::terminal_derivatives`]: one pass.
fn autodiff_terminal<C, const NX: usize, const NU: usize>(
    cost: &C,
    k: usize,
    x: &SVector<f64, NX>,
    out: &mut TerminalDerivatives<NX>,
) where
    C: Cost<NX, NU> + ?Sized,
{
    let lt = cost.terminal(k, &seeded_dual2(x));
    out.value = lt.re;
    out.l_x = lt.v1.unwrap_generic(U1, Const::<NX>).transpose();
    out.l_xx = lt.v2.unwrap_generic(Const::<NX>, Const::<NX>);
}

/// A borrowed, boxed or shared cost is the cost: it reads the knots it is given, so it shifts
/// with a receding horizon exactly as the owned one does.
macro_rules! forward_cost {
    ($($pointer:ty),*) => {$(
        impl<const NX: usize, const NU: usize, C: Cost<NX, NU> + ?Sized> Cost<NX, NU> for $pointer {
            fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
                (**self).running(k, x, u)
            }
            fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
                (**self).terminal(k, x)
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
            fn terminal_derivatives(
                &self,
                k: usize,
                x: &SVector<f64, NX>,
                out: &mut TerminalDerivatives<NX>,
            ) {
                (**self).terminal_derivatives(k, x, out)
            }
        }
    )*};
}

forward_cost!(&C, Box<C>, std::rc::Rc<C>, std::sync::Arc<C>);
