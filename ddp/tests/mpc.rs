//! Receding-horizon use: after each update the MPC's first control equals the optimal
//! finite-horizon LQ tracking control for the reference window starting at the current knot,
//! computed independently by a Riccati recursion; a borrowed, shared or wrapped cost shifts as
//! the owned one does, and all match a solve from scratch on the shifted reference; updates
//! allocate nothing; the knot period is the dynamics' time step; a warm-started solve evaluates
//! the model once per knot for its derivatives and once per knot per trial step, and an MPC tick
//! on carried derivatives once per knot in all (its line search's rollout linearises).

use std::cell::Cell;
use std::rc::Rc;
use std::sync::Arc;

use nalgebra::{SMatrix, SVector};
use sinew_costs::{Cost, CostExt, QuadraticCost, TrackingCost, TrajectoryReference};
use sinew_ddp::{Mpc, Options, Problem, ProblemError, Solver, TickScheme, WarmStart};
use sinew_dynamics::models::LinearDynamics;
use sinew_dynamics::{Dynamics, Linearization, Sampled, Scalar};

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

type Tracking = TrackingCost<2, 1, TrajectoryReference<2>, SVector<f64, 1>>;

fn tracking_cost() -> Tracking {
    let (q, r, qt) = weights();
    let samples = (0..400).map(reference).collect();
    TrackingCost::new(q, TrajectoryReference::new(samples), r, SVector::zeros())
        .with_terminal_weight(qt)
}

fn dynamics() -> Sampled<LinearDynamics<2, 1>> {
    let (a, b) = system();
    Sampled::new(LinearDynamics::new(a, b, SVector::zeros()), DT)
}

fn options() -> Options {
    Options {
        tolerance_cost: 1e-14,
        tolerance_gradient: 1e-12,
        tolerance_expected_reduction: 1e-20,
        ..Options::default()
    }
}

fn mpc_over<C: Cost<2, 1>>(cost: C) -> Mpc<Sampled<LinearDynamics<2, 1>>, C, 2, 1> {
    Mpc::new(Problem::new(dynamics(), cost, T), options(), 10).unwrap()
}

fn mpc() -> Mpc<Sampled<LinearDynamics<2, 1>>, Tracking, 2, 1> {
    mpc_over(tracking_cost())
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
        let expected = lq_first_control(x, mpc.start_knot());
        let got = mpc.solution().u[0][0];
        assert!(
            (got - expected).abs() < 1e-7 * expected.abs().max(1.0),
            "step {step}: {got} vs LQ {expected}"
        );
        assert_eq!(mpc.t0(), t);
    }
    assert_eq!(mpc.start_knot(), (1..=30).map(|s| 1 + s % 2).sum::<usize>());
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
fn the_knot_period_is_the_dynamics_time_step() {
    assert_eq!(mpc().dt(), DT);
    let (a, b) = system();
    let (q, r, _) = weights();
    for dt in [0.0, -DT, f64::NAN, f64::INFINITY] {
        let problem = Problem::new(
            Sampled::new(LinearDynamics::new(a, b, SVector::zeros()), dt),
            TrackingCost::new(q, SVector::zeros(), r, SVector::zeros()),
            T,
        );
        let error = Mpc::new(problem, Options::default(), 1).err().unwrap();
        assert!(
            matches!(error, ProblemError::InvalidTimeStep { dt: d } if d.to_bits() == dt.to_bits()),
            "{error}"
        );
        assert!(error.to_string().contains("time step"), "{error}");
    }
}

/// The controls of a fresh, converged solve over the window that starts at absolute knot
/// `start`, built on a reference shifted by hand (x_ref(k + start), start knot 0): no
/// receding-horizon machinery involved.
fn solve_from_scratch(x0: &SVector<f64, 2>, start: usize) -> Vec<SVector<f64, 1>> {
    let (q, r, qt) = weights();
    let shifted = move |k: usize| reference(k + start);
    let cost =
        TrackingCost::new(q, shifted, r, SVector::<f64, 1>::zeros()).with_terminal_weight(qt);
    let mut solver = Solver::new(Problem::new(dynamics(), cost, T), options()).unwrap();
    solver.solve(x0, WarmStart::Zeros).unwrap().u.clone()
}

// Truth: a solve from scratch on the shifted reference; the borrowed, shared and wrapped costs
// must give the owned cost's controls (they read the same absolute knots).
#[test]
fn a_borrowed_shared_or_wrapped_cost_shifts_like_an_owned_one() {
    let cost = tracking_cost();
    let shared = Arc::new(tracking_cost());
    let mut owned = mpc();
    let mut borrowed = mpc_over(&cost);
    let mut in_arc = mpc_over(Arc::clone(&shared));
    // A sum with a zero term and a unit weight: the same cost value, through two wrappers.
    let zero = QuadraticCost::<2, 1>::new(SMatrix::zeros(), SMatrix::zeros());
    let mut wrapped = mpc_over(CostExt::<2, 1>::scaled(&cost, 1.0).plus(zero));
    let (a, b) = system();
    let mut x = SVector::from([0.3, 0.0]);
    owned.initialize(0.0, &x).unwrap();
    borrowed.initialize(0.0, &x).unwrap();
    in_arc.initialize(0.0, &x).unwrap();
    wrapped.initialize(0.0, &x).unwrap();
    let mut t = 0.0;
    for step in 1..=25 {
        let knots = 1 + step % 3;
        for _ in 0..knots {
            x = a * x + b * owned.solution().u[0];
        }
        t += knots as f64 * DT;
        owned.update(t, &x).unwrap();
        borrowed.update(t, &x).unwrap();
        in_arc.update(t, &x).unwrap();
        wrapped.update(t, &x).unwrap();
        let start = owned.start_knot();
        for (name, other) in [
            ("&cost", borrowed.solution()),
            ("Arc<cost>", in_arc.solution()),
            ("(1·&cost) + 0", wrapped.solution()),
        ] {
            for (k, (u, v)) in owned.solution().u.iter().zip(&other.u).enumerate() {
                assert!(
                    (u - v).amax() <= 1e-12,
                    "step {step}, {name}, knot {k}: {} vs owned {}",
                    v[0],
                    u[0]
                );
            }
        }
        assert_eq!(borrowed.start_knot(), start);
        let scratch = solve_from_scratch(&x, start);
        for (k, (u, v)) in owned.solution().u.iter().zip(&scratch).enumerate() {
            assert!(
                (u - v).amax() <= 1e-8 * v.amax().max(1.0),
                "step {step}, knot {k}: MPC {} vs solve from scratch {}",
                u[0],
                v[0]
            );
        }
    }
    // 25 updates of 1–3 knots: the window moved well into the reference.
    assert_eq!(
        owned.start_knot(),
        (1..=25).map(|s| 1 + s % 3).sum::<usize>()
    );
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
    let cost = TrackingCost::new(q, SVector::from([0.5, 0.0]), r, SVector::zeros())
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

/// The same counts through shared cells, readable while an `Mpc` owns the model.
struct SharedCounting {
    model: LinearDynamics<2, 1>,
    steps: Rc<Cell<usize>>,
    linearizations: Rc<Cell<usize>>,
}

impl Dynamics<2, 1> for SharedCounting {
    fn step<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        self.steps.set(self.steps.get() + 1);
        self.model.step(x, u)
    }
    fn linearize(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>, out: &mut Linearization<2, 1>) {
        self.linearizations.set(self.linearizations.get() + 1);
        self.model.linearize(x, u, out)
    }
}

/// An MPC tick on carried derivatives runs its backward pass on the derivatives the previous
/// tick's accepted step took along its rollout, shifted: per tick of one knot, one rollout
/// from the new state that linearises as it goes (T linearisations, no plain step) and one
/// linearisation of the knot the shift repeated. Rolling out the shifted controls first
/// (`TickScheme::Rollout`) takes T linearisations and T more steps. Both give the LQ optimum
/// from the new state (the gains close the gap at knot 0 exactly on a linear model).
#[test]
fn a_carried_tick_rolls_out_once() {
    let (a, b) = system();
    let (q, r, qt) = weights();
    let target = SVector::from([0.5, 0.0]);
    let cost = TrackingCost::new(q, target, r, SVector::zeros()).with_terminal_weight(qt);
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    for (scheme, want) in [
        (TickScheme::Carried, (0, T + 1)),
        (TickScheme::Rollout, (T, T)),
    ] {
        let (steps, linearizations) = (Rc::new(Cell::new(0)), Rc::new(Cell::new(0)));
        let model = SharedCounting {
            model: LinearDynamics::new(a, b, SVector::zeros()),
            steps: Rc::clone(&steps),
            linearizations: Rc::clone(&linearizations),
        };
        let problem = Problem::new(Sampled::new(model, DT), cost.clone(), T);
        let mut mpc = Mpc::new(problem, options.clone(), 1)
            .unwrap()
            .with_tick_scheme(scheme);
        assert_eq!(mpc.tick_scheme(), scheme);
        mpc.initialize(0.0, &SVector::zeros()).unwrap();
        let mut x = SVector::from([0.1, -0.2]);
        for tick in 1..=5 {
            steps.set(0);
            linearizations.set(0);
            mpc.update(tick as f64 * DT, &x).unwrap();
            let s = mpc.solution();
            assert_eq!(s.log[0].step_length, 1.0, "{scheme:?}, tick {tick}");
            // The first tick after the full solve rolls out first: the solve's last step left
            // no derivatives of its trajectory.
            if tick > 1 {
                let got = (steps.get(), linearizations.get());
                assert_eq!(got, want, "{scheme:?}, tick {tick}");
            }
            // Up to the regularisation λ = 1e-6 of each tick's step, which both schemes share.
            let expected = lq_first_control_for(x, |_| target);
            assert!(
                (s.u[0][0] - expected).abs() < 1e-4 * expected.abs().max(1.0),
                "{scheme:?}, tick {tick}: {} vs LQ {expected}",
                s.u[0][0]
            );
            x = a * x + b * s.u[0] + SVector::from([1e-3, 0.0]);
        }
    }
}
