//! The forward passes: the initial rollout of the warm-start controls and the trial rollouts
//! of the line search, each with the constraint penalty of the trajectory it produces.

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::derivatives::non_finite_derivatives;
use super::state::Solver;
use crate::error::non_finite;
use crate::{Quantity, SolveError};

/// How the controls of a solve are initialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WarmStart<'a, const NU: usize> {
    /// u = 0 (clamped into the bounds).
    Zeros,
    /// The controls of the previous solve (zeros before the first one).
    Previous,
    /// These controls (T of them, clamped into the bounds).
    Controls(&'a [SVector<f64, NU>]),
}

/// Whether [`Solver::initial_rollout`] left the first iteration's derivatives in place.
pub(super) enum Linearized {
    /// Yes: f_x, f_u and the cost's derivatives along the adopted trajectory.
    Yes,
    /// No (path constraints: their values and derivatives come with the derivative pass).
    No,
    /// Taken, but not finite: the error the derivative pass reports.
    NonFinite(SolveError),
}

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// Rolls out the warm-start controls from x0 into the trial buffers, then adopts them.
    ///
    /// Without path constraints the first iteration's derivatives are taken along the way: the
    /// linearisation's f is the next state and the cost derivatives' value the running cost,
    /// so the rollout costs no extra model or cost evaluation (with 4 sub-steps of
    /// semi-implicit Euler, 8 of the 16 model evaluations per knot in an MPC tick). A
    /// non-finite derivative on the (finite, adopted) trajectory comes back as
    /// [`Linearized::NonFinite`], after the rollout's own errors, as when the derivatives were a
    /// separate pass.
    pub(super) fn initial_rollout(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
    ) -> Result<Linearized, SolveError> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.initial_rollout_avx2(x0, warm_start) };
        }
        self.initial_rollout_body(x0, warm_start)
    }

    /// [`initial_rollout`](Solver::initial_rollout) compiled with AVX2 (see
    /// [`trial_rollout_avx2`](Solver::trial_rollout_avx2)).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn initial_rollout_avx2(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
    ) -> Result<Linearized, SolveError> {
        self.initial_rollout_body(x0, warm_start)
    }

    #[inline(always)]
    fn initial_rollout_body(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
    ) -> Result<Linearized, SolveError> {
        let t = self.problem.horizon;
        match warm_start {
            WarmStart::Zeros => self.u_trial.iter_mut().for_each(|u| *u = SVector::zeros()),
            WarmStart::Previous => self.u_trial.copy_from_slice(&self.solution.u),
            WarmStart::Controls(controls) => {
                if controls.len() != t {
                    return Err(SolveError::WarmStartLength {
                        got: controls.len(),
                        expected: t,
                    });
                }
                for (knot, u) in controls.iter().enumerate() {
                    if let Some((index, &value)) =
                        u.iter().enumerate().find(|(_, v)| !v.is_finite())
                    {
                        return Err(SolveError::NonFiniteWarmStart { knot, index, value });
                    }
                }
                self.u_trial.copy_from_slice(controls);
            }
        }
        let problem = &self.problem;
        let linearize = self.augmented.is_none();
        if linearize {
            self.derivative_offset = 0;
        }
        let mut derivative_error = None;
        self.x_trial[0] = *x0;
        let mut cost = 0.0;
        for k in 0..t {
            let u = problem.bounds.clamp(&self.u_trial[k]);
            let u = match &self.linear_qp {
                Some(qp) => qp.project_feasible(&u),
                None => u,
            };
            self.u_trial[k] = u;
            let x = self.x_trial[k];
            let knot = problem.start_knot + k;
            // Linearising, the cost's derivatives bring its value along.
            let (l, next) = if linearize {
                let lin = &mut self.linearizations[k];
                problem.dynamics.linearize(&x, &u, lin);
                let cd = &mut self.cost_derivatives[k];
                problem.cost.running_derivatives(knot, &x, &u, cd);
                if derivative_error.is_none() {
                    derivative_error = non_finite_derivatives(lin, cd)
                        .map(|quantity| non_finite(k, quantity, "derivatives"));
                }
                (cd.value, lin.f)
            } else {
                (
                    problem.cost.running(knot, &x, &u),
                    problem.dynamics.step(&x, &u),
                )
            };
            if !l.is_finite() {
                return Err(non_finite(k, Quantity::RunningCost, "initial rollout"));
            }
            cost += l;
            if !next.iter().all(|v| v.is_finite()) {
                return Err(non_finite(k, Quantity::State, "initial rollout"));
            }
            self.x_trial[k + 1] = next;
        }
        let terminal_knot = problem.start_knot + t;
        let terminal = if linearize {
            let td = &mut self.terminal_derivatives;
            problem
                .cost
                .terminal_derivatives(terminal_knot, &self.x_trial[t], td);
            if derivative_error.is_none() && !td.is_finite() {
                derivative_error = Some(non_finite(
                    t,
                    Quantity::TerminalCostDerivatives,
                    "derivatives",
                ));
            }
            td.value
        } else {
            problem.cost.terminal(terminal_knot, &self.x_trial[t])
        };
        if !terminal.is_finite() {
            return Err(non_finite(t, Quantity::TerminalCost, "initial rollout"));
        }
        let plain = cost + terminal;
        let penalty = self.trial_penalty();
        if let Some(al) = &mut self.augmented {
            std::mem::swap(&mut self.solution.constraint_values, &mut al.values_trial);
        }
        std::mem::swap(&mut self.solution.x, &mut self.x_trial);
        std::mem::swap(&mut self.solution.u, &mut self.u_trial);
        self.plain_cost = plain;
        self.solution.cost = plain + penalty;
        Ok(match derivative_error {
            _ if !linearize => Linearized::No,
            Some(error) => Linearized::NonFinite(error),
            None => Linearized::Yes,
        })
    }

    /// Rolls out u = u + α·k + K(x_trial − x) into the trial buffers; `None` if it turns
    /// non-finite. Controls are clamped to the box (and kept inside general constraints).
    ///
    /// With `linearize_trials` the rollout takes the derivatives of the trajectory it produces
    /// into the trial buffers as it goes (the linearisation's f is the next state, the cost
    /// derivatives' value the running cost), so that the accepted step brings the next
    /// iteration's (or the next MPC tick's) derivatives along; `trial_linearized` says whether
    /// they are finite.
    pub(super) fn trial_rollout(&mut self, x0: &SVector<f64, NX>, alpha: f64) -> Option<f64> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.trial_rollout_avx2(x0, alpha) };
        }
        self.trial_rollout_body(x0, alpha)
    }

    /// [`trial_rollout`](Solver::trial_rollout) compiled with AVX2, the model's and the cost's
    /// inlined code included: its copies of the derivative blocks and the block sums of the
    /// finiteness tests move four numbers at a time instead of two (the knot loop of the paper
    /// code's linear problem runs about a fifth faster). Without FMA, so the arithmetic and
    /// its results are those of the baseline build, bit for bit.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn trial_rollout_avx2(&mut self, x0: &SVector<f64, NX>, alpha: f64) -> Option<f64> {
        self.trial_rollout_body(x0, alpha)
    }

    #[inline(always)]
    fn trial_rollout_body(&mut self, x0: &SVector<f64, NX>, alpha: f64) -> Option<f64> {
        let problem = &self.problem;
        let s = &self.solution;
        let t = problem.horizon;
        // Path constraints' terms come with the derivative pass, not with a rollout.
        let linearize = self.linearize_trials && self.augmented.is_none();
        let mut derivatives_finite = true;
        self.trial_linearized = false;
        self.x_trial[0] = *x0;
        let mut cost = 0.0;
        for k in 0..t {
            let x = self.x_trial[k];
            let feedback = s.gains[k] * (x - s.x[k]);
            let u = match &self.linear_qp {
                Some(qp) => qp.feasible_update(&s.u[k], &(s.feedforward[k] * alpha), &feedback),
                None => problem
                    .bounds
                    .clamp(&(s.u[k] + s.feedforward[k] * alpha + feedback)),
            };
            self.u_trial[k] = u;
            let knot = problem.start_knot + k;
            let next = if linearize {
                let lin = &mut self.linearizations_trial[k];
                problem.dynamics.linearize(&x, &u, lin);
                let cd = &mut self.cost_derivatives_trial[k];
                problem.cost.running_derivatives(knot, &x, &u, cd);
                derivatives_finite &= non_finite_derivatives(lin, cd).is_none();
                cost += cd.value;
                lin.f
            } else {
                cost += problem.cost.running(knot, &x, &u);
                problem.dynamics.step(&x, &u)
            };
            if !(cost.is_finite() && next.iter().all(|v| v.is_finite())) {
                return None;
            }
            self.x_trial[k + 1] = next;
        }
        let terminal_knot = problem.start_knot + t;
        cost += if linearize {
            let td = &mut self.terminal_derivatives_trial;
            problem
                .cost
                .terminal_derivatives(terminal_knot, &self.x_trial[t], td);
            derivatives_finite &= td.is_finite();
            td.value
        } else {
            problem.cost.terminal(terminal_knot, &self.x_trial[t])
        };
        if !cost.is_finite() {
            return None;
        }
        self.trial_linearized = linearize && derivatives_finite;
        self.plain_cost_trial = cost;
        let merit = cost + self.trial_penalty();
        merit.is_finite().then_some(merit)
    }

    /// Evaluates the path and terminal constraints along the trial trajectory into the
    /// workspace and returns Σφ under the current multipliers (0 without constraints).
    fn trial_penalty(&mut self) -> f64 {
        let Some(al) = &mut self.augmented else {
            return 0.0;
        };
        let constraints = &self.problem.path_constraints;
        let t = self.problem.horizon;
        let rows = al.rows;
        let mut values = std::mem::take(&mut al.values_trial);
        let mut total = 0.0;
        for k in 0..=t {
            let block = k * rows..(k + 1) * rows;
            let u = if k < t {
                self.u_trial[k]
            } else {
                SVector::zeros()
            };
            al.evaluate_knot(
                constraints,
                t,
                k,
                &self.x_trial[k],
                &u,
                &mut values[block.clone()],
            );
            total += al.penalty_of(
                constraints,
                &values[block.clone()],
                &self.solution.multipliers[block],
            );
        }
        al.values_trial = values;
        total
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use nalgebra::SVector;

    use crate::solver::rollout::WarmStart;
    use crate::solver::state::Solver;
    use crate::{ControlBounds, Options, Problem};
    use sinew_costs::QuadraticCost;
    use sinew_dynamics::{models::Pendulum, Discretized, Rk4, SMatrix};

    /// The rollouts' AVX2 build (no FMA) gives the baseline build's results bit for bit: the
    /// trajectory, its cost and the derivatives taken along it, with clamped controls and
    /// feedback from a state off the held trajectory.
    #[test]
    fn avx2_rollouts_match_the_baseline_bit_for_bit() {
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let dynamics = Discretized::new(Pendulum::default(), Rk4, 0.02).with_substeps(2);
        let cost = QuadraticCost::<2, 1>::new(SMatrix::identity(), SMatrix::identity() * 0.1)
            .with_terminal(SMatrix::identity() * 10.0, SVector::zeros());
        let problem = Problem::new(dynamics, cost, 50)
            .with_bounds(ControlBounds::symmetric(SVector::from([0.5])));
        let options = Options {
            max_iterations: 2,
            ..Options::default()
        };
        let mut solver = Solver::new(problem, options).unwrap();
        let x0 = SVector::from([2.5, 0.0]);
        solver.solve(&x0, WarmStart::Zeros).unwrap();
        assert!(
            solver.solution.u.iter().any(|u| u[0].abs() == 0.5),
            "a bound is hit"
        );
        let x1 = x0 + SVector::from([0.05, -0.1]);

        solver.linearize_trials = true;
        let base = solver.trial_rollout_body(&x1, 0.5);
        let (x, u) = (solver.x_trial.clone(), solver.u_trial.clone());
        let (lin, cd) = (
            solver.linearizations_trial.clone(),
            solver.cost_derivatives_trial.clone(),
        );
        // SAFETY: AVX2 checked above.
        let avx = unsafe { solver.trial_rollout_avx2(&x1, 0.5) };
        assert_eq!(base.map(f64::to_bits), avx.map(f64::to_bits));
        assert!(base.is_some());
        assert_eq!((x, u), (solver.x_trial.clone(), solver.u_trial.clone()));
        assert_eq!(lin, solver.linearizations_trial);
        assert_eq!(cd, solver.cost_derivatives_trial);

        let controls = solver.solution.u.clone();
        solver
            .initial_rollout_body(&x1, WarmStart::Controls(&controls))
            .unwrap();
        let base = (
            solver.solution.x.clone(),
            solver.solution.cost.to_bits(),
            solver.linearizations.clone(),
            solver.cost_derivatives.clone(),
        );
        // SAFETY: AVX2 checked above.
        unsafe { solver.initial_rollout_avx2(&x1, WarmStart::Controls(&controls)) }.unwrap();
        let avx = (
            solver.solution.x.clone(),
            solver.solution.cost.to_bits(),
            solver.linearizations.clone(),
            solver.cost_derivatives.clone(),
        );
        assert_eq!(base, avx);
    }
}
