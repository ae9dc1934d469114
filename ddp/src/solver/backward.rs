//! The backward pass: the paper's eq. (9)–(17) with Tassa's control-limited step (ICRA 2014).

use nalgebra::{Cholesky, SMatrix, SVector};
use sinew_costs::Cost;
use sinew_dynamics::{Dynamics, SecondOrder};

use super::expansion::{expand, value_update, QExpansion};
use super::state::Solver;
use crate::error::non_finite;
use crate::{solve_box_qp, ControlBounds, Mode, Quantity, RegularizationKind, SolveError, Status};

/// The outcome of one backward pass.
pub(super) enum BackwardPass<const NX: usize> {
    /// The policy is in the solver's work buffers; the expected reduction is
    /// −α·(expected[0] + α·expected[1]) for a step α, and the gradient norm is the largest
    /// feedforward over the knots relative to |u| + 1.
    Done {
        expected: [f64; 2],
        gradient_norm: f64,
        value: KnotZeroValue<NX>,
    },
    /// Q_uu not positive definite, or the stage QP failed, at this knot.
    Failed,
}

/// The value model at knot 0 that a carried tick measures its gap x0 − x̄_0 with.
#[derive(Clone, Copy)]
pub(super) struct KnotZeroValue<const NX: usize> {
    /// V_x under the policy with its full step (the backward pass's).
    pub(super) v_x: SVector<f64, NX>,
    /// V_xx (the same for every step length).
    pub(super) v_xx: SMatrix<f64, NX, NX>,
    /// The gradient of the cost of the policy's rollout at step length 0, δu = K·δx, about
    /// the held trajectory: l_x + Kᵀl_u + (f_x + f_u K)ᵀ·(the next knot's), from l_T,x. Taken
    /// only while a gap is open (zero otherwise).
    pub(super) hold_v_x: SVector<f64, NX>,
}

impl<const NX: usize> KnotZeroValue<NX> {
    /// All zeros: no backward pass to report.
    pub(super) fn zeros() -> Self {
        Self {
            v_x: SVector::zeros(),
            v_xx: SMatrix::zeros(),
            hold_v_x: SVector::zeros(),
        }
    }
}

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// One backward pass about the current trajectory with the current λ: the policy k, K into
    /// `feedforward_work` and `gains_work`.
    pub(super) fn backward_pass(&mut self) -> Result<BackwardPass<NX>, SolveError> {
        let t = self.problem.horizon;
        let lambda = self.lambda;
        let full_ddp = self.options.mode == Mode::FullDdp;
        let bounded = self.problem.bounds.is_active();
        let mut v_x = self.terminal_derivatives.l_x;
        let mut v_xx = self.terminal_derivatives.l_xx;
        let gap = self.initial_gap.is_some();
        let mut hold_v_x = if gap { v_x } else { SVector::zeros() };
        let mut expected = [0.0; 2];
        let mut gradient_norm = 0.0;
        let mut second_order = SecondOrder::<NX, NU>::default();

        for k in (0..t).rev() {
            let index = self.derivative_index(k);
            let lin = &self.linearizations[index];
            let c = &self.cost_derivatives[index];
            let (f_x, f_u) = (&lin.f_x, &lin.f_u);

            // (9)–(13), Gauss–Newton part.
            let QExpansion {
                q_x,
                q_u,
                mut q_xx,
                mut q_ux,
                mut q_uu,
            } = expand(c, lin, &v_x, &v_xx);
            if full_ddp {
                // The tensor contractions V'_x·f_xx, V'_x·f_ux, V'_x·f_uu of (11)–(13).
                let (x, u) = (&self.solution.x[k], &self.solution.u[k]);
                self.problem
                    .dynamics
                    .contract_second_order(x, u, &v_x, &mut second_order);
                if !second_order.is_finite() {
                    return Err(non_finite(
                        k,
                        Quantity::DynamicsSecondOrder,
                        "backward pass",
                    ));
                }
                // The value update reads Q_xx's upper triangle: keep it symmetric.
                q_xx += (second_order.xx + second_order.xx.transpose()) * 0.5;
                q_ux += second_order.ux;
                q_uu += second_order.uu;
            }

            // Regularised Q_uu, Q_ux used for the step and the gains.
            let (q_uu_reg, q_ux_reg) = match self.options.regularization.kind {
                RegularizationKind::Control => {
                    (q_uu + SMatrix::<f64, NU, NU>::identity() * lambda, q_ux)
                }
                RegularizationKind::State => {
                    let f_u_t = f_u.transpose();
                    (q_uu + f_u_t * f_u * lambda, q_ux + f_u_t * f_x * lambda)
                }
            };
            let q_uu_reg = (q_uu_reg + q_uu_reg.transpose()) * 0.5;

            // (14): the control step, within the box [u_lo − u, u_hi − u].
            let (step, gain) = if let Some(qp) = &mut self.linear_qp {
                match qp.solve(&q_uu_reg, &q_u, &q_ux_reg, &self.solution.u[k]) {
                    Some(result) => result,
                    None => return Ok(BackwardPass::Failed),
                }
            } else if let Some(newton) = interior_newton_step(
                bounded,
                &q_uu_reg,
                &q_u,
                &q_ux_reg,
                &self.solution.u[k],
                &self.problem.bounds,
            ) {
                newton
            } else if bounded {
                let u = &self.solution.u[k];
                let bounds = &self.problem.bounds;
                let warm = if k + 1 < t {
                    self.feedforward_work[k + 1]
                } else {
                    self.solution.feedforward[k]
                };
                let qp = solve_box_qp(
                    &q_uu_reg,
                    &q_u,
                    &(bounds.lower - u),
                    &(bounds.upper - u),
                    &warm,
                    &self.options.box_qp,
                );
                if !qp.status.is_success() {
                    return Ok(BackwardPass::Failed);
                }
                (qp.x, qp.free_solve(&q_ux_reg))
            } else {
                return Ok(BackwardPass::Failed);
            };
            if !step.iter().chain(gain.iter()).all(|v| v.is_finite()) {
                return Ok(BackwardPass::Failed);
            }

            // (15)–(17), in the form that stays exact when the step is clamped (Tassa 2014).
            let q = QExpansion {
                q_x,
                q_u,
                q_xx,
                q_ux,
                q_uu,
            };
            value_update(&q, &step, &gain, &mut expected, &mut v_x, &mut v_xx);
            if gap {
                let next = hold_v_x;
                hold_v_x = c.l_x + f_x.tr_mul(&next) + gain.tr_mul(&(c.l_u + f_u.tr_mul(&next)));
            }

            let u = &self.solution.u[k];
            gradient_norm = step
                .iter()
                .zip(u.iter())
                .map(|(s, u)| s.abs() / (u.abs() + 1.0))
                .fold(gradient_norm, f64::max);
            self.feedforward_work[k] = step;
            self.gains_work[k] = gain;
        }
        if !v_xx.iter().all(|v| v.is_finite()) {
            return Ok(BackwardPass::Failed);
        }
        Ok(BackwardPass::Done {
            expected,
            gradient_norm,
            value: KnotZeroValue {
                v_x,
                v_xx,
                hold_v_x,
            },
        })
    }

    /// One backward pass about the current trajectory with the current λ (paper eq. 9–17).
    /// Public for benchmarking; [`Solver::solve`] drives it.
    #[doc(hidden)]
    pub fn bench_backward_pass(&mut self) -> Result<bool, SolveError> {
        Ok(matches!(self.backward_pass()?, BackwardPass::Done { .. }))
    }

    /// Recomputes k and K at the returned trajectory without regularisation, so that the
    /// published policy is the Riccati policy of that trajectory (falls back to the current λ
    /// if Q_uu is not positive definite there).
    pub(super) fn refresh_policy(&mut self, derivatives_stale: bool) -> Result<(), SolveError> {
        if derivatives_stale {
            if let Err(error) = self.compute_derivatives() {
                self.solution.status = Status::NumericalError;
                return Err(error);
            }
            self.derivatives_stale = false;
        }
        let lambda = self.lambda;
        for trial in [0.0, lambda] {
            self.lambda = trial;
            let pass = self.backward_pass().inspect_err(|_| {
                self.solution.status = Status::NumericalError;
            })?;
            if let BackwardPass::Done { .. } = pass {
                std::mem::swap(&mut self.solution.feedforward, &mut self.feedforward_work);
                std::mem::swap(&mut self.solution.gains, &mut self.gains_work);
                break;
            }
        }
        self.lambda = lambda;
        Ok(())
    }
}

/// The Newton step −Q_uu⁻¹Q_u and gain −Q_uu⁻¹Q_ux when Q_uu is positive definite and (with
/// bounds) the step stays inside the box [lower − u, upper − u]: then it is the box-QP's
/// minimiser with every row free, which the projected-Newton iteration would reach in its first
/// step, so the QP is skipped (most knots of a tracking MPC). `None` when Q_uu is not positive
/// definite, or when a bound is hit (the box-QP decides).
#[inline]
fn interior_newton_step<const NX: usize, const NU: usize>(
    bounded: bool,
    q_uu: &SMatrix<f64, NU, NU>,
    q_u: &SVector<f64, NU>,
    q_ux: &SMatrix<f64, NU, NX>,
    u: &SVector<f64, NU>,
    bounds: &ControlBounds<NU>,
) -> Option<(SVector<f64, NU>, SMatrix<f64, NU, NX>)> {
    if NU == 1 {
        // One control: Q_uu is a number, positive definite when > 0 (false for NaN), and one
        // division serves the step and every gain.
        let curvature = q_uu[(0, 0)];
        if curvature.is_nan() || curvature <= 0.0 {
            return None;
        }
        let scale = -1.0 / curvature;
        let step = q_u * scale;
        let inside =
            !bounded || (bounds.lower[0] - u[0] <= step[0] && step[0] <= bounds.upper[0] - u[0]);
        return inside.then(|| (step, q_ux * scale));
    }
    let factor = Cholesky::new(*q_uu)?;
    let step = -factor.solve(q_u);
    let inside = !bounded
        || (0..NU).all(|i| bounds.lower[i] - u[i] <= step[i] && step[i] <= bounds.upper[i] - u[i]);
    inside.then(|| (step, -factor.solve(q_ux)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One control takes the scalar branch; it must agree with the Cholesky solve of the
    /// general one, and refuse Q_uu ≤ 0 and NaN as Cholesky does.
    #[test]
    fn scalar_newton_step_matches_cholesky() {
        let bounds = ControlBounds::symmetric(SVector::from([10.0]));
        let q_ux = SMatrix::<f64, 1, 4>::from([[0.3], [-1.7], [2.5e3], [4e-4]]);
        for (curvature, gradient) in [(2.0, 0.7), (3.1e-6, -2e-6), (7.5e4, 1.2e3)] {
            let q_uu = SMatrix::<f64, 1, 1>::from([[curvature]]);
            let q_u = SVector::from([gradient]);
            let (step, gain) =
                interior_newton_step(true, &q_uu, &q_u, &q_ux, &SVector::zeros(), &bounds)
                    .expect("inside the box");
            let factor = Cholesky::new(q_uu).unwrap();
            let want_step = -factor.solve(&q_u);
            let want_gain = -factor.solve(&q_ux);
            assert!((step - want_step).amax() <= 1e-15 * want_step.amax());
            assert!((gain - want_gain).amax() <= 1e-15 * want_gain.amax());
        }
        let q_u = SVector::from([1.0]);
        for curvature in [0.0, -1.0, f64::NAN] {
            let q_uu = SMatrix::<f64, 1, 1>::from([[curvature]]);
            assert!(
                interior_newton_step(false, &q_uu, &q_u, &q_ux, &SVector::zeros(), &bounds)
                    .is_none()
            );
        }
        // Outside the box: the box-QP decides.
        let q_uu = SMatrix::<f64, 1, 1>::from([[1.0]]);
        let far = SVector::from([-20.0]);
        assert!(
            interior_newton_step(true, &q_uu, &far, &q_ux, &SVector::zeros(), &bounds).is_none()
        );
    }
}
