//! Projected-Newton QP with box constraints (Tassa, Mansard & Todorov, ICRA 2014, `boxQP.m`).
//!
//! Solves  min ½ xᵀHx + gᵀx  s.t.  lower ≤ x ≤ upper  on fixed-size matrices, without heap
//! allocation. The factor of the free block H_ff is returned so that DDP can compute feedback
//! gains on the free rows only (clamped rows get zero feedback).

use nalgebra::{Cholesky, SMatrix, SVector};

/// Tuning of [`solve_box_qp`]; the defaults are those of Tassa's `boxQP.m` (docs/reference.md §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxQpOptions {
    /// Maximum projected-Newton iterations (100).
    pub max_iterations: usize,
    /// Stop when the norm of the free gradient falls below this (1e-8).
    pub min_gradient: f64,
    /// Stop when the objective improves by less than this fraction of its value (1e-8).
    pub min_relative_improvement: f64,
    /// Step-length reduction factor of the Armijo search (0.6).
    pub step_decrease: f64,
    /// Smallest Armijo step before giving up (1e-22).
    pub min_step: f64,
    /// Armijo sufficient-decrease ratio (0.1).
    pub armijo: f64,
}

impl Default for BoxQpOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            min_gradient: 1e-8,
            min_relative_improvement: 1e-8,
            step_decrease: 0.6,
            min_step: 1e-22,
            armijo: 0.1,
        }
    }
}

/// How [`solve_box_qp`] ended; the numbers are `boxQP.m`'s result codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxQpStatus {
    /// −1: the free block of H is not positive definite.
    HessianNotPositiveDefinite,
    /// 0: the Newton direction is not a descent direction.
    NoDescent,
    /// 1: iteration limit reached.
    MaxIterations,
    /// 2: the Armijo search failed.
    LineSearchFailed,
    /// 3: no finite bound, the unconstrained Newton point was returned.
    Unconstrained,
    /// 4: the improvement fell below `min_relative_improvement`.
    SmallImprovement,
    /// 5: the free gradient fell below `min_gradient`.
    SmallGradient,
    /// 6: every dimension is clamped.
    AllClamped,
}

impl BoxQpStatus {
    /// `boxQP.m`'s numeric code.
    pub fn code(self) -> i32 {
        match self {
            Self::HessianNotPositiveDefinite => -1,
            Self::NoDescent => 0,
            Self::MaxIterations => 1,
            Self::LineSearchFailed => 2,
            Self::Unconstrained => 3,
            Self::SmallImprovement => 4,
            Self::SmallGradient => 5,
            Self::AllClamped => 6,
        }
    }

    /// True for the codes iLQG accepts (≥ 1): a usable solution.
    pub fn is_success(self) -> bool {
        self.code() >= 1
    }
}

/// The result of [`solve_box_qp`].
#[derive(Clone, Copy, Debug)]
pub struct BoxQpSolution<const N: usize> {
    /// The minimiser (within the box).
    pub x: SVector<f64, N>,
    /// `free[i]` is false when dimension i is clamped at a bound with the gradient pushing out.
    pub free: [bool; N],
    /// Cholesky factor of H with the clamped rows and columns replaced by the identity; solving
    /// with it on a right-hand side that is zero on clamped rows gives H_ff⁻¹ on the free block.
    pub free_factor: Option<Cholesky<f64, nalgebra::Const<N>>>,
    /// How the iteration ended.
    pub status: BoxQpStatus,
    /// Projected-Newton iterations used.
    pub iterations: usize,
}

impl<const N: usize> BoxQpSolution<N> {
    /// −H_ff⁻¹ B_f on the free rows, zero on the clamped rows: the feedback gain of DDP for
    /// B = Q_ux. Returns zeros when no factor is available (all clamped).
    pub fn free_solve<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let Some(factor) = &self.free_factor else {
            return SMatrix::zeros();
        };
        let mut rhs = *b;
        for (i, free) in self.free.iter().enumerate() {
            if !free {
                rhs.row_mut(i).fill(0.0);
            }
        }
        factor.solve_mut(&mut rhs);
        -rhs
    }
}

#[inline]
fn objective<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    x: &SVector<f64, N>,
) -> f64 {
    x.dot(g) + 0.5 * x.dot(&(h * x))
}

#[inline]
fn clamp<const N: usize>(
    x: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> SVector<f64, N> {
    x.zip_zip_map(lower, upper, |v, lo, hi| v.min(hi).max(lo))
}

/// H with clamped rows/columns replaced by the identity, factorised.
fn masked_factor<const N: usize>(
    h: &SMatrix<f64, N, N>,
    free: &[bool; N],
) -> Option<Cholesky<f64, nalgebra::Const<N>>> {
    let mut masked = *h;
    for i in 0..N {
        if !free[i] {
            masked.row_mut(i).fill(0.0);
            masked.column_mut(i).fill(0.0);
            masked[(i, i)] = 1.0;
        }
    }
    Cholesky::new(masked)
}

/// Minimises ½xᵀHx + gᵀx over lower ≤ x ≤ upper by projected Newton, warm-started at `x0`
/// (clamped into the box). Infinite bounds are allowed; H must be positive definite on the
/// free set (otherwise the status says so). Allocation-free.
///
/// ```
/// use sinew_ddp::{solve_box_qp, BoxQpOptions};
/// use nalgebra::{SMatrix, SVector};
///
/// // min ½(x₀² + x₁²) − 2x₀ − x₁ on [−1, 1]²: x₀ clamps at 1, x₁ = 1 exactly.
/// let h = SMatrix::<f64, 2, 2>::identity();
/// let g = SVector::from([-2.0, -0.5]);
/// let qp = solve_box_qp(&h, &g, &SVector::repeat(-1.0), &SVector::repeat(1.0), &SVector::zeros(), &BoxQpOptions::default());
/// assert!(qp.status.is_success());
/// assert_eq!(qp.x, SVector::from([1.0, 0.5]));
/// assert_eq!(qp.free, [false, true]);
/// ```
pub fn solve_box_qp<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
    x0: &SVector<f64, N>,
    options: &BoxQpOptions,
) -> BoxQpSolution<N> {
    let mut x = clamp(x0, lower, upper);
    for v in x.iter_mut() {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    let mut solution = BoxQpSolution {
        x,
        free: [true; N],
        free_factor: None,
        status: BoxQpStatus::MaxIterations,
        iterations: 0,
    };

    if lower.iter().chain(upper.iter()).all(|b| !b.is_finite()) {
        // No bound at all: one Newton step.
        solution.status = BoxQpStatus::Unconstrained;
        solution.free_factor = Cholesky::new(*h);
        match &solution.free_factor {
            Some(factor) => solution.x = -factor.solve(g),
            None => solution.status = BoxQpStatus::HessianNotPositiveDefinite,
        }
        return solution;
    }

    let mut value = objective(h, g, &x);
    let mut old_value = 0.0;
    let mut clamped = [false; N];
    for iteration in 0..options.max_iterations {
        solution.iterations = iteration + 1;
        if iteration > 0 && (old_value - value) < options.min_relative_improvement * old_value.abs()
        {
            solution.status = BoxQpStatus::SmallImprovement;
            break;
        }
        old_value = value;

        let gradient = g + h * x;
        let old_clamped = clamped;
        for i in 0..N {
            clamped[i] =
                (x[i] == lower[i] && gradient[i] > 0.0) || (x[i] == upper[i] && gradient[i] < 0.0);
        }
        let free = clamped.map(|c| !c);
        if clamped.iter().all(|&c| c) {
            solution.free = free;
            solution.free_factor = None;
            solution.status = BoxQpStatus::AllClamped;
            break;
        }
        if iteration == 0 || old_clamped != clamped {
            solution.free = free;
            solution.free_factor = masked_factor(h, &free);
            if solution.free_factor.is_none() {
                solution.status = BoxQpStatus::HessianNotPositiveDefinite;
                break;
            }
        }
        let free_gradient_norm = (0..N)
            .filter(|&i| free[i])
            .map(|i| gradient[i] * gradient[i])
            .sum::<f64>()
            .sqrt();
        if free_gradient_norm < options.min_gradient {
            solution.status = BoxQpStatus::SmallGradient;
            break;
        }

        // Newton step on the free set with the clamped values fixed: H_ff x_f = −(g + H_fc x_c).
        let x_clamped = SVector::<f64, N>::from_fn(|i, _| if clamped[i] { x[i] } else { 0.0 });
        let mut rhs = -(g + h * x_clamped);
        for i in 0..N {
            if clamped[i] {
                rhs[i] = 0.0;
            }
        }
        if let Some(factor) = &solution.free_factor {
            factor.solve_mut(&mut rhs);
        }
        let search =
            SVector::<f64, N>::from_fn(|i, _| if clamped[i] { 0.0 } else { rhs[i] - x[i] });
        let slope = search.dot(&gradient);
        if slope >= 0.0 {
            solution.status = BoxQpStatus::NoDescent;
            break;
        }

        // Projected Armijo search.
        let mut step = 1.0;
        let mut candidate = clamp(&(x + search * step), lower, upper);
        let mut candidate_value = objective(h, g, &candidate);
        let mut failed = false;
        while (candidate_value - value) / (step * slope) < options.armijo {
            step *= options.step_decrease;
            candidate = clamp(&(x + search * step), lower, upper);
            candidate_value = objective(h, g, &candidate);
            if step < options.min_step {
                failed = true;
                break;
            }
        }
        if failed {
            solution.status = BoxQpStatus::LineSearchFailed;
            break;
        }
        x = candidate;
        value = candidate_value;
        if iteration + 1 == options.max_iterations {
            solution.status = BoxQpStatus::MaxIterations;
        }
    }
    solution.x = x;
    solution
}
