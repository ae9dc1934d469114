//! The optimal-control problem: dynamics, cost, horizon and control constraints.

use std::sync::Arc;

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use crate::{Constraint, Knots, ProblemError};

/// Box limits on the controls, the same at every knot: lower ≤ u ≤ upper (control units).
/// Infinite entries mean "no bound".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlBounds<const NU: usize> {
    /// Lower limits (−∞ for none).
    pub lower: SVector<f64, NU>,
    /// Upper limits (+∞ for none).
    pub upper: SVector<f64, NU>,
}

impl<const NU: usize> ControlBounds<NU> {
    /// lower ≤ u ≤ upper.
    pub fn new(lower: SVector<f64, NU>, upper: SVector<f64, NU>) -> Self {
        Self { lower, upper }
    }

    /// −limit ≤ u ≤ limit.
    pub fn symmetric(limit: SVector<f64, NU>) -> Self {
        Self {
            lower: -limit,
            upper: limit,
        }
    }

    /// No bound at all.
    pub fn unbounded() -> Self {
        Self {
            lower: SVector::repeat(f64::NEG_INFINITY),
            upper: SVector::repeat(f64::INFINITY),
        }
    }

    /// True when at least one limit is finite.
    pub fn is_active(&self) -> bool {
        self.lower
            .iter()
            .chain(self.upper.iter())
            .any(|b| b.is_finite())
    }

    /// Clamps u into the box.
    #[inline]
    pub fn clamp(&self, u: &SVector<f64, NU>) -> SVector<f64, NU> {
        u.zip_zip_map(&self.lower, &self.upper, |v, lo, hi| v.min(hi).max(lo))
    }

    pub(crate) fn validate(&self) -> Result<(), ProblemError> {
        for index in 0..NU {
            let (lower, upper) = (self.lower[index], self.upper[index]);
            if lower.is_nan() {
                return Err(ProblemError::NanBound {
                    index,
                    side: "lower",
                });
            }
            if upper.is_nan() {
                return Err(ProblemError::NanBound {
                    index,
                    side: "upper",
                });
            }
            if lower > upper || lower == f64::INFINITY || upper == f64::NEG_INFINITY {
                return Err(ProblemError::InvertedBounds {
                    index,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }
}

/// One general linear constraint on the controls: lower ≤ aᵀu ≤ upper (the same at every knot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearConstraint<const NU: usize> {
    /// Row a.
    pub row: SVector<f64, NU>,
    /// Lower limit (−∞ for none).
    pub lower: f64,
    /// Upper limit (+∞ for none).
    pub upper: f64,
}

/// A named path or terminal constraint and the knots it applies at.
#[derive(Clone, Debug)]
pub struct StageConstraint<const NX: usize, const NU: usize> {
    /// Name used in reports and errors (e.g. "spring deflection").
    pub name: String,
    /// Where it applies.
    pub knots: Knots,
    /// The rows.
    pub constraint: Arc<dyn Constraint<NX, NU>>,
}

/// An optimal-control problem: minimise Σ_{k<T} l(s + k, x_k, u_k) + l_T(s + T, x_T), with s
/// the [`start_knot`](Problem::start_knot) (0 unless moved), subject to
/// x_{k+1} = f(x_k, u_k), x_0 given, control bounds, optional general linear constraints
/// on u (e.g. a total current budget across two motors) and optional path and terminal
/// constraints g(x, u) ≤ 0, h(x, u) = 0 ([`Problem::with_constraint`], solved by an
/// augmented Lagrangian).
///
/// ```
/// use sinew_ddp::{ControlBounds, Problem};
/// use sinew_costs::QuadraticCost;
/// use sinew_dynamics::{models::Unicycle, SMatrix, SVector};
///
/// let cost = QuadraticCost::new(SMatrix::<f64, 3, 3>::identity() * 100.0, SMatrix::<f64, 2, 2>::identity())
///     .with_terminal(SMatrix::identity() * 100.0, SVector::zeros());
/// let problem = Problem::new(Unicycle::default(), cost, 20)
///     .with_bounds(ControlBounds::symmetric(SVector::from([1.0, 1.0])));
/// assert_eq!(problem.horizon(), 20);
/// ```
#[derive(Clone, Debug)]
pub struct Problem<D, C, const NX: usize, const NU: usize> {
    pub(crate) dynamics: D,
    pub(crate) cost: C,
    pub(crate) horizon: usize,
    pub(crate) start_knot: usize,
    pub(crate) bounds: ControlBounds<NU>,
    pub(crate) constraints: Vec<LinearConstraint<NU>>,
    pub(crate) path_constraints: Vec<StageConstraint<NX, NU>>,
}

impl<D, C, const NX: usize, const NU: usize> Problem<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// An unconstrained problem over `horizon` knots (T controls, T + 1 states).
    pub fn new(dynamics: D, cost: C, horizon: usize) -> Self {
        Self {
            dynamics,
            cost,
            horizon,
            start_knot: 0,
            bounds: ControlBounds::unbounded(),
            constraints: Vec::new(),
            path_constraints: Vec::new(),
        }
    }

    /// Adds box limits on u.
    pub fn with_bounds(mut self, bounds: ControlBounds<NU>) -> Self {
        self.bounds = bounds;
        self
    }

    /// Adds a general linear constraint lower ≤ aᵀu ≤ upper (solved with clarabel).
    pub fn with_linear_constraint(mut self, row: SVector<f64, NU>, lower: f64, upper: f64) -> Self {
        self.constraints
            .push(LinearConstraint { row, lower, upper });
        self
    }

    /// Adds a path or terminal constraint (inequality or equality rows, by its
    /// [`kind`](Constraint::kind)) applying at `knots`, named `name` in reports and errors.
    ///
    /// ```
    /// use sinew_ddp::{Knots, LinearRows, Problem};
    /// use sinew_costs::QuadraticCost;
    /// use sinew_dynamics::{models::Unicycle, SMatrix};
    ///
    /// let cost = QuadraticCost::<3, 2>::new(SMatrix::identity(), SMatrix::identity());
    /// let problem = Problem::new(Unicycle::default(), cost, 20)
    ///     .with_constraint("x range", Knots::States, LinearRows::state_range(0, -1.5, 0.5));
    /// assert_eq!(problem.path_constraints().len(), 1);
    /// ```
    pub fn with_constraint(
        mut self,
        name: impl Into<String>,
        knots: Knots,
        constraint: impl Constraint<NX, NU> + 'static,
    ) -> Self {
        self.path_constraints.push(StageConstraint {
            name: name.into(),
            knots,
            constraint: Arc::new(constraint),
        });
        self
    }

    /// The path and terminal constraints.
    pub fn path_constraints(&self) -> &[StageConstraint<NX, NU>] {
        &self.path_constraints
    }

    /// The horizon T (knots).
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Starts the horizon at absolute knot `start_knot` (default 0): knot k of the horizon is
    /// evaluated by the cost at `start_knot + k`, the terminal state at `start_knot + T`.
    /// [`Mpc`](crate::Mpc) moves it as time advances.
    ///
    /// ```
    /// use sinew_ddp::Problem;
    /// use sinew_costs::{StepReference, TrackingCost};
    /// use sinew_dynamics::{models::Unicycle, SMatrix, SVector};
    ///
    /// let goal = StepReference { before: SVector::zeros(), after: SVector::from([1.0, 0.0, 0.0]), step_knot: 30 };
    /// let cost = TrackingCost::<3, 2, _, _>::new(SMatrix::identity(), goal, SMatrix::identity(), SVector::zeros());
    /// // Knots 25..45 of the task: the goal moves at horizon knot 5.
    /// let problem = Problem::new(Unicycle::default(), cost, 20).with_start_knot(25);
    /// assert_eq!(problem.start_knot(), 25);
    /// ```
    pub fn with_start_knot(mut self, start_knot: usize) -> Self {
        self.start_knot = start_knot;
        self
    }

    /// The absolute knot of horizon knot 0.
    pub fn start_knot(&self) -> usize {
        self.start_knot
    }

    /// Moves the horizon's start to absolute knot `start_knot` (see
    /// [`with_start_knot`](Problem::with_start_knot)).
    pub fn set_start_knot(&mut self, start_knot: usize) {
        self.start_knot = start_knot;
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The dynamics, mutable (e.g. to change a known disturbance between MPC solves).
    pub fn dynamics_mut(&mut self) -> &mut D {
        &mut self.dynamics
    }

    /// The cost.
    pub fn cost(&self) -> &C {
        &self.cost
    }

    /// The cost, mutable (e.g. to change weights or replace a reference between MPC solves).
    pub fn cost_mut(&mut self) -> &mut C {
        &mut self.cost
    }

    /// The control bounds.
    pub fn bounds(&self) -> &ControlBounds<NU> {
        &self.bounds
    }

    /// The general linear constraints.
    pub fn constraints(&self) -> &[LinearConstraint<NU>] {
        &self.constraints
    }

    /// Checks the horizon, bounds and constraints.
    pub fn validate(&self) -> Result<(), ProblemError> {
        if self.horizon == 0 {
            return Err(ProblemError::ZeroHorizon);
        }
        self.bounds.validate()?;
        for (row, c) in self.constraints.iter().enumerate() {
            if let Some((index, value)) = c.row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ProblemError::InvalidConstraint {
                    row,
                    reason: format!("coefficient a[{index}] = {value} is not finite"),
                });
            }
            if c.lower.is_nan() || c.upper.is_nan() || c.lower > c.upper {
                return Err(ProblemError::InvalidConstraint {
                    row,
                    reason: format!("limits [{}, {}] are not an interval", c.lower, c.upper),
                });
            }
        }
        Ok(())
    }
}
