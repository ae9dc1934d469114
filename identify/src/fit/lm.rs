//! Levenberg–Marquardt on the transformed parameters, optionally inside a box (projected
//! steps).

use nalgebra::{DMatrix, DVector};

use super::options::{FitError, FitOptions};
use crate::problem::Problem;
use crate::windows::WindowSet;

/// Outcome of one Levenberg–Marquardt pass.
pub(super) struct Pass {
    pub(super) phi: DVector<f64>,
    pub(super) iterations: usize,
    pub(super) converged: bool,
}

/// Levenberg–Marquardt with Marquardt's scaling D = diag(JᵀJ) and Nielsen's damping update
/// (docs/reference.md §5).
pub(super) fn levenberg_marquardt(
    problem: &Problem<'_>,
    mut phi: DVector<f64>,
    bounds: &[(f64, f64)],
    options: &FitOptions,
) -> Result<Pass, FitError> {
    let p = phi.len();
    let mut jacobian = DMatrix::zeros(0, 0);
    let mut r = problem
        .residuals(&phi, WindowSet::Training, Some(&mut jacobian))
        .ok_or_else(|| FitError::Diverged {
            t: problem.log.t[0],
            what: "the start of a Levenberg–Marquardt pass diverges or has non-finite \
                   sensitivities on the training windows"
                .into(),
        })?;
    let mut cost = 0.5 * r.norm_squared();
    let mut a = jacobian.tr_mul(&jacobian);
    let mut g = jacobian.tr_mul(&r);
    // With Marquardt's scaling the damping λ·diag(JᵀJ) is relative, so λ is dimensionless:
    // docs/reference.md §5's 1e-3·max diag(JᵀJ) is the start for D = I, and with D = diag(JᵀJ) it
    // damps the first steps by that scale (≈ 1e3–1e6 here) until a dozen successes bring
    // it down, and stalls fits that start near a minimum of some of their parameters.
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    for iteration in 1..=options.max_iterations {
        let scaling = DVector::from_fn(p, |i, _| a[(i, i)].max(1e-12 * a.diagonal().max()));
        let mut damped = a.clone();
        for i in 0..p {
            damped[(i, i)] += lambda * scaling[i];
        }
        let Some(cholesky) = damped.cholesky() else {
            lambda *= nu;
            nu *= 2.0;
            continue;
        };
        let mut step = -cholesky.solve(&g);
        // Projected onto the box (a no-op without bounds).
        for i in 0..p {
            step[i] = (phi[i] + step[i]).clamp(bounds[i].0, bounds[i].1) - phi[i];
        }
        if step.norm() <= options.tolerance * (phi.norm() + options.tolerance) {
            return Ok(Pass {
                phi,
                iterations: iteration,
                converged: true,
            });
        }
        let candidate = &phi + &step;
        // The Gauss–Newton model's decrease L(0) − L(h) = −gᵀh − ½hᵀAh (for the unprojected
        // step it equals Nielsen's ½hᵀ(λDh − g)).
        let predicted = -step.dot(&g) - 0.5 * step.dot(&(&a * &step));
        let trial = problem.residuals(&candidate, WindowSet::Training, None);
        let new_cost = trial
            .as_ref()
            .map_or(f64::INFINITY, |r| 0.5 * r.norm_squared());
        let gain = (cost - new_cost) / predicted;
        // A projected step need not be a descent direction: accept only real decreases.
        if predicted > 0.0 && gain > 0.0 && new_cost < cost {
            let decrease = cost - new_cost;
            phi = candidate;
            r = problem
                .residuals(&phi, WindowSet::Training, Some(&mut jacobian))
                .ok_or_else(|| FitError::Diverged {
                    t: problem.log.t[0],
                    what: "an accepted Levenberg–Marquardt step has non-finite sensitivities \
                           on the training windows"
                        .into(),
                })?;
            cost = 0.5 * r.norm_squared();
            a = jacobian.tr_mul(&jacobian);
            g = jacobian.tr_mul(&r);
            lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
            nu = 2.0;
            if decrease <= options.tolerance * cost {
                return Ok(Pass {
                    phi,
                    iterations: iteration,
                    converged: true,
                });
            }
        } else {
            lambda *= nu;
            nu *= 2.0;
        }
    }
    Ok(Pass {
        phi,
        iterations: options.max_iterations,
        converged: false,
    })
}
