//! The backward pass: the paper's eq. (9)–(17) with Tassa's control-limited step (ICRA 2014).

use nalgebra::{Cholesky, SMatrix, SVector};
use sinew_costs::{Cost, CostDerivatives};
use sinew_dynamics::{Dynamics, Linearization, SecondOrder};

use super::expansion::{columns, dot, expand, value_update};
use super::state::Solver;
use crate::error::non_finite;
use crate::linear_qp::LinearQp;
use crate::{
    solve_box_qp, BoxQpOptions, ControlBounds, Mode, Quantity, RegularizationKind, SolveError,
    Status,
};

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

/// What every knot of one backward pass reads: the options hoisted out of the loop, the
/// problem's dynamics and bounds, and the stage QP of general linear constraints.
struct PassSetup<'a, D, const NX: usize, const NU: usize> {
    dynamics: &'a D,
    bounds: &'a ControlBounds<NU>,
    box_qp: &'a BoxQpOptions,
    linear_qp: &'a mut Option<LinearQp<NU>>,
    lambda: f64,
    full_ddp: bool,
    state_regularization: bool,
    bounded: bool,
    gap: bool,
}

/// One stretch of knots whose derivatives are contiguous in the solver's buffers (the
/// receding-horizon ring splits the horizon into at most two): entry i of every slice is knot
/// `first_knot + i`.
struct KnotRun<'a, const NX: usize, const NU: usize> {
    first_knot: usize,
    linearizations: &'a [Linearization<NX, NU>],
    cost_derivatives: &'a [CostDerivatives<NX, NU>],
    x: &'a [SVector<f64, NX>],
    u: &'a [SVector<f64, NU>],
    feedforward: &'a mut [SVector<f64, NU>],
    gains: &'a mut [SMatrix<f64, NU, NX>],
}

/// What the pass carries from knot k + 1 to knot k.
struct Sweep<const NX: usize, const NU: usize> {
    v_x: SVector<f64, NX>,
    v_xx: SMatrix<f64, NX, NX>,
    hold_v_x: SVector<f64, NX>,
    expected: [f64; 2],
    gradient_norm: f64,
    /// The step of knot k + 1 (the previous pass's last step at k = T − 1): the box-QP's
    /// warm start.
    warm: SVector<f64, NU>,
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
        let gap = self.initial_gap.is_some();
        let terminal = &self.terminal_derivatives;
        let mut sweep = Sweep {
            v_x: terminal.l_x,
            v_xx: terminal.l_xx,
            hold_v_x: if gap { terminal.l_x } else { SVector::zeros() },
            expected: [0.0; 2],
            gradient_norm: 0.0,
            warm: self.solution.feedforward[t - 1],
        };
        let mut setup = PassSetup {
            dynamics: &self.problem.dynamics,
            bounds: &self.problem.bounds,
            box_qp: &self.options.box_qp,
            linear_qp: &mut self.linear_qp,
            lambda: self.lambda,
            full_ddp: self.options.mode == Mode::FullDdp,
            state_regularization: self.options.regularization.kind == RegularizationKind::State,
            bounded: self.problem.bounds.is_active(),
            gap,
        };
        // Knot k's derivatives are at (k + offset) mod T: knots T − offset … T − 1 at the
        // buffers' start, knots 0 … T − offset − 1 after them.
        let offset = self.derivative_offset;
        let wrap = t - offset;
        let (lin_late, lin_early) = self.linearizations[..t].split_at(offset);
        let (cost_late, cost_early) = self.cost_derivatives[..t].split_at(offset);
        let (x_early, x_late) = self.solution.x[..t].split_at(wrap);
        let (u_early, u_late) = self.solution.u[..t].split_at(wrap);
        let (feedforward_early, feedforward_late) = self.feedforward_work[..t].split_at_mut(wrap);
        let (gains_early, gains_late) = self.gains_work[..t].split_at_mut(wrap);
        let runs = [
            KnotRun {
                first_knot: wrap,
                linearizations: lin_late,
                cost_derivatives: cost_late,
                x: x_late,
                u: u_late,
                feedforward: feedforward_late,
                gains: gains_late,
            },
            KnotRun {
                first_knot: 0,
                linearizations: lin_early,
                cost_derivatives: cost_early,
                x: x_early,
                u: u_early,
                feedforward: feedforward_early,
                gains: gains_early,
            },
        ];
        for run in runs {
            if !sweep.run(&mut setup, run)? {
                return Ok(BackwardPass::Failed);
            }
        }
        // A non-finite step or gain on the Newton path is not tested at its knot: it makes
        // V_xx (a gain), V_x and the expected reduction (a step) non-finite from there on.
        let Sweep {
            v_x,
            v_xx,
            hold_v_x,
            expected,
            gradient_norm,
            ..
        } = sweep;
        if !v_xx
            .iter()
            .chain(v_x.iter())
            .chain(expected.iter())
            .all(|v| v.is_finite())
        {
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

impl<const NX: usize, const NU: usize> Sweep<NX, NU> {
    /// The knots of `run`, last first, their policy into the run's buffers. False when
    /// Q_uu is not positive definite, a stage QP fails or a step or gain is not finite.
    #[inline]
    fn run<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        run: KnotRun<'_, NX, NU>,
    ) -> Result<bool, SolveError> {
        let n = run.linearizations.len();
        let (cost_derivatives, x, u) = (
            &run.cost_derivatives[..n],
            &run.x[..n],
            &run.u[..n],
        );
        let (feedforward, gains) = (&mut run.feedforward[..n], &mut run.gains[..n]);
        for i in (0..n).rev() {
            let knot = Knot {
                k: run.first_knot + i,
                lin: &run.linearizations[i],
                c: &cost_derivatives[i],
                x: &x[i],
                u: &u[i],
            };
            let Some((step, gain)) = self.knot(setup, knot)? else {
                return Ok(false);
            };
            feedforward[i] = step;
            gains[i] = gain;
        }
        Ok(true)
    }

    /// One knot: (9)–(17). `None` when the knot ends the pass as failed.
    #[inline(always)]
    fn knot<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        knot: Knot<'_, NX, NU>,
    ) -> Result<Option<Policy<NX, NU>>, SolveError> {
        let Knot { k, lin, c, x, u } = knot;
        // (9)–(13), Gauss–Newton part.
        let mut q = expand(c, lin, &self.v_x, &self.v_xx);
        if setup.full_ddp {
            // The tensor contractions V'_x·f_xx, V'_x·f_ux, V'_x·f_uu of (11)–(13).
            let mut second_order = SecondOrder::<NX, NU>::default();
            setup
                .dynamics
                .contract_second_order(x, u, &self.v_x, &mut second_order);
            if !second_order.is_finite() {
                return Err(non_finite(
                    k,
                    Quantity::DynamicsSecondOrder,
                    "backward pass",
                ));
            }
            // The value update and the step read Q_xx and Q_uu as symmetric: keep them so.
            q.q_xx += (second_order.xx + second_order.xx.transpose()) * 0.5;
            q.q_ux += second_order.ux;
            q.q_uu += (second_order.uu + second_order.uu.transpose()) * 0.5;
        }

        // Regularised Q_uu, Q_ux used for the step and the gains (Q_uu stays symmetric).
        let (mut q_uu_reg, mut q_ux_reg) = (q.q_uu, q.q_ux);
        if setup.state_regularization {
            let (f_x, f_u) = (columns(&lin.f_x), columns(&lin.f_u));
            for a in 0..NU {
                for b in 0..NU {
                    q_uu_reg[(a, b)] += setup.lambda * dot(&f_u[a], &f_u[b]);
                }
                for j in 0..NX {
                    q_ux_reg[(a, j)] += setup.lambda * dot(&f_u[a], &f_x[j]);
                }
            }
        } else {
            for a in 0..NU {
                q_uu_reg[(a, a)] += setup.lambda;
            }
        }

        // (14): the control step, within the box [u_lo − u, u_hi − u].
        let newton = if setup.linear_qp.is_none() {
            interior_newton_step(
                setup.bounded,
                &q_uu_reg,
                &q.q_u,
                &q_ux_reg,
                u,
                setup.bounds,
            )
        } else {
            None
        };
        let (step, gain) = match newton {
            // Tested here only in full DDP, whose next contraction must see a finite V_x.
            Some(policy) if !setup.full_ddp || policy_finite(&policy) => policy,
            Some(_) => return Ok(None),
            None => {
                // A non-finite entry carried from an earlier knot ends the pass before a QP
                // sees it.
                if !q_uu_reg
                    .iter()
                    .chain(q.q_u.iter())
                    .chain(q_ux_reg.iter())
                    .all(|v| v.is_finite())
                {
                    return Ok(None);
                }
                let policy = if let Some(qp) = setup.linear_qp {
                    match qp.solve(&q_uu_reg, &q.q_u, &q_ux_reg, u) {
                        Some(policy) => policy,
                        None => return Ok(None),
                    }
                } else if setup.bounded {
                    let bounds = setup.bounds;
                    let qp = solve_box_qp(
                        &q_uu_reg,
                        &q.q_u,
                        &(bounds.lower - u),
                        &(bounds.upper - u),
                        &self.warm,
                        setup.box_qp,
                    );
                    if !qp.status.is_success() {
                        return Ok(None);
                    }
                    (qp.x, qp.free_solve(&q_ux_reg))
                } else {
                    return Ok(None);
                };
                if !policy_finite(&policy) {
                    return Ok(None);
                }
                policy
            }
        };

        // (15)–(17), in the form that stays exact when the step is clamped (Tassa 2014).
        value_update(
            &q,
            &step,
            &gain,
            &mut self.expected,
            &mut self.v_x,
            &mut self.v_xx,
        );
        if setup.gap {
            self.hold_v_x = hold_gradient(c, lin, &gain, &self.hold_v_x);
        }
        self.gradient_norm = step
            .iter()
            .zip(u.iter())
            .map(|(s, u)| s.abs() / (u.abs() + 1.0))
            .fold(self.gradient_norm, f64::max);
        self.warm = step;
        Ok(Some((step, gain)))
    }
}

/// One knot's inputs to the backward pass.
struct Knot<'a, const NX: usize, const NU: usize> {
    k: usize,
    lin: &'a Linearization<NX, NU>,
    c: &'a CostDerivatives<NX, NU>,
    x: &'a SVector<f64, NX>,
    u: &'a SVector<f64, NU>,
}

/// A stage policy: the step k and the gain K.
type Policy<const NX: usize, const NU: usize> = (SVector<f64, NU>, SMatrix<f64, NU, NX>);

/// Every entry of the step and the gain is finite.
#[inline]
fn policy_finite<const NX: usize, const NU: usize>((step, gain): &Policy<NX, NU>) -> bool {
    step.iter().chain(gain.iter()).all(|v| v.is_finite())
}

/// The gap gradient one knot earlier: l_x + f_xᵀ·next + Kᵀ(l_u + f_uᵀ·next).
#[inline(always)]
fn hold_gradient<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    gain: &SMatrix<f64, NU, NX>,
    next: &SVector<f64, NX>,
) -> SVector<f64, NX> {
    let (f_x, f_u, next) = (columns(&lin.f_x), columns(&lin.f_u), &columns(next)[0]);
    let control: [f64; NU] = std::array::from_fn(|a| c.l_u[a] + dot(&f_u[a], next));
    SVector::from_fn(|i, _| {
        let mut g = c.l_x[i] + dot(&f_x[i], next);
        for (a, control) in control.iter().enumerate() {
            g += gain[(a, i)] * control;
        }
        g
    })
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
