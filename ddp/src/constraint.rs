//! Path and terminal constraints g(x, u) ≤ 0 and h(x, u) = 0 (solved by the augmented
//! Lagrangian of `augmented.rs`).
//!
//! A constraint is an object-safe [`Constraint`]: a fixed number of rows, all of one
//! [`ConstraintKind`], evaluated and linearised into caller-owned slices (no allocation). Two
//! implementations ship: [`LinearRows`] (general linear state–input rows, and the built-in
//! spring-deflection, motor-speed and joint-range limits) and [`Nonlinear`], which wraps a
//! function written once for any [`Scalar`] and differentiates it by forward-mode AD.

use std::fmt::Debug;

use nalgebra::{Const, SVector, U1};
use sinew_dynamics::num_dual::DualSVec64;
use sinew_dynamics::{seed, Scalar};

/// Whether the rows of a constraint are inequalities or equalities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// g(x, u) ≤ 0, row by row.
    Inequality,
    /// h(x, u) = 0, row by row.
    Equality,
}

/// The knots a constraint applies at, for a horizon T (controls u_0 … u_{T−1}, states
/// x_0 … x_T).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knots {
    /// (x_k, u_k) for k = 0 … T−1: a control or mixed state–input constraint.
    Controls,
    /// x_k for k = 1 … T (x_0 is given, so it is not constrained): a state constraint. It is
    /// evaluated with u = 0 and must not depend on u.
    States,
    /// x_T only, evaluated with u = 0.
    Terminal,
}

impl Knots {
    /// True when the constraint applies at knot k of a horizon T (k = T is the terminal knot).
    #[inline]
    pub fn contains(self, k: usize, horizon: usize) -> bool {
        match self {
            Self::Controls => k < horizon,
            Self::States => k >= 1 && k <= horizon,
            Self::Terminal => k == horizon,
        }
    }

    /// True when the constraint reads u.
    #[inline]
    pub fn uses_control(self) -> bool {
        matches!(self, Self::Controls)
    }
}

/// A vector-valued constraint c(x, u) with [`rows`](Constraint::rows) rows, each c_i ≤ 0 or
/// c_i = 0 depending on [`kind`](Constraint::kind). Units are those of the constrained
/// quantity (e.g. rad for a deflection limit); the violation is reported in those units.
pub trait Constraint<const NX: usize, const NU: usize>: Debug + Send + Sync {
    /// Number of rows.
    fn rows(&self) -> usize;
    /// Inequality or equality.
    fn kind(&self) -> ConstraintKind;
    /// c(x, u) into `values` (length [`rows`](Constraint::rows)).
    fn evaluate(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>, values: &mut [f64]);
    /// c(x, u) and its Jacobian rows ∂c_i/∂x, ∂c_i/∂u (each slice has `rows` entries).
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        values: &mut [f64],
        d_x: &mut [SVector<f64, NX>],
        d_u: &mut [SVector<f64, NU>],
    );
}

/// Linear rows lower_i ≤ c_iᵀx + d_iᵀu ≤ upper_i (infinite limits drop a side). Each finite
/// side becomes one inequality row; lower = upper becomes one equality row.
///
/// ```
/// use sinew_ddp::{Constraint, LinearRows};
/// use sinew_dynamics::SVector;
///
/// // |θm/R − q| ≤ 1e-3 rad on the two-mass state [θm, ωm, q, q̇] with R = 96.1.
/// let deflection = LinearRows::<4, 1>::spring_deflection(0, 2, 96.1, 1e-3);
/// assert_eq!(deflection.rows(), 2);
/// let mut g = [0.0; 2];
/// deflection.evaluate(&SVector::from([0.2883, 0.0, 0.0, 0.0]), &SVector::zeros(), &mut g);
/// assert!((g[0] - 2e-3).abs() < 1e-12); // 3e-3 − 1e-3 above the limit
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LinearRows<const NX: usize, const NU: usize> {
    state: Vec<SVector<f64, NX>>,
    control: Vec<SVector<f64, NU>>,
    offset: Vec<f64>,
    kind: ConstraintKind,
}

impl<const NX: usize, const NU: usize> LinearRows<NX, NU> {
    fn empty(kind: ConstraintKind) -> Self {
        Self {
            state: Vec::new(),
            control: Vec::new(),
            offset: Vec::new(),
            kind,
        }
    }

    /// Inequalities lower ≤ cᵀx + dᵀu ≤ upper, one (c, d, lower, upper) per entry.
    pub fn inequalities(rows: &[(SVector<f64, NX>, SVector<f64, NU>, f64, f64)]) -> Self {
        let mut out = Self::empty(ConstraintKind::Inequality);
        for &(c, d, lower, upper) in rows {
            if upper.is_finite() {
                out.push(c, d, -upper);
            }
            if lower.is_finite() {
                out.push(-c, -d, lower);
            }
        }
        out
    }

    /// Equalities cᵀx + dᵀu = value, one (c, d, value) per entry.
    pub fn equalities(rows: &[(SVector<f64, NX>, SVector<f64, NU>, f64)]) -> Self {
        let mut out = Self::empty(ConstraintKind::Equality);
        for &(c, d, value) in rows {
            out.push(c, d, -value);
        }
        out
    }

    fn push(&mut self, c: SVector<f64, NX>, d: SVector<f64, NU>, offset: f64) {
        self.state.push(c);
        self.control.push(d);
        self.offset.push(offset);
    }

    /// lower ≤ x_index ≤ upper (state units), e.g. a joint range in rad.
    pub fn state_range(index: usize, lower: f64, upper: f64) -> Self {
        let c = SVector::from_fn(|i, _| if i == index { 1.0 } else { 0.0 });
        Self::inequalities(&[(c, SVector::zeros(), lower, upper)])
    }

    /// |x_index| ≤ limit, e.g. a motor speed limit in rad/s on ωm (index 1 of the two-mass
    /// state [θm, ωm, q, q̇]).
    pub fn state_magnitude(index: usize, limit: f64) -> Self {
        Self::state_range(index, -limit, limit)
    }

    /// Spring deflection |x_motor / ratio − x_joint| ≤ limit (rad, joint side): on the two-mass
    /// state [θm, ωm, q, q̇], motor = 0, joint = 2 and ratio = R (or N). A spring torque limit
    /// |τ_s| ≤ τ_max with τ_s = k·δ is the same row with limit τ_max / k.
    pub fn spring_deflection(motor: usize, joint: usize, ratio: f64, limit: f64) -> Self {
        let c = SVector::from_fn(|i, _| {
            if i == motor {
                1.0 / ratio
            } else if i == joint {
                -1.0
            } else {
                0.0
            }
        });
        Self::inequalities(&[(c, SVector::zeros(), -limit, limit)])
    }

    /// True when a row reads u (d ≠ 0).
    pub fn uses_control(&self) -> bool {
        self.control.iter().any(|d| d.iter().any(|v| *v != 0.0))
    }
}

impl<const NX: usize, const NU: usize> Constraint<NX, NU> for LinearRows<NX, NU> {
    fn rows(&self) -> usize {
        self.offset.len()
    }

    fn kind(&self) -> ConstraintKind {
        self.kind
    }

    fn evaluate(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>, values: &mut [f64]) {
        for (i, v) in values.iter_mut().enumerate() {
            *v = self.state[i].dot(x) + self.control[i].dot(u) + self.offset[i];
        }
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        values: &mut [f64],
        d_x: &mut [SVector<f64, NX>],
        d_u: &mut [SVector<f64, NU>],
    ) {
        self.evaluate(x, u, values);
        d_x.copy_from_slice(&self.state);
        d_u.copy_from_slice(&self.control);
    }
}

/// A nonlinear constraint function with NC rows, written once for any [`Scalar`] so that its
/// Jacobian comes from forward-mode AD (wrap it in [`Nonlinear`]).
pub trait ConstraintFunction<const NX: usize, const NU: usize, const NC: usize>:
    Debug + Send + Sync
{
    /// c(x, u).
    fn value<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NC>;
}

/// A [`ConstraintFunction`] as a [`Constraint`] of the given kind, differentiated by num-dual
/// (two passes: x, then u; no allocation).
///
/// ```
/// use sinew_ddp::{Constraint, ConstraintFunction, ConstraintKind, Nonlinear};
/// use sinew_dynamics::{Scalar, SVector};
///
/// /// Stay outside a unit disc around the origin: 1 − px² − py² ≤ 0.
/// #[derive(Debug)]
/// struct OutsideDisc;
/// impl ConstraintFunction<2, 1, 1> for OutsideDisc {
///     fn value<S: Scalar>(&self, x: &SVector<S, 2>, _u: &SVector<S, 1>) -> SVector<S, 1> {
///         SVector::from([-(x[0] * x[0]) - x[1] * x[1] + 1.0])
///     }
/// }
/// let c = Nonlinear::new(OutsideDisc, ConstraintKind::Inequality);
/// let (mut g, mut gx, mut gu) = ([0.0], [SVector::zeros()], [SVector::zeros()]);
/// c.linearize(&SVector::from([0.5, 0.0]), &SVector::zeros(), &mut g, &mut gx, &mut gu);
/// assert_eq!(g[0], 0.75);
/// assert_eq!(gx[0][0], -1.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Nonlinear<F, const NC: usize> {
    function: F,
    kind: ConstraintKind,
}

impl<F, const NC: usize> Nonlinear<F, NC> {
    /// Wraps `function` with rows of `kind`.
    pub fn new(function: F, kind: ConstraintKind) -> Self {
        Self { function, kind }
    }
}

impl<F, const NX: usize, const NU: usize, const NC: usize> Constraint<NX, NU> for Nonlinear<F, NC>
where
    F: ConstraintFunction<NX, NU, NC>,
{
    fn rows(&self) -> usize {
        NC
    }

    fn kind(&self) -> ConstraintKind {
        self.kind
    }

    fn evaluate(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>, values: &mut [f64]) {
        let c = self.function.value(x, u);
        values.copy_from_slice(c.as_slice());
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        values: &mut [f64],
        d_x: &mut [SVector<f64, NX>],
        d_u: &mut [SVector<f64, NU>],
    ) {
        let cx = self
            .function
            .value(&seed::dual(x), &u.map(DualSVec64::<NX>::from_re));
        for (i, ci) in cx.iter().enumerate() {
            values[i] = ci.re;
            d_x[i] = ci.eps.unwrap_generic(Const::<NX>, U1);
        }
        let cu = self
            .function
            .value(&x.map(DualSVec64::<NU>::from_re), &seed::dual(u));
        for (i, ci) in cu.iter().enumerate() {
            d_u[i] = ci.eps.unwrap_generic(Const::<NU>, U1);
        }
    }
}
