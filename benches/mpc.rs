//! The two-rate scheme's ticks on the screw-cable SEA (paper preset) at the examples' horizon
//! (100 knots of 1 ms): one MPC update (shift, warm start, bounded iterations; held at rest after
//! a 0.5 rad step, where the smoothed friction makes the model stiffest) and one 5 kHz board tick
//! (Kalman estimator update + feedback law).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use sinew::actuators::tasks;
use sinew::ddp::Mpc;
use sinew::dynamics::{Integrator, Linearization};
use sinew::executor::{Estimator, FeedbackLaw, Policy, SafeMode};
use sinew::prelude::*;

const DT: f64 = 1e-3;
const HORIZON: usize = 100;

fn mpc_for<I: Integrator + Copy>(
    integrator: I,
    substeps: usize,
    iterations: usize,
    exact_policy: bool,
) -> Mpc<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1> {
    let sea = ScrewCableSea::paper();
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([0.5]),
        step_knot: 20,
    };
    let task = tasks::position(&sea, reference);
    let dynamics = Discretized::new(sea, integrator, DT).with_substeps(substeps);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([10.0])));
    let options = Options {
        exact_policy,
        ..Options::default()
    };
    Mpc::new(problem, options, iterations).unwrap()
}

fn tick<D: Dynamics<4, 1>, C: Cost<4, 1>>(c: &mut Criterion, name: &str, mut mpc: Mpc<D, C, 4, 1>) {
    mpc.initialize(0.0, &SVector::zeros()).unwrap();
    let mut t = 0.0;
    c.bench_function(name, |b| {
        b.iter(|| {
            t += DT;
            // The next state as predicted, slightly off: the estimate never matches exactly.
            let x = mpc.solution().x[1] + SVector::from([1e-3, 0.0, 1e-5, 0.0]);
            black_box(mpc.update(t, &x).unwrap().cost)
        })
    });
}

fn mpc_ticks(c: &mut Criterion) {
    tick(
        c,
        "mpc tick, examples' scheme (semi-implicit Euler x4, 1 iteration)",
        mpc_for(SemiImplicitEuler, 4, 1, false),
    );
    tick(
        c,
        "mpc tick, semi-implicit Euler x4, 2 iterations + exact policy",
        mpc_for(SemiImplicitEuler, 4, 2, true),
    );
    tick(
        c,
        "mpc tick, RK4 x4, 2 iterations + exact policy",
        mpc_for(Rk4, 4, 2, true),
    );
}

/// The phases of the examples' tick on its trajectory at rest (0.5 rad, a 1 mrad motor-angle
/// offset at knot 0): the derivatives along the horizon (f_x, f_u by the chain rule through the
/// 4 sub-steps, the cost's gradient and Hessian), one backward pass, one rollout with the cost
/// (what the line search does per trial step), and one whole iteration of the solver (one
/// tick: rollout and derivatives from the new state, backward pass, line search).
fn tick_phases(c: &mut Criterion) {
    let sea = ScrewCableSea::paper();
    let problem = || {
        let task = tasks::position(&sea, SVector::from([0.5]));
        let dynamics = Discretized::new(sea, SemiImplicitEuler, DT).with_substeps(4);
        Problem::new(dynamics, task, HORIZON)
            .with_bounds(ControlBounds::symmetric(SVector::from([10.0])))
    };
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let rest = SVector::from([0.5 * sea.parameters.reduction, 0.0, 0.5, 0.0]);
    let x0 = rest + SVector::from([1e-3, 0.0, 0.0, 0.0]);
    let mut solver = Solver::new(problem(), options.clone()).unwrap();
    solver.solve(&rest, WarmStart::Zeros).unwrap();
    solver.set_iteration_limit(1);
    solver.solve(&x0, WarmStart::Previous).unwrap();
    c.bench_function("tick phase: derivatives, T=100", |b| {
        b.iter(|| solver.compute_derivatives().unwrap())
    });
    c.bench_function("tick phase: backward pass, T=100", |b| {
        b.iter(|| solver.bench_backward_pass().unwrap())
    });
    let (u, p) = (solver.solution().u.clone(), solver.problem());
    c.bench_function("tick phase: rollout with the cost, T=100", |b| {
        b.iter(|| {
            let mut x = black_box(x0);
            let mut cost = 0.0;
            for (k, u) in u.iter().enumerate() {
                cost += p.cost().running(k, &x, u);
                x = p.dynamics().step(&x, u);
            }
            cost + p.cost().terminal(u.len(), &x)
        })
    });
    let held = solver.solution().u.clone();
    c.bench_function("one iteration, T=100 (from the held controls)", |b| {
        b.iter(|| {
            let s = solver.solve(&x0, WarmStart::Controls(&held)).unwrap();
            black_box(s.cost)
        })
    });
}

fn feedback_tick(c: &mut Criterion) {
    let sea = ScrewCableSea::paper();
    let mut mpc = mpc_for(SemiImplicitEuler, 4, 1, false);
    let s = mpc.initialize(0.0, &SVector::zeros()).unwrap();
    let policy = Policy::<4, 1, HORIZON>::from_slices(0.0, DT, 1, &s.u, &s.x, &s.gains).unwrap();
    let mut law =
        FeedbackLaw::<4, 1, HORIZON>::symmetric(SVector::from([10.0]), SafeMode::ZeroInput)
            .unwrap();
    law.set_policy(policy).unwrap();
    // The board's filter on the model linearised at rest, encoders quantised to 2¹⁴ counts.
    let mut rest = Linearization::default();
    sea.jacobian(&SVector::zeros(), &SVector::zeros(), &mut rest);
    let variance = (std::f64::consts::TAU / 16384.0).powi(2) / 12.0;
    let mut estimator = Estimator::from_continuous(
        rest.f_x,
        rest.f_u.column(0).into_owned(),
        2e-4,
        SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        SMatrix::from_diagonal(&SVector::from([variance, variance])),
    )
    .unwrap();
    let (mut t, mut current) = (0.0, 0.0);
    c.bench_function("feedback tick (estimator update + feedback law)", |b| {
        b.iter(|| {
            t += 2e-4;
            if t > 0.09 {
                t = 0.0; // stay inside the policy's horizon
            }
            let x_hat = *estimator.update(black_box([3.0 * t, 0.03 * t]), current);
            current = law.command(t, &x_hat).input[0];
            current
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = mpc_ticks, tick_phases, feedback_tick
}
criterion_main!(benches);
