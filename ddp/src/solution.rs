//! What a solve returns.

use nalgebra::{SMatrix, SVector};

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// No solve has run yet.
    NotSolved,
    /// Converged: an accepted step lowered the cost by less than `tolerance_cost`.
    ConvergedCost,
    /// Converged: the feedforward step is below `tolerance_gradient` (relative to |u| + 1).
    ConvergedGradient,
    /// Converged: the expected reduction of a full step is below `tolerance_expected_reduction`.
    ConvergedExpectedReduction,
    /// The iteration limit was reached; the trajectory is the last accepted one.
    MaxIterations,
    /// The time budget ran out; the trajectory is the last accepted one.
    TimeBudget,
    /// The regularisation exceeded its maximum: no descent could be found (the solve
    /// diverged or is stuck); the trajectory is the last accepted one.
    RegularizationLimit,
    /// A model or cost evaluation returned NaN or ∞; the trajectory is the last valid one.
    NumericalError,
}

impl Status {
    /// True for the three converged variants.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Self::ConvergedCost | Self::ConvergedGradient | Self::ConvergedExpectedReduction
        )
    }
}

/// One line of the per-iteration log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationLog {
    /// Iteration number, from 1.
    pub iteration: usize,
    /// Cost after this iteration (cost units; with constraints, the augmented Lagrangian).
    pub cost: f64,
    /// Expected reduction of the accepted step (0 if none was accepted).
    pub expected_reduction: f64,
    /// Actual reduction of the accepted step (0 if none was accepted).
    pub actual_reduction: f64,
    /// Accepted step length α (0 if the line search failed or the backward pass did).
    pub step_length: f64,
    /// Regularisation λ used by this iteration's backward pass.
    pub regularization: f64,
    /// max_k max_i |k_i| / (|u_i| + 1) of this iteration's backward pass.
    pub gradient_norm: f64,
    /// Backward passes that failed (non-PD or QP failure) before this one succeeded.
    pub backward_pass_failures: usize,
    /// Wall time since the start of the solve (s).
    pub elapsed_s: f64,
}

/// The result of a solve: the optimal trajectory, its affine policy and diagnostics.
///
/// The policy is `u_k(x) = u[k] + gains[k]·(x − x[k])` (`x` are the states of the returned
/// trajectory); `feedforward` holds the last backward pass's step k (≈ 0 at convergence).
#[derive(Clone, Debug, PartialEq)]
pub struct Solution<const NX: usize, const NU: usize> {
    /// States x_0 … x_T (T + 1).
    pub x: Vec<SVector<f64, NX>>,
    /// Controls u_0 … u_{T−1} (T).
    pub u: Vec<SVector<f64, NU>>,
    /// Feedforward steps k_0 … k_{T−1} of the last backward pass.
    pub feedforward: Vec<SVector<f64, NU>>,
    /// Riccati feedback gains K_0 … K_{T−1} (NU × NX); clamped controls have zero rows.
    pub gains: Vec<SMatrix<f64, NU, NX>>,
    /// Total cost J of (x, u), without constraint terms.
    pub cost: f64,
    /// Largest violation of the path and terminal constraints, max(0, g) or |h| (constraint
    /// units; 0 without constraints).
    pub max_violation: f64,
    /// Rows per knot of the path and terminal constraints (the problem's constraints, in order).
    pub constraint_rows: usize,
    /// Constraint values c(x_k, u_k) per knot k = 0 … T, `constraint_rows` per knot (rows that
    /// do not apply at a knot are 0).
    pub constraint_values: Vec<f64>,
    /// Lagrange multipliers of those rows, same layout (≥ 0 for inequalities): the
    /// stationarity of J + Σ λᵀc holds at a converged solution.
    pub multipliers: Vec<f64>,
    /// Iterations (backward passes) run.
    pub iterations: usize,
    /// How the solve ended.
    pub status: Status,
    /// One entry per iteration.
    pub log: Vec<IterationLog>,
}

impl<const NX: usize, const NU: usize> Solution<NX, NU> {
    pub(crate) fn with_capacity(horizon: usize, iterations: usize, rows: usize) -> Self {
        Self {
            x: vec![SVector::zeros(); horizon + 1],
            u: vec![SVector::zeros(); horizon],
            feedforward: vec![SVector::zeros(); horizon],
            gains: vec![SMatrix::zeros(); horizon],
            cost: f64::NAN,
            max_violation: 0.0,
            constraint_rows: rows,
            constraint_values: vec![0.0; (horizon + 1) * rows],
            multipliers: vec![0.0; (horizon + 1) * rows],
            iterations: 0,
            status: Status::NotSolved,
            log: Vec::with_capacity(iterations + 1),
        }
    }

    /// True when the solve converged.
    pub fn converged(&self) -> bool {
        self.status.converged()
    }

    /// The multipliers of knot k (one per constraint row).
    pub fn multipliers_at(&self, k: usize) -> &[f64] {
        &self.multipliers[k * self.constraint_rows..(k + 1) * self.constraint_rows]
    }

    /// The constraint values of knot k.
    pub fn constraint_values_at(&self, k: usize) -> &[f64] {
        &self.constraint_values[k * self.constraint_rows..(k + 1) * self.constraint_rows]
    }

    /// max_k max_i |u_k,i|, in control units.
    pub fn max_abs_control(&self) -> f64 {
        self.u
            .iter()
            .flat_map(|u| u.iter())
            .fold(0.0, |m, v| m.max(v.abs()))
    }
}
