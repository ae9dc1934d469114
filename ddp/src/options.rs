//! Solver options. Defaults follow Tassa's `iLQG.m` (docs/reference.md §6) unless noted.

use std::time::Duration;

use crate::{BoxQpOptions, ProblemError};

/// Which second-order model of the dynamics the backward pass uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// iLQR (Gauss–Newton): the dynamics' second derivatives are dropped. Cheaper per
    /// iteration, Q_uu stays positive definite for convex costs.
    #[default]
    IterativeLqr,
    /// Full DDP: adds V'_x·f_xx, V'_x·f_ux, V'_x·f_uu (paper eq. 11–13).
    FullDdp,
}

/// Where the Levenberg–Marquardt term λ is added.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RegularizationKind {
    /// λI added to Q_uu (`iLQG.m` regType 1).
    #[default]
    Control,
    /// λI added to V'_xx inside Q_uu and Q_ux (regType 2, Tassa IROS 2012): the step stays
    /// invariant to the control parameterisation.
    State,
}

/// The regularisation schedule (docs/reference.md §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regularization {
    /// Where λ is added.
    pub kind: RegularizationKind,
    /// λ at the first iteration (1e-6, the floor of the schedule). iLQG starts at 1 and
    /// crocoddyl at 1e-9; on the anchor problems λ₀ = 1 costs 2–5 extra iterations (LQR: 5
    /// instead of 2) and leads iLQR on the boxed unicycle to a worse local optimum.
    pub initial: f64,
    /// Growth factor of the schedule (1.6).
    pub factor: f64,
    /// Below this λ is set to 0 (1e-6).
    pub min: f64,
    /// Above this the solve stops (1e10).
    pub max: f64,
}

impl Default for Regularization {
    fn default() -> Self {
        Self {
            kind: RegularizationKind::Control,
            initial: 1e-6,
            factor: 1.6,
            min: 1e-6,
            max: 1e10,
        }
    }
}

/// The augmented-Lagrangian outer loop of path and terminal constraints (`docs/constraints.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstraintOptions {
    /// Converged when the largest violation max(0, g) or |h| is below this (constraint
    /// units), 1e-8.
    pub tolerance: f64,
    /// Penalty ρ of a cold start (1/(constraint unit)² in cost units), 1.
    pub penalty_initial: f64,
    /// Factor ρ grows by after an outer iteration that did not reach `tolerance` and did not
    /// cut the violation below `violation_decrease` times the previous one, 10.
    pub penalty_factor: f64,
    /// An outer iteration whose violation is at most this fraction of the previous one keeps ρ
    /// and only moves the multipliers (the multiplier update is working; a larger ρ would only
    /// stiffen the inner problem), 0: ρ grows after every outer iteration. 0.25 with
    /// `penalty_factor` 100 saves a quarter of the iterations on the point mass and a tenth on
    /// actuator B but leaves the point mass's trajectory and multipliers less converged
    /// (`docs/constraints.md`).
    pub violation_decrease: f64,
    /// Largest ρ, 1e12: at this penalty a least violation that stops improving (by 1 % over
    /// five outer iterations) means the problem is infeasible ([`SolveError::Infeasible`](crate::SolveError::Infeasible)).
    pub penalty_max: f64,
    /// Penalty ρ of every [`Mpc`](crate::Mpc) update after the first, full solve, 1e3: fixed,
    /// so that a tick does not stiffen the problem, while each update moves the multipliers
    /// λ ← max(0, λ + ρc) (dual ascent across ticks; `docs/constraints.md`).
    pub penalty_mpc: f64,
}

impl Default for ConstraintOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            penalty_initial: 1.0,
            penalty_factor: 10.0,
            violation_decrease: 0.0,
            penalty_max: 1e12,
            penalty_mpc: 1e3,
        }
    }
}

/// Options of [`Solver`](crate::Solver).
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// iLQR or full DDP.
    pub mode: Mode,
    /// Maximum iterations (backward passes), 500.
    pub max_iterations: usize,
    /// Converged when an accepted step lowers the cost by less than this (cost units), 1e-7.
    /// Not used with path constraints.
    pub tolerance_cost: f64,
    /// Converged when max_k max_i |k_i| / (|u_i| + 1), the largest feedforward step over the
    /// knots relative to the controls, is below this while λ < 1e-5, 1e-4. A maximum, not a
    /// mean over knots, so that a long horizon does not dilute it. Not used with path
    /// constraints.
    pub tolerance_gradient: f64,
    /// Converged when the expected reduction of a full step per knot,
    /// −Σ_k (kᵀQ_u + ½kᵀQ_uu k) / T, is below this while λ < 1e-5 (cost units per knot),
    /// 1e-9: crocoddyl's `th_stop` made independent of the horizon.
    pub tolerance_expected_reduction: f64,
    /// Regularisation schedule.
    pub regularization: Regularization,
    /// Line-search step lengths, tried in order: 10^linspace(0, −3, 11).
    pub step_lengths: Vec<f64>,
    /// A step is accepted when actual / expected reduction exceeds this (0).
    pub min_reduction_ratio: f64,
    /// Box-QP tuning.
    pub box_qp: BoxQpOptions,
    /// After the last iteration, recompute k and K at the returned trajectory with λ = 0 when
    /// the last backward pass was regularised or about an earlier trajectory (true): the
    /// published gains are then the Riccati gains of the returned trajectory. Costs at most one
    /// extra derivative evaluation and backward pass per solve.
    pub exact_policy: bool,
    /// Augmented-Lagrangian settings for path and terminal constraints.
    pub constraints: ConstraintOptions,
    /// Stop (status [`TimeBudget`](crate::Status::TimeBudget)) once a solve has run this long;
    /// the trajectory is the last accepted one. `None`: no limit.
    pub time_budget: Option<Duration>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            mode: Mode::IterativeLqr,
            max_iterations: 500,
            tolerance_cost: 1e-7,
            tolerance_gradient: 1e-4,
            tolerance_expected_reduction: 1e-9,
            regularization: Regularization::default(),
            step_lengths: (0..11).map(|i| 10f64.powf(-0.3 * i as f64)).collect(),
            min_reduction_ratio: 0.0,
            box_qp: BoxQpOptions::default(),
            exact_policy: true,
            constraints: ConstraintOptions::default(),
            time_budget: None,
        }
    }
}

impl Options {
    /// Full DDP with default settings.
    pub fn full_ddp() -> Self {
        Self {
            mode: Mode::FullDdp,
            ..Self::default()
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ProblemError> {
        let nonneg = |name, value: f64| {
            if value.is_nan() || value < 0.0 {
                Err(ProblemError::InvalidOption {
                    name,
                    value,
                    reason: "must be ≥ 0",
                })
            } else {
                Ok(())
            }
        };
        nonneg("tolerance_cost", self.tolerance_cost)?;
        nonneg("tolerance_gradient", self.tolerance_gradient)?;
        nonneg(
            "tolerance_expected_reduction",
            self.tolerance_expected_reduction,
        )?;
        nonneg("regularization.initial", self.regularization.initial)?;
        nonneg("regularization.min", self.regularization.min)?;
        let r = &self.regularization;
        if r.factor.is_nan() || r.factor <= 1.0 {
            return Err(ProblemError::InvalidOption {
                name: "regularization.factor",
                value: r.factor,
                reason: "must be > 1",
            });
        }
        if r.max.is_nan() || r.max < r.min {
            return Err(ProblemError::InvalidOption {
                name: "regularization.max",
                value: r.max,
                reason: "must be ≥ regularization.min",
            });
        }
        if self.step_lengths.is_empty() {
            return Err(ProblemError::InvalidOption {
                name: "step_lengths",
                value: 0.0,
                reason: "needs at least one step length",
            });
        }
        if let Some(&bad) = self
            .step_lengths
            .iter()
            .find(|a| !(**a > 0.0 && **a <= 1.0))
        {
            return Err(ProblemError::InvalidOption {
                name: "step_lengths",
                value: bad,
                reason: "each step length must be in (0, 1]",
            });
        }
        let c = &self.constraints;
        nonneg("constraints.tolerance", c.tolerance)?;
        if !(c.penalty_initial.is_finite() && c.penalty_initial > 0.0) {
            return Err(ProblemError::InvalidOption {
                name: "constraints.penalty_initial",
                value: c.penalty_initial,
                reason: "must be finite and > 0",
            });
        }
        if c.penalty_factor.is_nan() || c.penalty_factor <= 1.0 {
            return Err(ProblemError::InvalidOption {
                name: "constraints.penalty_factor",
                value: c.penalty_factor,
                reason: "must be > 1",
            });
        }
        if !(0.0..1.0).contains(&c.violation_decrease) {
            return Err(ProblemError::InvalidOption {
                name: "constraints.violation_decrease",
                value: c.violation_decrease,
                reason: "must be in [0, 1)",
            });
        }
        if c.penalty_max.is_nan() || c.penalty_max < c.penalty_initial {
            return Err(ProblemError::InvalidOption {
                name: "constraints.penalty_max",
                value: c.penalty_max,
                reason: "must be ≥ constraints.penalty_initial",
            });
        }
        if !(c.penalty_mpc.is_finite() && c.penalty_mpc > 0.0) {
            return Err(ProblemError::InvalidOption {
                name: "constraints.penalty_mpc",
                value: c.penalty_mpc,
                reason: "must be finite and > 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(ProblemError::InvalidOption {
                name: "max_iterations",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        Ok(())
    }
}
