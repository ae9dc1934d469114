//! The benchmark problems of `sinew bench`, defined exactly as in the anchor measurements
//! (`shared/anchors/results.md`): crocoddyl's unicycle (with and without |u| ≤ 1), crocoddyl's
//! default `ActionModelLQR(4, 1)`, the flexible-joint actuator problems B and C (B optionally
//! with a spring-deflection limit), and a constrained point mass whose truth is one sparse QP
//! (`docs/constraints.md`).
//!
//! All costs are summed over knots with no dt factor, x0 as in the anchors, zero initial
//! controls.

use std::time::Instant;

use serde::Serialize;
use sinew::costs::{Cost, QuadraticCost, TrackingCost};
use sinew::ddp::{
    ControlBounds, Knots, LinearRows, Mode, Options, Problem, ProblemError, SolveError, Solver,
    WarmStart,
};
use sinew::dynamics::models::{LinearDynamics, Unicycle};
use sinew::dynamics::{
    ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, SMatrix, SVector, Sampled, Scalar,
};

/// The problems `sinew bench` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchProblem {
    /// crocoddyl unicycle, x0 = [−1, −1, 1], l = ½‖10x‖² + ½‖u‖², l_T = ½‖10x‖², dt = 0.1 s.
    Unicycle,
    /// The same with −1 ≤ u ≤ 1.
    UnicycleBoxed,
    /// crocoddyl `ActionModelLQR(4, 1)` defaults, x0 = 0.
    Lqr,
    /// Actuator problem B: dt = 1e-4 s, T = 1000, q_ref = 0.05 rad, |i| ≤ 10 A.
    ActuatorB,
    /// Actuator problem C: problem A's weights with B's numerics, q_ref = 1 rad.
    ActuatorC,
    /// A double integrator in the plane with state limits on knots 1..T and |u_i| ≤ 2
    /// ([`point_mass_problem`]).
    PointMassConstrained,
}

impl BenchProblem {
    /// Every problem, in CLI order.
    pub const ALL: [BenchProblem; 6] = [
        Self::Unicycle,
        Self::UnicycleBoxed,
        Self::Lqr,
        Self::ActuatorB,
        Self::ActuatorC,
        Self::PointMassConstrained,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unicycle => "unicycle",
            Self::UnicycleBoxed => "unicycle-boxed",
            Self::Lqr => "lqr",
            Self::ActuatorB => "actuator-b",
            Self::ActuatorC => "actuator-c",
            Self::PointMassConstrained => "point-mass-constrained",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The solver mode `sinew bench` uses unless told otherwise: full DDP for the boxed
    /// unicycle (iLQR converges linearly there: ~470 iterations against ~35), iLQR elsewhere.
    pub fn default_mode(self) -> Mode {
        match self {
            Self::UnicycleBoxed => Mode::FullDdp,
            _ => Mode::IterativeLqr,
        }
    }

    /// The horizon the anchors use by default.
    pub fn default_horizon(self) -> usize {
        match self {
            Self::Unicycle | Self::UnicycleBoxed | Self::Lqr | Self::PointMassConstrained => 100,
            Self::ActuatorB | Self::ActuatorC => 1000,
        }
    }
}

/// Timings and result of repeated cold-start solves (`sinew bench --json` prints this).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// Problem name.
    pub problem: String,
    /// Horizon T (knots).
    pub horizon: usize,
    /// "ilqr" or "ddp".
    pub mode: String,
    /// Iterations (backward passes) of one solve.
    pub iterations: usize,
    /// Final cost.
    pub cost: f64,
    /// Whether the solve converged.
    pub converged: bool,
    /// How the solve ended.
    pub status: String,
    /// Median wall time of one solve (µs).
    pub median_us: f64,
    /// Fastest solve (µs).
    pub min_us: f64,
    /// median_us / iterations (µs).
    pub us_per_iteration: f64,
    /// max |u| over the solution (control units).
    pub max_abs_u: f64,
    /// Largest violation of the path and terminal constraints (their units; 0 without).
    pub max_violation: f64,
    /// Solves timed.
    pub repeat: usize,
}

/// Either error of a benchmark run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The problem or options are invalid.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// crocoddyl's unicycle cost: ½‖10x‖² + ½‖u‖², terminal ½‖10x‖².
pub fn unicycle_cost() -> QuadraticCost<3, 2> {
    QuadraticCost::new(SMatrix::identity() * 100.0, SMatrix::identity())
        .with_terminal(SMatrix::identity() * 100.0, SVector::zeros())
}

/// crocoddyl's unicycle problem over `horizon` knots (optionally |u| ≤ 1).
pub fn unicycle_problem(
    horizon: usize,
    boxed: bool,
) -> Problem<Unicycle, QuadraticCost<3, 2>, 3, 2> {
    let problem = Problem::new(Unicycle::default(), unicycle_cost(), horizon);
    if boxed {
        problem.with_bounds(ControlBounds::symmetric(SVector::from([1.0, 1.0])))
    } else {
        problem
    }
}

/// The unicycle's initial state [−1, −1, 1].
pub const UNICYCLE_X0: [f64; 3] = [-1.0, -1.0, 1.0];

/// crocoddyl's `ActionModelLQR(4, 1)`: A = I, B = [1 0 0 0]ᵀ, f = 0, Q = I, R = I, N = 0,
/// q = 1, r = 1; the terminal node uses ½xᵀQx + qᵀx.
pub fn lqr_problem(horizon: usize) -> Problem<LinearDynamics<4, 1>, QuadraticCost<4, 1>, 4, 1> {
    let dynamics = LinearDynamics::new(SMatrix::identity(), SMatrix::identity(), SVector::zeros());
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity())
        .with_linear(SVector::repeat(1.0), SVector::repeat(1.0))
        .with_terminal(SMatrix::identity(), SVector::repeat(1.0));
    Problem::new(dynamics, cost, horizon)
}

/// The flexible-joint actuator of the anchors (`actuator.py`), x = [θm (rad), ωm (rad/s),
/// q (rad), v (rad/s)], u = [i (A)]:
///
/// J_M ω̇m = μK_T i − (k/R)(θm/R − q) − d_M ωm − C_f tanh(c_f ωm),  J_L v̇ = k(θm/R − q) − d_L v.
///
/// A separate transcription of the paper's eq. (1) rather than
/// [`ScrewCableSea`](sinew::actuators::ScrewCableSea): the anchors time exactly this arithmetic
/// (their `actuator.py`: tanh friction, no switchable effects), so both sides solve the same problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlexibleJoint {
    /// Motor inertia J_M (kg·m²).
    pub motor_inertia: f64,
    /// Load inertia J_L (kg·m²).
    pub load_inertia: f64,
    /// Spring stiffness k (N·m/rad, joint side).
    pub stiffness: f64,
    /// Reduction ratio R (–).
    pub reduction: f64,
    /// Motor viscous friction d_M (N·m·s/rad).
    pub motor_damping: f64,
    /// Load viscous friction d_L (N·m·s/rad).
    pub load_damping: f64,
    /// Coulomb friction C_f (N·m).
    pub coulomb_friction: f64,
    /// Sharpness c_f of the tanh sign (s/rad).
    pub friction_sharpness: f64,
    /// Torque constant K_T (N·m/A).
    pub torque_constant: f64,
    /// Efficiency μ (–).
    pub efficiency: f64,
}

impl FlexibleJoint {
    /// The anchors' parameter set with friction sharpness `c_f` (s/rad).
    pub fn anchors(friction_sharpness: f64) -> Self {
        Self {
            motor_inertia: 1.38e-5,
            load_inertia: 8.5e-4,
            stiffness: 588.0,
            reduction: 96.1,
            motor_damping: 0.003,
            load_damping: 0.278,
            coulomb_friction: 0.1,
            friction_sharpness,
            torque_constant: 60.3e-3,
            efficiency: 0.78,
        }
    }
}

impl ContinuousDynamics<4, 1> for FlexibleJoint {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let deflection = x[0] * (1.0 / self.reduction) - x[2];
        let motor_torque = u[0] * (self.efficiency * self.torque_constant)
            - deflection * (self.stiffness / self.reduction)
            - x[1] * self.motor_damping
            - sinew::dynamics::math::tanh(x[1] * self.friction_sharpness) * self.coulomb_friction;
        let load_torque = deflection * self.stiffness - x[3] * self.load_damping;
        SVector::from([
            x[1],
            motor_torque * (1.0 / self.motor_inertia),
            x[3],
            load_torque * (1.0 / self.load_inertia),
        ])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }
}

/// Weights of an actuator problem (results.md table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorWeights {
    /// Joint reference q_ref (rad).
    pub q_ref: f64,
    /// Running weight on (q − q_ref)².
    pub w_q: f64,
    /// Running weight on i².
    pub w_u: f64,
    /// Terminal weight on (q_T − q_ref)².
    pub w_q_terminal: f64,
    /// Terminal weight on v_T² + (ωm,T/R)².
    pub w_v: f64,
}

/// The actuator cost l = w_q(q − q_ref)² + w_u i², l_T = w_qT(q − q_ref)² + w_v(v² + (ωm/R)²)
/// as a [`TrackingCost`] (½ · 2w weights).
pub fn actuator_cost(
    weights: ActuatorWeights,
    reduction: f64,
) -> TrackingCost<4, 1, SVector<f64, 4>, SVector<f64, 1>> {
    let w = weights;
    TrackingCost::new(
        SMatrix::from_diagonal(&SVector::from([0.0, 0.0, 2.0 * w.w_q, 0.0])),
        SVector::from([0.0, 0.0, w.q_ref, 0.0]),
        SMatrix::from_element(2.0 * w.w_u),
        SVector::zeros(),
    )
    .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([
        0.0,
        2.0 * w.w_v / (reduction * reduction),
        2.0 * w.w_q_terminal,
        2.0 * w.w_v,
    ])))
}

/// The actuator problem type.
pub type ActuatorProblem = Problem<
    Discretized<FlexibleJoint, ExplicitEuler>,
    TrackingCost<4, 1, SVector<f64, 4>, SVector<f64, 1>>,
    4,
    1,
>;

/// Actuator problem B (`c_f = 1`, dt = 1e-4 s, q_ref = 0.05 rad) or C (q_ref = 1 rad, A's
/// weights), explicit Euler, |i| ≤ 10 A.
pub fn actuator_problem(horizon: usize, problem_c: bool) -> ActuatorProblem {
    let model = FlexibleJoint::anchors(1.0);
    let weights = if problem_c {
        ActuatorWeights {
            q_ref: 1.0,
            w_q: 1e3,
            w_u: 1e-2,
            w_q_terminal: 1e3,
            w_v: 1e1,
        }
    } else {
        ActuatorWeights {
            q_ref: 0.05,
            w_q: 1e4,
            w_u: 1e-3,
            w_q_terminal: 1e4,
            w_v: 1e2,
        }
    };
    let cost = actuator_cost(weights, model.reduction);
    Problem::new(Discretized::new(model, ExplicitEuler, 1e-4), cost, horizon)
        .with_bounds(ControlBounds::symmetric(SVector::from([10.0])))
}

/// Actuator problem B with the spring-deflection limit |θm/R − q| ≤ `limit` (rad) on knots
/// 1..T (its unconstrained peak deflection is 7.6e-4 rad).
pub fn actuator_b_deflection_problem(horizon: usize, limit: f64) -> ActuatorProblem {
    let reduction = FlexibleJoint::anchors(1.0).reduction;
    actuator_problem(horizon, false).with_constraint(
        "spring deflection",
        Knots::States,
        LinearRows::spring_deflection(0, 2, reduction, limit),
    )
}

/// Step of the point mass (s).
pub const POINT_MASS_DT: f64 = 0.05;

/// The point mass's goal x_g = [px, py, vx, vy] (m, m/s).
pub const POINT_MASS_GOAL: [f64; 4] = [1.0, 0.5, 0.0, 0.0];

/// The point-mass problem type.
pub type PointMassProblem = Problem<
    Sampled<LinearDynamics<4, 2>>,
    TrackingCost<4, 2, SVector<f64, 4>, SVector<f64, 2>>,
    4,
    2,
>;

/// x⁺ = A x + B u of a double integrator in the plane, x = [px, py, vx, vy] (m, m/s), u = [ax, ay]
/// (m/s²), exact over dt: p⁺ = p + dt·v + ½dt²·a, v⁺ = v + dt·a.
pub fn point_mass_dynamics(dt: f64) -> LinearDynamics<4, 2> {
    let mut a = SMatrix::<f64, 4, 4>::identity();
    a[(0, 2)] = dt;
    a[(1, 3)] = dt;
    let mut b = SMatrix::<f64, 4, 2>::zeros();
    b[(0, 0)] = 0.5 * dt * dt;
    b[(1, 1)] = 0.5 * dt * dt;
    b[(2, 0)] = dt;
    b[(3, 1)] = dt;
    LinearDynamics::new(a, b, SVector::zeros())
}

/// The constrained point mass: dt = 0.05 s, x0 = 0, running cost
/// ½(x − x_g)ᵀdiag(1, 1, 0.1, 0.1)(x − x_g) + ½uᵀ(0.01 I)u, terminal
/// ½(x − x_g)ᵀdiag(100, 100, 10, 10)(x − x_g), x_g = [1, 0.5, 0, 0]; on knots 1..T
/// px ≤ 0.6 m, py ≤ 0.3 m, |vx| ≤ 0.4 m/s (one constraint "state limits", rows px, py, vx ≤,
/// −vx ≤); |u_i| ≤ 2 m/s² (box). The goal lies outside the limits, so px and py end on them.
pub fn point_mass_problem(horizon: usize) -> PointMassProblem {
    let goal = SVector::from(POINT_MASS_GOAL);
    let cost = TrackingCost::new(
        SMatrix::from_diagonal(&SVector::from([1.0, 1.0, 0.1, 0.1])),
        goal,
        SMatrix::identity() * 0.01,
        SVector::zeros(),
    )
    .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([
        100.0, 100.0, 10.0, 10.0,
    ])));
    let e = |i: usize| SVector::<f64, 4>::from_fn(|j, _| if i == j { 1.0 } else { 0.0 });
    let z = SVector::<f64, 2>::zeros();
    let limits = LinearRows::inequalities(&[
        (e(0), z, f64::NEG_INFINITY, 0.6),
        (e(1), z, f64::NEG_INFINITY, 0.3),
        (e(2), z, -0.4, 0.4),
    ]);
    let dynamics = Sampled::new(point_mass_dynamics(POINT_MASS_DT), POINT_MASS_DT);
    Problem::new(dynamics, cost, horizon)
        .with_bounds(ControlBounds::symmetric(SVector::from([2.0, 2.0])))
        .with_constraint("state limits", Knots::States, limits)
}

/// Times `repeat` cold-start solves (zero controls) of `problem` from `x0` in one process.
pub fn time_solves<D, C, const NX: usize, const NU: usize>(
    name: &str,
    problem: Problem<D, C, NX, NU>,
    x0: SVector<f64, NX>,
    options: Options,
    repeat: usize,
) -> Result<BenchReport, BenchError>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    let horizon = problem.horizon();
    let mode = match options.mode {
        Mode::IterativeLqr => "ilqr",
        Mode::FullDdp => "ddp",
    };
    let mut solver = Solver::new(problem, options)?;
    solver.solve(&x0, WarmStart::Zeros)?; // warm-up: page in code and data
    let mut times = Vec::with_capacity(repeat.max(1));
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        solver.solve(&x0, WarmStart::Zeros)?;
        times.push(start.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    let median = if times.len() % 2 == 1 {
        times[times.len() / 2]
    } else {
        0.5 * (times[times.len() / 2 - 1] + times[times.len() / 2])
    };
    let s = solver.solution();
    Ok(BenchReport {
        problem: name.to_string(),
        horizon,
        mode: mode.to_string(),
        iterations: s.iterations,
        cost: s.cost,
        converged: s.converged(),
        status: format!("{:?}", s.status),
        median_us: median,
        min_us: times[0],
        us_per_iteration: median / s.iterations.max(1) as f64,
        max_abs_u: s.max_abs_control(),
        max_violation: s.max_violation,
        repeat: times.len(),
    })
}

/// Runs one benchmark problem with the default [`Options`] in its default mode.
pub fn run(
    problem: BenchProblem,
    horizon: usize,
    repeat: usize,
) -> Result<BenchReport, BenchError> {
    let options = Options {
        mode: problem.default_mode(),
        ..Options::default()
    };
    run_with(problem, horizon, repeat, options, None)
}

/// Runs one benchmark problem with the given options; `deflection_limit` (rad) adds the
/// spring-deflection limit to actuator B ([`actuator_b_deflection_problem`]).
pub fn run_with(
    problem: BenchProblem,
    horizon: usize,
    repeat: usize,
    options: Options,
    deflection_limit: Option<f64>,
) -> Result<BenchReport, BenchError> {
    let name = problem.name();
    match problem {
        BenchProblem::Unicycle | BenchProblem::UnicycleBoxed => time_solves(
            name,
            unicycle_problem(horizon, problem == BenchProblem::UnicycleBoxed),
            SVector::from(UNICYCLE_X0),
            options,
            repeat,
        ),
        BenchProblem::Lqr => time_solves(
            name,
            lqr_problem(horizon),
            SVector::zeros(),
            options,
            repeat,
        ),
        BenchProblem::ActuatorB if deflection_limit.is_some() => time_solves(
            name,
            actuator_b_deflection_problem(horizon, deflection_limit.unwrap_or(f64::INFINITY)),
            SVector::zeros(),
            options,
            repeat,
        ),
        BenchProblem::ActuatorB | BenchProblem::ActuatorC => time_solves(
            name,
            actuator_problem(horizon, problem == BenchProblem::ActuatorC),
            SVector::zeros(),
            options,
            repeat,
        ),
        BenchProblem::PointMassConstrained => time_solves(
            name,
            point_mass_problem(horizon),
            SVector::zeros(),
            options,
            repeat,
        ),
    }
}
