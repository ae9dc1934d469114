//! Central finite differences of a [`Dynamics`], the independent truth that automatic
//! differentiation and analytic overrides are checked against.
//!
//! ```
//! use sinew_dynamics::{check, models::Unicycle, Dynamics, Linearization, SVector};
//!
//! let (x, u) = (SVector::from([0.3, -0.2, 0.7]), SVector::from([0.5, -1.0]));
//! let mut ad = Linearization::default();
//! Unicycle::default().linearize(&x, &u, &mut ad);
//! let fd = check::finite_difference_linearization(&Unicycle::default(), &x, &u, 1e-6);
//! assert!(check::max_relative_error(ad.f_x.as_slice(), fd.f_x.as_slice()) < 1e-8);
//! ```

use nalgebra::SVector;

use crate::{ContinuousDynamics, Dynamics, Linearization, SecondOrder};

/// f, f_x, f_u by central differences with step `h` (relative to max(1, |x_i|)).
pub fn finite_difference_linearization<D, const NX: usize, const NU: usize>(
    model: &D,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    h: f64,
) -> Linearization<NX, NU>
where
    D: Dynamics<NX, NU> + ?Sized,
{
    let mut out = Linearization {
        f: model.step(x, u),
        ..Default::default()
    };
    for j in 0..NX {
        let step = h * x[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += step;
        xm[j] -= step;
        let column = (model.step(&xp, u) - model.step(&xm, u)) / (2.0 * step);
        out.f_x.set_column(j, &column);
    }
    for j in 0..NU {
        let step = h * u[j].abs().max(1.0);
        let (mut up, mut um) = (*u, *u);
        up[j] += step;
        um[j] -= step;
        let column = (model.step(x, &up) - model.step(x, &um)) / (2.0 * step);
        out.f_u.set_column(j, &column);
    }
    out
}

/// The Hessian blocks of λᵀf by central differences of the (AD-free) finite-difference Jacobian.
pub fn finite_difference_second_order<D, const NX: usize, const NU: usize>(
    model: &D,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    lambda: &SVector<f64, NX>,
    h: f64,
) -> SecondOrder<NX, NU>
where
    D: Dynamics<NX, NU> + ?Sized,
{
    // Gradients of λᵀf by central differences of central differences (step h each).
    let gradient =
        |xe: &SVector<f64, NX>, ue: &SVector<f64, NU>| -> (SVector<f64, NX>, SVector<f64, NU>) {
            let lin: Linearization<NX, NU> = finite_difference_linearization(model, xe, ue, h);
            (lin.f_x.transpose() * lambda, lin.f_u.transpose() * lambda)
        };
    let mut out = SecondOrder::<NX, NU>::default();
    for j in 0..NX {
        let step = h * x[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += step;
        xm[j] -= step;
        let (gxp, gup) = gradient(&xp, u);
        let (gxm, gum) = gradient(&xm, u);
        out.xx.set_column(j, &((gxp - gxm) / (2.0 * step)));
        out.ux.set_column(j, &((gup - gum) / (2.0 * step)));
    }
    for j in 0..NU {
        let step = h * u[j].abs().max(1.0);
        let (mut up, mut um) = (*u, *u);
        up[j] += step;
        um[j] -= step;
        let (_, gup) = gradient(x, &up);
        let (_, gum) = gradient(x, &um);
        out.uu.set_column(j, &((gup - gum) / (2.0 * step)));
    }
    out
}

/// max_i |a_i − b_i| / max(1, |b_i|): a relative error that stays meaningful near zero.
///
/// A NaN in either slice, or slices of different lengths, give +∞, so that a check
/// `max_relative_error(..) < tol` fails (`f64::max` alone would silently drop a NaN).
pub fn max_relative_error(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let error = (x - y).abs() / y.abs().max(1.0);
            if error.is_nan() {
                f64::INFINITY
            } else {
                error
            }
        })
        .fold(0.0, f64::max)
}

/// The largest [`max_relative_error`] between a model's analytic
/// [`ContinuousDynamics::jacobian`] (ẋ, ∂ẋ/∂x, ∂ẋ/∂u) and forward-mode AD of its `derivative`
/// at (x, u), on the rows the model declares read off the state
/// ([`velocity_of`](ContinuousDynamics::velocity_of)) and on the entries it declares
/// structural zeros ([`jacobian_nonzeros`](ContinuousDynamics::jacobian_nonzeros)); `None`
/// when the model provides no analytic Jacobian there.
///
/// ```
/// use sinew_dynamics::{check, models::Pendulum, SVector};
///
/// // The pendulum has no analytic Jacobian: Discretized differentiates it by AD.
/// let (x, u) = (SVector::from([0.3, -0.2]), SVector::from([0.5]));
/// assert_eq!(check::continuous_jacobian_error(&Pendulum::default(), &x, &u), None);
/// ```
pub fn continuous_jacobian_error<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) -> Option<f64>
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    let mut analytic = Linearization::default();
    if !model.jacobian(x, u, &mut analytic) {
        return None;
    }
    let mut ad = Linearization::default();
    crate::continuous::rate_expansion_by_ad(model, x, u, &mut ad);
    let mut error = max_relative_error(analytic.f.as_slice(), ad.f.as_slice())
        .max(max_relative_error(
            analytic.f_x.as_slice(),
            ad.f_x.as_slice(),
        ))
        .max(max_relative_error(
            analytic.f_u.as_slice(),
            ad.f_u.as_slice(),
        ));
    // The entries the model says are structural zeros of ∂ẋ/∂x.
    let nonzeros = model.jacobian_nonzeros();
    for (i, row) in nonzeros.iter().enumerate() {
        for l in (0..NX).filter(|&l| !row[l]) {
            error = error.max(max_relative_error(&[0.0], &[ad.f_x[(i, l)]]));
        }
    }
    // The rates the model says are state components: ẋ_i = x_j, so row i of ∂ẋ/∂x is e_j.
    for i in 0..NX {
        if let Some(j) = model.velocity_of(i) {
            let mut row = vec![x[j]];
            row.extend((0..NX).map(|l| if l == j { 1.0 } else { 0.0 }));
            row.extend(std::iter::repeat_n(0.0, NU));
            let mut truth = vec![ad.f[i]];
            truth.extend(ad.f_x.row(i).iter());
            truth.extend(ad.f_u.row(i).iter());
            error = error.max(max_relative_error(&row, &truth));
        }
    }
    Some(error)
}
