//! The backward pass: the paper's eq. (9)–(17) with Tassa's control-limited step (ICRA 2014).

use nalgebra::{SMatrix, SVector};
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::state::Solver;
use super::sweep::{KnotRun, PassSetup, Sweep};
use crate::{Mode, RegularizationKind, SolveError, Status};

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
    /// Q_uu not positive definite or a stage QP failed at a knot, or a step, a gain or the
    /// value model is not finite.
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
        if !sweep.value_finite() {
            return Ok(BackwardPass::Failed);
        }
        let Sweep {
            v_x,
            v_xx,
            hold_v_x,
            expected,
            gradient_norm,
            ..
        } = sweep;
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
