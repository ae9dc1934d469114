//! Levenberg–Marquardt inside a box, on any residual function: Marquardt's scaling
//! D = diag(JᵀJ), Nielsen's damping update, steps projected onto the bounds
//! (docs/reference.md §5). The screw-cable fit and the generic fit of any
//! [`Parametric`](crate::model::Parametric) model both run this one implementation; they
//! differ only in their [`Stopping`] rules.

use nalgebra::{DMatrix, DVector};

/// When a step is small enough to stop at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum StepTolerance {
    /// ‖step‖ ≤ tolerance·(‖θ‖ + tolerance): for transformed parameters of order 1 (the
    /// screw-cable fit's logarithms, possibly unbounded).
    RelativeToParameters,
    /// ‖step‖ ≤ 1e-3·tolerance·‖upper − lower‖: for finite boxes of parameters in their
    /// own units.
    RelativeToBounds,
}

/// The stopping rules of a pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stopping {
    /// Iteration limit.
    pub(crate) max_iterations: usize,
    /// Relative tolerance on the step and on the cost decrease (–).
    pub(crate) tolerance: f64,
    /// How the step is compared with the tolerance.
    pub(crate) step: StepTolerance,
    /// Consecutive accepted steps that decrease the cost by less than `tolerance`·cost before
    /// the pass stops (1: the first one stops it).
    pub(crate) stalls: usize,
    /// The pass stops when the damping λ exceeds this (–; infinite: never).
    pub(crate) max_damping: f64,
}

/// Outcome of a pass.
pub(crate) struct LmPass {
    pub(crate) theta: DVector<f64>,
    pub(crate) cost: f64,
    pub(crate) iterations: usize,
    pub(crate) converged: bool,
}

/// Minimises ½‖r(θ)‖² with `lower ≤ θ ≤ upper` (infinite bounds allowed).
/// `residuals(θ, jacobian)` returns r (and fills J when asked) or an error where the model
/// cannot be evaluated: a trial step that fails is rejected, a failure at the start or at an
/// accepted point is returned.
pub(crate) fn levenberg_marquardt<E>(
    mut residuals: impl FnMut(&DVector<f64>, Option<&mut DMatrix<f64>>) -> Result<DVector<f64>, E>,
    mut theta: DVector<f64>,
    bounds: &[(f64, f64)],
    stopping: &Stopping,
) -> Result<LmPass, E> {
    let p = theta.len();
    for i in 0..p {
        theta[i] = theta[i].clamp(bounds[i].0, bounds[i].1);
    }
    let tolerance = stopping.tolerance;
    let box_scale: f64 = (0..p)
        .map(|i| (bounds[i].1 - bounds[i].0).abs().max(1e-12))
        .map(|w| w * w)
        .sum::<f64>()
        .sqrt();
    let mut jacobian = DMatrix::zeros(0, 0);
    let r = residuals(&theta, Some(&mut jacobian))?;
    let mut cost = 0.5 * r.norm_squared();
    let mut a = jacobian.tr_mul(&jacobian);
    let mut g = jacobian.tr_mul(&r);
    // With Marquardt's scaling the damping λ·diag(JᵀJ) is relative, so λ is dimensionless:
    // docs/reference.md §5's 1e-3·max diag(JᵀJ) is the start for D = I, and with D = diag(JᵀJ)
    // it would damp the first steps by that scale (≈ 1e3–1e6 here) until a dozen successes
    // bring it down, and stall fits that start near a minimum of some of their parameters.
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let mut stalls = 0;
    for iteration in 1..=stopping.max_iterations {
        let max_diag = a.diagonal().max().max(1e-300);
        let mut damped = a.clone();
        for i in 0..p {
            damped[(i, i)] += lambda * a[(i, i)].max(1e-12 * max_diag);
        }
        let Some(cholesky) = damped.cholesky() else {
            lambda *= nu;
            nu *= 2.0;
            continue;
        };
        let mut step = -cholesky.solve(&g);
        // Projected onto the box (a no-op without bounds).
        for i in 0..p {
            step[i] = (theta[i] + step[i]).clamp(bounds[i].0, bounds[i].1) - theta[i];
        }
        let small = match stopping.step {
            StepTolerance::RelativeToParameters => tolerance * (theta.norm() + tolerance),
            StepTolerance::RelativeToBounds => tolerance * 1e-3 * box_scale,
        };
        if step.norm() <= small {
            return Ok(LmPass {
                theta,
                cost,
                iterations: iteration,
                converged: true,
            });
        }
        let candidate = &theta + &step;
        // The Gauss–Newton model's decrease L(0) − L(h) = −gᵀh − ½hᵀAh (for the unprojected
        // step it equals Nielsen's ½hᵀ(λDh − g)).
        let predicted = -step.dot(&g) - 0.5 * step.dot(&(&a * &step));
        let new_cost = match residuals(&candidate, None) {
            Ok(r) => 0.5 * r.norm_squared(),
            Err(_) => f64::INFINITY,
        };
        let gain = (cost - new_cost) / predicted;
        // A projected step need not be a descent direction: accept only real decreases.
        if predicted > 0.0 && gain > 0.0 && new_cost < cost {
            let decrease = cost - new_cost;
            theta = candidate;
            let r = residuals(&theta, Some(&mut jacobian))?;
            cost = 0.5 * r.norm_squared();
            a = jacobian.tr_mul(&jacobian);
            g = jacobian.tr_mul(&r);
            lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
            nu = 2.0;
            if decrease <= tolerance * cost {
                stalls += 1;
                if stalls >= stopping.stalls.max(1) {
                    return Ok(LmPass {
                        theta,
                        cost,
                        iterations: iteration,
                        converged: true,
                    });
                }
            } else {
                stalls = 0;
            }
        } else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > stopping.max_damping {
                return Ok(LmPass {
                    theta,
                    cost,
                    iterations: iteration,
                    converged: true,
                });
            }
        }
    }
    Ok(LmPass {
        theta,
        cost,
        iterations: stopping.max_iterations,
        converged: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock's valley as residuals r = (10(y − x²), 1 − x): the minimum (1, 1) from the
    /// classic start (−1.2, 1), and a box that excludes it holds the estimate on its face.
    fn rosenbrock(
        theta: &DVector<f64>,
        jacobian: Option<&mut DMatrix<f64>>,
    ) -> Result<DVector<f64>, ()> {
        let (x, y) = (theta[0], theta[1]);
        if let Some(j) = jacobian {
            *j = DMatrix::from_row_slice(2, 2, &[-20.0 * x, 10.0, -1.0, 0.0]);
        }
        Ok(DVector::from_column_slice(&[10.0 * (y - x * x), 1.0 - x]))
    }

    const STOPPING: Stopping = Stopping {
        max_iterations: 200,
        tolerance: 1e-12,
        step: StepTolerance::RelativeToParameters,
        stalls: 1,
        max_damping: f64::INFINITY,
    };

    #[test]
    fn finds_the_minimum_of_rosenbrocks_valley() {
        let start = DVector::from_column_slice(&[-1.2, 1.0]);
        let unbounded = [(f64::NEG_INFINITY, f64::INFINITY); 2];
        let pass = levenberg_marquardt(rosenbrock, start, &unbounded, &STOPPING).unwrap();
        assert!((pass.theta[0] - 1.0).abs() < 1e-6 && (pass.theta[1] - 1.0).abs() < 1e-6);
        assert!(pass.converged);
    }

    #[test]
    fn a_box_that_excludes_the_minimum_holds_it_on_its_face() {
        // x ≤ 0.5: on the face the best y is x² = 0.25 (the first residual vanishes).
        let start = DVector::from_column_slice(&[0.0, 0.0]);
        let bounds = [(-2.0, 0.5), (-2.0, 2.0)];
        let stopping = Stopping {
            step: StepTolerance::RelativeToBounds,
            stalls: 3,
            max_damping: 1e12,
            ..STOPPING
        };
        let pass = levenberg_marquardt(rosenbrock, start, &bounds, &stopping).unwrap();
        assert!((pass.theta[0] - 0.5).abs() < 1e-9, "{}", pass.theta[0]);
        // A projected step is no active-set method: the coupling of x and y slows the last
        // digits on the face (0.2504 seen), within the generic fit's stopping rules.
        assert!((pass.theta[1] - 0.25).abs() < 1e-3, "{}", pass.theta[1]);
    }
}
