//! Receding-horizon use: after each update the MPC's first control equals the optimal
//! finite-horizon LQ tracking control for the reference window starting at the current knot,
//! computed independently by a Riccati recursion; updates allocate nothing; a tick evaluates the
//! model once per knot for its derivatives and once per knot per trial step.

use nalgebra::{SMatrix, SVector};
use sinew_costs::{TrackingCost, TrajectoryReference};
use std::cell::Cell;

use sinew_ddp::{Mpc, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::LinearDynamics;
use sinew_dynamics::{Dynamics, Linearization, Scalar};

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

const T: usize = 40;
const DT: f64 = 0.05;

fn system() -> (SMatrix<f64, 2, 2>, SMatrix<f64, 2, 1>) {
    (
        SMatrix::<f64, 2, 2>::new(1.0, DT, 0.0, 0.98),
        SMatrix::<f64, 2, 1>::new(0.5 * DT * DT, DT),
    )
}

fn reference(k: usize) -> SVector<f64, 2> {
    SVector::from([(0.15 * k as f64).sin(), 0.0])
}

fn weights() -> (SMatrix<f64, 2, 2>, SMatrix<f64, 1, 1>, SMatrix<f64, 2, 2>) {
    (
        SMatrix::from_diagonal(&SVector::from([50.0, 0.1])),
        SMatrix::from_element(0.01),
        SMatrix::from_diagonal(&SVector::from([200.0, 1.0])),
    )
}

/// The optimal first control of the LQ tracking problem over knots offset … offset + T from x0:
/// V_k(x) = ½xᵀP x + pᵀx by the backward recursion with the linear terms −Q r_k.
fn lq_first_control(x0: SVector<f64, 2>, offset: usize) -> f64 {
    lq_first_control_for(x0, |k| reference(offset + k))
}

/// The same for the reference `reference(k)`, k = 0 … T.
fn lq_first_control_for(x0: SVector<f64, 2>, reference: impl Fn(usize) -> SVector<f64, 2>) -> f64 {
    let (a, b) = system();
    let (q, r, qt) = weights();
    let mut p = qt;
    let mut p_lin = -qt * reference(T);
    let mut first = (SMatrix::<f64, 1, 2>::zeros(), 0.0);
    for k in (0..T).rev() {
        let h = r + b.transpose() * p * b;
        let g = b.transpose() * p * a;
        let h_lin = b.transpose() * p_lin;
        let gain = -g / h[0];
        let offset_u = -h_lin[0] / h[0];
        let new_p = q + a.transpose() * p * a - g.transpose() * g / h[0];
        p_lin = -q * reference(k) + a.transpose() * p_lin + g.transpose() * offset_u;
        p = (new_p + new_p.transpose()) * 0.5;
        first = (gain, offset_u);
    }
    (first.0 * x0)[0] + first.1
}

fn mpc(
) -> Mpc<LinearDynamics<2, 1>, TrackingCost<2, 1, TrajectoryReference<2>, SVector<f64, 1>>, 2, 1> {
    let (a, b) = system();
    let (q, r, qt) = weights();
    let samples = (0..400).map(reference).collect();
    let cost = TrackingCost::new(T, q, TrajectoryReference::new(samples), r, SVector::zeros())
        .with_terminal_weight(qt);
    let options = Options {
        tolerance_cost: 1e-14,
        tolerance_gradient: 1e-12,
        tolerance_expected_reduction: 1e-20,
        ..Options::default()
    };
    Mpc::new(
        Problem::new(LinearDynamics::new(a, b, SVector::zeros()), cost, T),
        DT,
        options,
        10,
    )
    .unwrap()
}

#[test]
fn each_update_solves_the_shifted_window() {
    let mut mpc = mpc();
    let (a, b) = system();
    let mut x = SVector::from([0.3, 0.0]);
    mpc.initialize(0.0, &x).unwrap();
    assert!((mpc.solution().u[0][0] - lq_first_control(x, 0)).abs() < 1e-8);
    let mut t = 0.0;
    for step in 1..=30 {
        // Apply the first control; one or two knots pass between updates.
        let knots = 1 + step % 2;
        for _ in 0..knots {
            let u = mpc.solution().u[0];
            x = a * x + b * u;
        }
        t += knots as f64 * DT;
        let update = mpc.update(t, &x).unwrap();
        assert_eq!(update.shifted_knots, knots);
        let expected = lq_first_control(x, mpc.knot_offset());
        let got = mpc.solution().u[0][0];
        assert!(
            (got - expected).abs() < 1e-7 * expected.abs().max(1.0),
            "step {step}: {got} vs LQ {expected}"
        );
        assert_eq!(mpc.t0(), t);
    }
    assert_eq!(
        mpc.knot_offset(),
        (1..=30).map(|s| 1 + s % 2).sum::<usize>()
    );
}

#[test]
fn updates_allocate_nothing() {
    let mut mpc = mpc();
    let x = SVector::from([0.3, 0.0]);
    mpc.initialize(0.0, &x).unwrap();
    let before = sinew_testing::allocations();
    for step in 1..=20 {
        mpc.update(step as f64 * DT, &x).unwrap();
    }
    assert_eq!(sinew_testing::allocations() - before, 0);
}

#[test]
fn invalid_period_is_rejected() {
    let (a, b) = system();
    let (q, r, _) = weights();
    let problem = Problem::new(
        LinearDynamics::new(a, b, SVector::zeros()),
        TrackingCost::new(T, q, SVector::zeros(), r, SVector::zeros()),
        T,
    );
    assert!(Mpc::new(problem, 0.0, Options::default(), 1).is_err());
}

/// A model that counts its evaluations (f64 steps and linearisations).
struct Counting {
    model: LinearDynamics<2, 1>,
    steps: Cell<usize>,
    linearizations: Cell<usize>,
}

impl Dynamics<2, 1> for Counting {
    fn step<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        self.steps.set(self.steps.get() + 1);
        self.model.step(x, u)
    }
    fn linearize(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>, out: &mut Linearization<2, 1>) {
        self.linearizations.set(self.linearizations.get() + 1);
        self.model.linearize(x, u, out)
    }
}

/// A warm-started one-iteration solve (an MPC tick) linearises along its rollout from the new
/// state and then rolls out once per trial step: on an LQ problem, where the full step is
/// accepted, T linearisations and T steps, where a separate rollout before the derivatives
/// would take 2T steps. The result is the LQ optimum from the new state.
#[test]
fn a_tick_rolls_out_once_for_its_derivatives_and_once_for_its_step() {
    let (a, b) = system();
    let (q, r, qt) = weights();
    let cost = TrackingCost::new(T, q, SVector::from([0.5, 0.0]), r, SVector::zeros())
        .with_terminal_weight(qt);
    let model = Counting {
        model: LinearDynamics::new(a, b, SVector::zeros()),
        steps: Cell::new(0),
        linearizations: Cell::new(0),
    };
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let mut solver = Solver::new(Problem::new(model, cost, T), options).unwrap();
    solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    solver.set_iteration_limit(1);
    let counts = |s: &Solver<Counting, _, 2, 1>| {
        let d = s.problem().dynamics();
        (d.steps.replace(0), d.linearizations.replace(0))
    };
    counts(&solver);
    let x = SVector::from([0.1, -0.2]);
    let s = solver.solve(&x, WarmStart::Previous).unwrap();
    assert_eq!(s.iterations, 1);
    assert_eq!(s.log[0].step_length, 1.0);
    assert_eq!(counts(&solver), (T, T));
    // Newton's step on a quadratic problem: the LQ optimum (by an independent Riccati pass),
    // up to the first step's regularisation λ = 1e-6 against Q_uu ≈ 0.5.
    let expected = lq_first_control_for(x, |_| SVector::from([0.5, 0.0]));
    let got = solver.solution().u[0][0];
    assert!(
        (got - expected).abs() < 1e-5 * expected.abs().max(1.0),
        "{got} vs LQ {expected}"
    );
}
