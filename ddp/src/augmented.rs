//! The augmented Lagrangian of the path and terminal constraints (Powell–Hestenes–Rockafellar,
//! as ALTRO uses it inside DDP; see `docs/constraints.md`).
//!
//! Per row c with multiplier λ ≥ 0 (inequality) or λ (equality) and penalty ρ:
//!
//! - inequality c ≤ 0: φ = (max(0, λ + ρc)² − λ²) / (2ρ), multiplier estimate μ = max(0, λ + ρc);
//! - equality c = 0:   φ = λc + ½ρc²,                   μ = λ + ρc.
//!
//! φ is added to the stage cost; its gradient is μ·∇c and its Gauss–Newton Hessian ρ∇c∇cᵀ
//! while μ > 0 (always, for equalities). The outer update is λ ← μ.

use nalgebra::SVector;
use sinew_costs::{CostDerivatives, TerminalDerivatives};

use crate::constraint::ConstraintKind;
use crate::problem::StageConstraint;

/// Workspace of the augmented Lagrangian, allocated once by the solver.
#[derive(Clone, Debug)]
pub(crate) struct AugmentedLagrangian<const NX: usize, const NU: usize> {
    /// Row offset of each constraint within one knot's block.
    pub(crate) offsets: Vec<usize>,
    /// Rows per knot (sum over the constraints).
    pub(crate) rows: usize,
    /// Constraint values along the trial trajectory ((T + 1) × rows).
    pub(crate) values_trial: Vec<f64>,
    /// Current penalty ρ.
    pub(crate) penalty: f64,
    d_x: Vec<SVector<f64, NX>>,
    d_u: Vec<SVector<f64, NU>>,
}

impl<const NX: usize, const NU: usize> AugmentedLagrangian<NX, NU> {
    pub(crate) fn new(constraints: &[StageConstraint<NX, NU>], horizon: usize) -> Self {
        let mut offsets = Vec::with_capacity(constraints.len());
        let mut rows = 0;
        for c in constraints {
            offsets.push(rows);
            rows += c.constraint.rows();
        }
        Self {
            offsets,
            rows,
            values_trial: vec![0.0; (horizon + 1) * rows],
            penalty: 1.0,
            d_x: vec![SVector::zeros(); rows],
            d_u: vec![SVector::zeros(); rows],
        }
    }

    /// The constraint values at knot k into `out` (one knot block); rows that do not apply at
    /// k are 0 (with a zero multiplier they add nothing).
    pub(crate) fn evaluate_knot(
        &self,
        constraints: &[StageConstraint<NX, NU>],
        horizon: usize,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut [f64],
    ) {
        for (c, &offset) in constraints.iter().zip(&self.offsets) {
            let block = &mut out[offset..offset + c.constraint.rows()];
            if c.knots.contains(k, horizon) {
                let u = if c.knots.uses_control() {
                    *u
                } else {
                    SVector::zeros()
                };
                c.constraint.evaluate(x, &u, block);
            } else {
                block.iter_mut().for_each(|v| *v = 0.0);
            }
        }
    }

    /// Σ φ over one knot block.
    pub(crate) fn penalty_of(
        &self,
        constraints: &[StageConstraint<NX, NU>],
        values: &[f64],
        multipliers: &[f64],
    ) -> f64 {
        let rho = self.penalty;
        let mut total = 0.0;
        for (c, &offset) in constraints.iter().zip(&self.offsets) {
            let kind = c.constraint.kind();
            for i in offset..offset + c.constraint.rows() {
                let (value, lambda) = (values[i], multipliers[i]);
                total += match kind {
                    ConstraintKind::Inequality => {
                        let mu = (lambda + rho * value).max(0.0);
                        (mu * mu - lambda * lambda) / (2.0 * rho)
                    }
                    ConstraintKind::Equality => lambda * value + 0.5 * rho * value * value,
                };
            }
        }
        total
    }

    /// Adds the derivatives of Σ φ at running knot k to `cd` (values are refreshed into
    /// `values`). Returns false on a non-finite Jacobian.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_running_derivatives(
        &mut self,
        constraints: &[StageConstraint<NX, NU>],
        horizon: usize,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        values: &mut [f64],
        multipliers: &[f64],
        cd: &mut CostDerivatives<NX, NU>,
    ) -> bool {
        let rho = self.penalty;
        for (c, &offset) in constraints.iter().zip(&self.offsets) {
            let rows = offset..offset + c.constraint.rows();
            if !c.knots.contains(k, horizon) {
                values[rows].iter_mut().for_each(|v| *v = 0.0);
                continue;
            }
            let uses_control = c.knots.uses_control();
            let u_eval = if uses_control { *u } else { SVector::zeros() };
            c.constraint.linearize(
                x,
                &u_eval,
                &mut values[rows.clone()],
                &mut self.d_x[rows.clone()],
                &mut self.d_u[rows.clone()],
            );
            let kind = c.constraint.kind();
            for i in rows {
                let (a_x, a_u) = (self.d_x[i], self.d_u[i]);
                if !(a_x.iter().all(|v| v.is_finite()) && a_u.iter().all(|v| v.is_finite())) {
                    return false;
                }
                let Some(mu) = estimate(kind, values[i], multipliers[i], rho) else {
                    continue;
                };
                cd.l_x += a_x * mu;
                cd.l_xx += a_x * a_x.transpose() * rho;
                if uses_control {
                    cd.l_u += a_u * mu;
                    cd.l_uu += a_u * a_u.transpose() * rho;
                    cd.l_ux += a_u * a_x.transpose() * rho;
                }
            }
        }
        true
    }

    /// The same at the terminal knot (u = 0, only x derivatives).
    pub(crate) fn add_terminal_derivatives(
        &mut self,
        constraints: &[StageConstraint<NX, NU>],
        horizon: usize,
        x: &SVector<f64, NX>,
        values: &mut [f64],
        multipliers: &[f64],
        td: &mut TerminalDerivatives<NX>,
    ) -> bool {
        let rho = self.penalty;
        for (c, &offset) in constraints.iter().zip(&self.offsets) {
            let rows = offset..offset + c.constraint.rows();
            if !c.knots.contains(horizon, horizon) {
                values[rows].iter_mut().for_each(|v| *v = 0.0);
                continue;
            }
            c.constraint.linearize(
                x,
                &SVector::zeros(),
                &mut values[rows.clone()],
                &mut self.d_x[rows.clone()],
                &mut self.d_u[rows.clone()],
            );
            let kind = c.constraint.kind();
            for i in rows {
                let a_x = self.d_x[i];
                if !a_x.iter().all(|v| v.is_finite()) {
                    return false;
                }
                let Some(mu) = estimate(kind, values[i], multipliers[i], rho) else {
                    continue;
                };
                td.l_x += a_x * mu;
                td.l_xx += a_x * a_x.transpose() * rho;
            }
        }
        true
    }

    /// λ ← μ on every row.
    pub(crate) fn update_multipliers(
        &self,
        constraints: &[StageConstraint<NX, NU>],
        values: &[f64],
        multipliers: &mut [f64],
    ) {
        let rho = self.penalty;
        for block in 0..values.len() / self.rows.max(1) {
            let base = block * self.rows;
            for (c, &offset) in constraints.iter().zip(&self.offsets) {
                let kind = c.constraint.kind();
                for i in base + offset..base + offset + c.constraint.rows() {
                    multipliers[i] = estimate(kind, values[i], multipliers[i], rho).unwrap_or(0.0);
                }
            }
        }
    }

    /// The largest violation (constraint units) and where: (violation, knot, constraint, row).
    pub(crate) fn max_violation(
        &self,
        constraints: &[StageConstraint<NX, NU>],
        values: &[f64],
    ) -> (f64, usize, usize, usize) {
        let mut worst = (0.0, 0, 0, 0);
        for knot in 0..values.len() / self.rows.max(1) {
            let base = knot * self.rows;
            for (index, (c, &offset)) in constraints.iter().zip(&self.offsets).enumerate() {
                let kind = c.constraint.kind();
                for row in 0..c.constraint.rows() {
                    let value = values[base + offset + row];
                    let violation = match kind {
                        ConstraintKind::Inequality => value.max(0.0),
                        ConstraintKind::Equality => value.abs(),
                    };
                    // NaN counts as the worst violation.
                    if violation > worst.0 || violation.is_nan() && !worst.0.is_nan() {
                        worst = (violation, knot, index, row);
                    }
                }
            }
        }
        worst
    }

    /// Zeroes the multipliers of rows that do not apply at their knot.
    pub(crate) fn mask_multipliers(
        &self,
        constraints: &[StageConstraint<NX, NU>],
        horizon: usize,
        multipliers: &mut [f64],
    ) {
        for k in 0..=horizon {
            let base = k * self.rows;
            for (c, &offset) in constraints.iter().zip(&self.offsets) {
                if !c.knots.contains(k, horizon) {
                    let rows = base + offset..base + offset + c.constraint.rows();
                    multipliers[rows].iter_mut().for_each(|v| *v = 0.0);
                }
            }
        }
    }
}

/// μ of one row, `None` when the row is inactive (inequality with λ + ρc ≤ 0).
#[inline]
fn estimate(kind: ConstraintKind, value: f64, lambda: f64, rho: f64) -> Option<f64> {
    let mu = lambda + rho * value;
    match kind {
        ConstraintKind::Equality => Some(mu),
        ConstraintKind::Inequality => (mu > 0.0).then_some(mu),
    }
}

/// Shifts per-knot blocks of `rows` entries `knots` forward: running knots 0 … T−1 take the
/// block of knot k + n (the last running knot repeating), the terminal block stays.
pub(crate) fn shift_blocks(values: &mut [f64], rows: usize, horizon: usize, knots: usize) {
    if rows == 0 || knots == 0 {
        return;
    }
    for k in 0..horizon {
        let source = (k + knots).min(horizon - 1);
        if source != k {
            values.copy_within(source * rows..(source + 1) * rows, k * rows);
        }
    }
}
