//! Levenberg–Marquardt inside a box, on any residual function: Marquardt's scaling
//! D = diag(JᵀJ), Nielsen's damping update, steps projected onto the bounds (the same scheme
//! as the screw-cable fit, written against a closure instead of that fit's problem type).

use nalgebra::{DMatrix, DVector};

/// Outcome of a pass.
pub(crate) struct LmPass {
    pub(crate) theta: DVector<f64>,
    pub(crate) cost: f64,
    pub(crate) iterations: usize,
    pub(crate) converged: bool,
}

/// Minimises ½‖r(θ)‖² with `lower ≤ θ ≤ upper`. `residuals(θ, jacobian)` returns r (and
/// fills J when asked) or `None` where the model cannot be evaluated (a rejected step).
pub(crate) fn levenberg_marquardt<E>(
    mut residuals: impl FnMut(&DVector<f64>, Option<&mut DMatrix<f64>>) -> Result<DVector<f64>, E>,
    mut theta: DVector<f64>,
    bounds: &[(f64, f64)],
    max_iterations: usize,
    tolerance: f64,
) -> Result<LmPass, E> {
    let p = theta.len();
    for i in 0..p {
        theta[i] = theta[i].clamp(bounds[i].0, bounds[i].1);
    }
    let mut jacobian = DMatrix::zeros(0, 0);
    let r = residuals(&theta, Some(&mut jacobian))?;
    let mut cost = 0.5 * r.norm_squared();
    let mut a = jacobian.tr_mul(&jacobian);
    let mut g = jacobian.tr_mul(&r);
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let mut stalls = 0;
    for iteration in 1..=max_iterations {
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
        for i in 0..p {
            step[i] = (theta[i] + step[i]).clamp(bounds[i].0, bounds[i].1) - theta[i];
        }
        let scale: f64 = (0..p)
            .map(|i| (bounds[i].1 - bounds[i].0).abs().max(1e-12))
            .map(|w| w * w)
            .sum::<f64>()
            .sqrt();
        if step.norm() <= tolerance * 1e-3 * scale {
            return Ok(LmPass {
                theta,
                cost,
                iterations: iteration,
                converged: true,
            });
        }
        let candidate = &theta + &step;
        let predicted = -step.dot(&g) - 0.5 * step.dot(&(&a * &step));
        let new_cost = match residuals(&candidate, None) {
            Ok(r) => 0.5 * r.norm_squared(),
            Err(_) => f64::INFINITY,
        };
        let gain = (cost - new_cost) / predicted;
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
                if stalls >= 3 {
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
            if lambda > 1e12 {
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
        iterations: max_iterations,
        converged: false,
    })
}
