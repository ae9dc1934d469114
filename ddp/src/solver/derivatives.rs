//! The derivative pass: f_x, f_u and the cost's (and constraint terms') derivatives along the
//! current trajectory, each checked finite.

use sinew_costs::{Cost, CostDerivatives};
use sinew_dynamics::{Dynamics, EntrySum, Linearization};

use super::state::Solver;
use crate::error::non_finite;
use crate::{Quantity, SolveError};

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// f_x, f_u and the cost derivatives along the current trajectory.
    pub fn compute_derivatives(&mut self) -> Result<(), SolveError> {
        self.derivative_offset = 0;
        let problem = &self.problem;
        let (x, u) = (&self.solution.x, &self.solution.u);
        for k in 0..problem.horizon {
            let lin = &mut self.linearizations[k];
            problem.dynamics.linearize(&x[k], &u[k], lin);
            if !lin.is_finite() {
                return Err(non_finite(k, Quantity::DynamicsDerivatives, "derivatives"));
            }
            let cd = &mut self.cost_derivatives[k];
            problem
                .cost
                .running_derivatives(problem.start_knot + k, &x[k], &u[k], cd);
            if let Some(al) = &mut self.augmented {
                let block = k * al.rows..(k + 1) * al.rows;
                let finite = al.add_running_derivatives(
                    &problem.path_constraints,
                    problem.horizon,
                    k,
                    &x[k],
                    &u[k],
                    &mut self.solution.constraint_values[block.clone()],
                    &self.solution.multipliers[block],
                    cd,
                );
                if !finite {
                    return Err(non_finite(k, Quantity::Constraint, "derivatives"));
                }
            }
            if !cost_derivatives_finite(cd) {
                return Err(non_finite(
                    k,
                    Quantity::RunningCostDerivatives,
                    "derivatives",
                ));
            }
        }
        let t = problem.horizon;
        problem.cost.terminal_derivatives(
            problem.start_knot + t,
            &x[t],
            &mut self.terminal_derivatives,
        );
        if let Some(al) = &mut self.augmented {
            let block = t * al.rows..(t + 1) * al.rows;
            let finite = al.add_terminal_derivatives(
                &problem.path_constraints,
                t,
                &x[t],
                &mut self.solution.constraint_values[block.clone()],
                &self.solution.multipliers[block],
                &mut self.terminal_derivatives,
            );
            if !finite {
                return Err(non_finite(t, Quantity::Constraint, "derivatives"));
            }
        }
        if !self.terminal_derivatives.is_finite() {
            return Err(non_finite(
                t,
                Quantity::TerminalCostDerivatives,
                "derivatives",
            ));
        }
        Ok(())
    }
}

/// [`CostDerivatives::is_finite`] with one test on the entries' sum.
#[inline]
fn cost_derivatives_finite<const NX: usize, const NU: usize>(cd: &CostDerivatives<NX, NU>) -> bool {
    cost_entry_sum(EntrySum::default(), cd).is_finite() || cd.is_finite()
}

/// `sum` with every entry of `cd` added.
#[inline(always)]
fn cost_entry_sum<const NX: usize, const NU: usize>(
    sum: EntrySum,
    cd: &CostDerivatives<NX, NU>,
) -> EntrySum {
    sum.plus(std::slice::from_ref(&cd.value))
        .plus(cd.l_x.as_slice())
        .plus(cd.l_u.as_slice())
        .plus(cd.l_xx.as_slice())
        .plus(cd.l_uu.as_slice())
        .plus(cd.l_ux.as_slice())
}

/// Which of the linearisation and the running-cost derivatives (without constraint terms) of
/// a knot is not finite, if one is: the derivative pass's error then names it.
#[inline(always)]
pub(super) fn non_finite_derivatives<const NX: usize, const NU: usize>(
    lin: &Linearization<NX, NU>,
    cd: &CostDerivatives<NX, NU>,
) -> Option<Quantity> {
    // One test on both blocks; which one is not finite is looked for only when one is not.
    if cost_entry_sum(lin.entry_sum(), cd).is_finite() {
        None
    } else if !lin.is_finite() {
        Some(Quantity::DynamicsDerivatives)
    } else if !cd.is_finite() {
        Some(Quantity::RunningCostDerivatives)
    } else {
        None
    }
}
