//! Stage QPs with general linear constraints on u, solved with clarabel.
//!
//! min ½δᵀHδ + gᵀδ  s.t.  lower − u ≤ δ ≤ upper − u,  c_lo − aᵀu ≤ aᵀδ ≤ c_hi − aᵀu.
//! The feedback gain is the constrained Newton step on the null space of the active
//! constraints: K = −(P H P + (I − P))⁻¹ P Q_ux with P the projector onto that null space, so
//! an active constraint stays active to first order and a clamped bound gets zero feedback.
//!
//! clarabel works on heap-allocated sparse data: this path allocates per stage QP.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{SMatrix, SVector};

use crate::problem::{ControlBounds, LinearConstraint};

/// One inequality row aᵀu ≤ b of the stacked constraint set.
#[derive(Clone, Copy, Debug)]
struct Row<const NU: usize> {
    normal: SVector<f64, NU>,
    limit: f64,
}

#[derive(Clone, Debug)]
pub(crate) struct LinearQp<const NU: usize> {
    rows: Vec<Row<NU>>,
}

/// Slack below which a constraint counts as active (relative to max(1, |b|)).
const ACTIVE_TOLERANCE: f64 = 1e-7;

impl<const NU: usize> LinearQp<NU> {
    pub(crate) fn new(bounds: &ControlBounds<NU>, constraints: &[LinearConstraint<NU>]) -> Self {
        let mut rows = Vec::new();
        for i in 0..NU {
            let e = SVector::<f64, NU>::from_fn(|j, _| if i == j { 1.0 } else { 0.0 });
            if bounds.upper[i].is_finite() {
                rows.push(Row {
                    normal: e,
                    limit: bounds.upper[i],
                });
            }
            if bounds.lower[i].is_finite() {
                rows.push(Row {
                    normal: -e,
                    limit: -bounds.lower[i],
                });
            }
        }
        for c in constraints {
            if c.upper.is_finite() {
                rows.push(Row {
                    normal: c.row,
                    limit: c.upper,
                });
            }
            if c.lower.is_finite() {
                rows.push(Row {
                    normal: -c.row,
                    limit: -c.lower,
                });
            }
        }
        Self { rows }
    }

    /// min ½δᵀHδ + gᵀδ subject to the constraints at u + δ; the step δ and the indices of the
    /// active rows, or None if clarabel does not solve it.
    fn solve_step(
        &self,
        h: &SMatrix<f64, NU, NU>,
        g: &SVector<f64, NU>,
        u: &SVector<f64, NU>,
    ) -> Option<(SVector<f64, NU>, Vec<usize>)> {
        // P: upper triangle of H, column by column.
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for j in 0..NU {
            for i in 0..=j {
                rowval.push(i);
                nzval.push(h[(i, j)]);
            }
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(NU, NU, colptr, rowval, nzval);
        let m = self.rows.len();
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for j in 0..NU {
            for (i, row) in self.rows.iter().enumerate() {
                if row.normal[j] != 0.0 {
                    rowval.push(i);
                    nzval.push(row.normal[j]);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, NU, colptr, rowval, nzval);
        let b: Vec<f64> = self
            .rows
            .iter()
            .map(|r| r.limit - r.normal.dot(u))
            .collect();
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .build()
            .ok()?;
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        let mut solver = DefaultSolver::new(&p, g.as_slice(), &a, &b, &cones, settings).ok()?;
        solver.solve();
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return None;
        }
        let step = SVector::<f64, NU>::from_column_slice(&solver.solution.x);
        let active = (0..m)
            .filter(|&i| {
                let slack = b[i] - self.rows[i].normal.dot(&step);
                slack <= ACTIVE_TOLERANCE * b[i].abs().max(1.0)
            })
            .collect();
        Some((step, active))
    }

    /// The stage step and gain, or None when the QP fails (the backward pass then raises λ).
    pub(crate) fn solve<const NX: usize>(
        &mut self,
        q_uu: &SMatrix<f64, NU, NU>,
        q_u: &SVector<f64, NU>,
        q_ux: &SMatrix<f64, NU, NX>,
        u: &SVector<f64, NU>,
    ) -> Option<(SVector<f64, NU>, SMatrix<f64, NU, NX>)> {
        // Q_uu must be positive definite for the step to be a minimum.
        q_uu.cholesky()?;
        let (step, active) = self.solve_step(q_uu, q_u, u)?;
        let projector = self.null_space_projector(&active);
        let complement = SMatrix::<f64, NU, NU>::identity() - projector;
        let reduced = projector * q_uu * projector + complement;
        let gain = -reduced.cholesky()?.solve(&(projector * q_ux));
        Some((step, gain))
    }

    /// Projector onto the null space of the active rows (Gram–Schmidt on their normals).
    fn null_space_projector(&self, active: &[usize]) -> SMatrix<f64, NU, NU> {
        let mut basis: [SVector<f64, NU>; NU] = [SVector::zeros(); NU];
        let mut rank = 0;
        for &i in active {
            let mut v = self.rows[i].normal;
            for b in &basis[..rank] {
                v -= b * b.dot(&v);
            }
            let norm = v.norm();
            if norm > 1e-10 && rank < NU {
                basis[rank] = v / norm;
                rank += 1;
            }
        }
        let mut projector = SMatrix::<f64, NU, NU>::identity();
        for b in &basis[..rank] {
            projector -= b * b.transpose();
        }
        projector
    }

    /// The feasible point nearest to u (u itself when feasible).
    pub(crate) fn project_feasible(&self, u: &SVector<f64, NU>) -> SVector<f64, NU> {
        if self.is_feasible(u) {
            return *u;
        }
        match self.solve_step(&SMatrix::identity(), &SVector::zeros(), u) {
            Some((step, _)) => u + step,
            None => *u,
        }
    }

    fn is_feasible(&self, u: &SVector<f64, NU>) -> bool {
        self.rows
            .iter()
            .all(|r| r.normal.dot(u) <= r.limit + 1e-12 * r.limit.abs().max(1.0))
    }

    /// u + step + β·feedback with the largest β ∈ [0, 1] that keeps every constraint: u + step
    /// is feasible (a convex combination of feasible points), so β = 0 always is.
    pub(crate) fn feasible_update(
        &self,
        u: &SVector<f64, NU>,
        step: &SVector<f64, NU>,
        feedback: &SVector<f64, NU>,
    ) -> SVector<f64, NU> {
        let base = u + step;
        let mut beta: f64 = 1.0;
        for r in &self.rows {
            let slack = r.limit - r.normal.dot(&base);
            let rate = r.normal.dot(feedback);
            if rate > 0.0 {
                beta = beta.min((slack.max(0.0)) / rate);
            }
        }
        base + feedback * beta
    }
}
