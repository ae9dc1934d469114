//! Bad input gets an error that names the value; non-finite evaluations during a solve are
//! reported with their knot and quantity, and the last valid trajectory stays available.

use nalgebra::{SMatrix, SVector};
use sinew_costs::QuadraticCost;
use sinew_ddp::{
    ControlBounds, Options, Problem, ProblemError, Quantity, SolveError, Solver, Status, WarmStart,
};
use sinew_dynamics::{models::LinearDynamics, Dynamics, Scalar};

fn lq(horizon: usize) -> Problem<LinearDynamics<2, 1>, QuadraticCost<2, 1>, 2, 1> {
    let a = SMatrix::<f64, 2, 2>::from_row_slice(&[1.0, 0.1, 0.0, 1.0]);
    let b = SMatrix::<f64, 2, 1>::from_column_slice(&[0.0, 0.1]);
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1)
        .with_terminal(SMatrix::identity() * 10.0, SVector::zeros());
    Problem::new(LinearDynamics::new(a, b, SVector::zeros()), cost, horizon)
}

#[test]
fn zero_horizon_is_rejected() {
    let err = Solver::new(lq(0), Options::default()).err().unwrap();
    assert_eq!(err, ProblemError::ZeroHorizon);
    assert!(err.to_string().contains("horizon"));
}

#[test]
fn inverted_and_nan_bounds_are_rejected_by_index() {
    let bounds = ControlBounds::new(SVector::from([2.0]), SVector::from([1.0]));
    let err = Solver::new(lq(10).with_bounds(bounds), Options::default())
        .err()
        .unwrap();
    assert_eq!(
        err,
        ProblemError::InvertedBounds {
            index: 0,
            lower: 2.0,
            upper: 1.0
        }
    );
    assert!(err.to_string().contains("u[0]") && err.to_string().contains('2'));

    let bounds = ControlBounds::new(SVector::from([f64::NAN]), SVector::from([1.0]));
    let err = Solver::new(lq(10).with_bounds(bounds), Options::default())
        .err()
        .unwrap();
    assert_eq!(
        err,
        ProblemError::NanBound {
            index: 0,
            side: "lower"
        }
    );

    let bounds = ControlBounds::new(
        SVector::from([f64::INFINITY]),
        SVector::from([f64::INFINITY]),
    );
    assert!(matches!(
        Solver::new(lq(10).with_bounds(bounds), Options::default()),
        Err(ProblemError::InvertedBounds { .. })
    ));
}

#[test]
fn bad_options_are_rejected_by_name() {
    let options = Options {
        step_lengths: vec![1.0, 2.0],
        ..Options::default()
    };
    let err = Solver::new(lq(10), options).err().unwrap();
    assert!(
        matches!(err, ProblemError::InvalidOption { name: "step_lengths", value, .. } if value == 2.0)
    );
    let mut options = Options::default();
    options.regularization.factor = 0.5;
    assert!(matches!(
        Solver::new(lq(10), options),
        Err(ProblemError::InvalidOption {
            name: "regularization.factor",
            ..
        })
    ));
}

#[test]
fn bad_linear_constraint_is_rejected_by_row() {
    let problem = lq(10).with_linear_constraint(SVector::from([f64::NAN]), -1.0, 1.0);
    let err = Solver::new(problem, Options::default()).err().unwrap();
    assert!(matches!(
        err,
        ProblemError::InvalidConstraint { row: 0, .. }
    ));
    assert!(err.to_string().contains("NaN"));
}

#[test]
fn non_finite_initial_state_and_warm_start_are_rejected() {
    let mut solver = Solver::new(lq(10), Options::default()).unwrap();
    let err = solver
        .solve(&SVector::from([0.0, f64::INFINITY]), WarmStart::Zeros)
        .unwrap_err();
    assert_eq!(
        err,
        SolveError::NonFiniteInitialState {
            index: 1,
            value: f64::INFINITY
        }
    );

    let mut controls = vec![SVector::from([0.0]); 10];
    controls[7][0] = f64::NAN;
    let err = solver
        .solve(&SVector::zeros(), WarmStart::Controls(&controls))
        .unwrap_err();
    assert!(matches!(
        err,
        SolveError::NonFiniteWarmStart {
            knot: 7,
            index: 0,
            ..
        }
    ));
    assert!(err.to_string().contains("u[7][0]"));

    let err = solver
        .solve(&SVector::zeros(), WarmStart::Controls(&controls[..3]))
        .unwrap_err();
    assert_eq!(
        err,
        SolveError::WarmStartLength {
            got: 3,
            expected: 10
        }
    );
}

/// x⁺ = x + 0.1·u with a singularity: the step is NaN once |x| > 1.
struct Singular;
impl Dynamics<1, 1> for Singular {
    fn step<S: Scalar>(&self, x: &SVector<S, 1>, u: &SVector<S, 1>) -> SVector<S, 1> {
        // sqrt(1 − x²) is NaN beyond |x| = 1.
        SVector::from([x[0] + u[0] * 0.1 + (S::from(1.0) - x[0] * x[0]).sqrt() * 1e-3])
    }
}

fn singular_cost(target: f64) -> QuadraticCost<1, 1> {
    QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 1e-3)
        .with_linear(SVector::from([-target]), SVector::zeros())
        .with_terminal(
            SMatrix::identity() * 100.0,
            SVector::from([-100.0 * target]),
        )
}

#[test]
fn nan_in_the_initial_rollout_names_the_knot() {
    let mut solver = Solver::new(
        Problem::new(Singular, singular_cost(0.5), 20),
        Options::default(),
    )
    .unwrap();
    let controls = vec![SVector::from([2.0]); 20]; // x grows by 0.2 per knot: NaN after 1.0
    let err = solver
        .solve(&SVector::zeros(), WarmStart::Controls(&controls))
        .unwrap_err();
    match err {
        SolveError::NonFinite {
            knot,
            quantity,
            phase,
        } => {
            assert!((5..=6).contains(&knot), "knot {knot}");
            assert_eq!(quantity, Quantity::State);
            assert_eq!(phase, "initial rollout");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn nan_trial_steps_are_rejected_and_the_solve_succeeds() {
    // Targeting x = 0.95 near the singularity: full Newton steps overshoot into NaN, the line
    // search backs off, and the solve converges inside the valid region.
    let mut solver = Solver::new(
        Problem::new(Singular, singular_cost(0.95), 30),
        Options::default(),
    )
    .unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);
    assert!(s.x.iter().all(|x| x[0].is_finite() && x[0].abs() <= 1.0));
    assert!(
        s.log.iter().any(|l| l.step_length < 1.0),
        "the line search must have backed off"
    );
}

/// A model whose Jacobian is NaN at some state, though the step itself is finite there.
struct BadJacobian;
impl Dynamics<1, 1> for BadJacobian {
    fn step<S: Scalar>(&self, x: &SVector<S, 1>, u: &SVector<S, 1>) -> SVector<S, 1> {
        // |x|^0.5 has an infinite derivative at 0.
        SVector::from([x[0] + u[0] * 0.1 + x[0].abs().sqrt() * 1e-3])
    }
}

#[test]
fn nan_derivative_names_the_knot_and_keeps_the_last_valid_trajectory() {
    let problem = Problem::new(BadJacobian, singular_cost(0.5), 10);
    let mut solver = Solver::new(problem, Options::default()).unwrap();
    let err = solver
        .solve(&SVector::zeros(), WarmStart::Zeros)
        .unwrap_err();
    assert_eq!(
        err,
        SolveError::NonFinite {
            knot: 0,
            quantity: Quantity::DynamicsDerivatives,
            phase: "derivatives"
        }
    );
    let s = solver.solution();
    assert_eq!(s.status, Status::NumericalError);
    assert_eq!(s.x.len(), 11);
    assert!(s.x.iter().all(|x| x[0].is_finite()) && s.cost.is_finite());
}
