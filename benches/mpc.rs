//! The two-rate scheme's ticks on the screw-cable SEA (paper preset) at the examples' horizon
//! (100 knots of 1 ms): one MPC update (shift, bounded iterations on the carried derivatives, or
//! with `TickScheme::Rollout` a warm-start rollout first; held at rest after a 0.5 rad step,
//! where the smoothed friction makes the model stiffest) and one 5 kHz board tick (Kalman
//! estimator update + feedback law).
//!
//! On a shared machine the wall time of a tick counts the time the thread waits for a core; the
//! `[thread CPU time]` benches time the same tick and iteration by the thread's own CPU clock,
//! which counts only the time the tick runs (still inflated by other processes' cache traffic,
//! so an upper bound of the time at rest).

use criterion::measurement::Measurement;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use sinew::actuators::tasks;
use sinew::ddp::{Mpc, TickScheme};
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

fn tick<M: Measurement + 'static, D: Dynamics<4, 1>, C: Cost<4, 1>>(
    c: &mut Criterion<M>,
    name: &str,
    mut mpc: Mpc<D, C, 4, 1>,
) {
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

/// The examples' problem solved at rest (0.5 rad), then one iteration from a 1 mrad motor-angle
/// offset at knot 0: the trajectory the phases and the iteration benches start from.
fn phase_solver() -> (
    Solver<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1>,
    SVector<f64, 4>,
) {
    phase_solver_with(
        Options {
            exact_policy: false,
            ..Options::default()
        },
        ScrewCableSea::paper(),
        SemiImplicitEuler,
        4,
    )
}

/// [`phase_solver`] with no stopping test on the step (tolerances 0), so that each of its
/// iterations runs the line search: a whole iteration (warm-start rollout with the
/// derivatives, backward pass, the line search's rollout of the accepted full step).
fn line_search_solver() -> (
    Solver<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1>,
    SVector<f64, 4>,
) {
    line_search_solver_for(ScrewCableSea::paper(), SemiImplicitEuler, 4)
}

/// [`line_search_solver`] on another model and discretisation.
fn line_search_solver_for<I: Integrator + Copy>(
    sea: ScrewCableSea,
    integrator: I,
    substeps: usize,
) -> (
    Solver<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1>,
    SVector<f64, 4>,
) {
    let (mut solver, x0) = phase_solver_with(
        Options {
            exact_policy: false,
            tolerance_cost: 0.0,
            tolerance_gradient: 0.0,
            tolerance_expected_reduction: 0.0,
            ..Options::default()
        },
        sea,
        integrator,
        substeps,
    );
    let held = solver.solution().u.clone();
    let s = solver.solve(&x0, WarmStart::Controls(&held)).unwrap();
    assert_eq!(s.log[0].step_length, 1.0, "the full step is taken");
    (solver, x0)
}

fn phase_solver_with<I: Integrator + Copy>(
    options: Options,
    sea: ScrewCableSea,
    integrator: I,
    substeps: usize,
) -> (
    Solver<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1>,
    SVector<f64, 4>,
) {
    let task = tasks::position(&sea, SVector::from([0.5]));
    let dynamics = Discretized::new(sea, integrator, DT).with_substeps(substeps);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([10.0])));
    let rest = SVector::from([0.5 * sea.parameters.reduction, 0.0, 0.5, 0.0]);
    let x0 = rest + SVector::from([1e-3, 0.0, 0.0, 0.0]);
    let mut solver = Solver::new(problem, options).unwrap();
    solver.solve(&rest, WarmStart::Zeros).unwrap();
    solver.set_iteration_limit(1);
    solver.solve(&x0, WarmStart::Previous).unwrap();
    (solver, x0)
}

/// The phases of the examples' tick on its trajectory at rest (0.5 rad, a 1 mrad motor-angle
/// offset at knot 0): the derivatives along the horizon (f_x, f_u by the chain rule through the
/// 4 sub-steps, the cost's gradient and Hessian; a carried tick takes them in its line search's
/// rollout), one backward pass, one rollout with the cost (what a line search without
/// derivatives does per trial step), and one solve of one iteration from the held controls
/// (rollout and derivatives from the state, backward pass, and, in the second row, the line
/// search; in the first the step test stops it before).
fn tick_phases(c: &mut Criterion) {
    let (mut solver, x0) = phase_solver();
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
    one_iteration(
        c,
        "one iteration, T=100 (from the held controls)",
        (solver, x0),
        None,
    );
    let (solver, x0) = line_search_solver();
    one_iteration(
        c,
        "one iteration with its line search, T=100 (from the held controls)",
        (solver, x0),
        None,
    );
}

/// One whole solver iteration from the controls it holds (the phases' set-up), repeated.
fn one_iteration<M: Measurement + 'static, D: Dynamics<4, 1>, C: Cost<4, 1>>(
    c: &mut Criterion<M>,
    name: &str,
    (mut solver, x0): (Solver<D, C, 4, 1>, SVector<f64, 4>),
    held: Option<Vec<SVector<f64, 1>>>,
) {
    let held = held.unwrap_or_else(|| solver.solution().u.clone());
    c.bench_function(name, |b| {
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

#[cfg(target_os = "linux")]
mod thread_cpu {
    use criterion::measurement::{Measurement, ValueFormatter};
    use criterion::Throughput;
    use std::time::Duration;

    /// The calling thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`, ns resolution on Linux).
    pub struct ThreadCpuTime;

    fn now() -> Duration {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid timespec for the call to write; the clock id is a constant
        // every Linux kernel since 2.6.12 supports.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
        assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
        Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
    }

    impl Measurement for ThreadCpuTime {
        type Intermediate = Duration;
        type Value = Duration;
        fn start(&self) -> Duration {
            now()
        }
        fn end(&self, start: Duration) -> Duration {
            now().saturating_sub(start)
        }
        fn add(&self, a: &Duration, b: &Duration) -> Duration {
            *a + *b
        }
        fn zero(&self) -> Duration {
            Duration::ZERO
        }
        fn to_f64(&self, value: &Duration) -> f64 {
            value.as_nanos() as f64
        }
        fn formatter(&self) -> &dyn ValueFormatter {
            &Microseconds
        }
    }

    /// Values in ns shown in µs (the ticks' scale).
    struct Microseconds;

    impl ValueFormatter for Microseconds {
        fn scale_values(&self, _typical: f64, values: &mut [f64]) -> &'static str {
            values.iter_mut().for_each(|v| *v *= 1e-3);
            "µs"
        }
        fn scale_throughputs(
            &self,
            _typical: f64,
            _throughput: &Throughput,
            values: &mut [f64],
        ) -> &'static str {
            values.iter_mut().for_each(|v| *v *= 1e-3);
            "µs"
        }
        fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
            "ns"
        }
    }
}

/// The examples' tick (both schemes) and one iteration from held controls (stopped before its
/// line search by the step test, and with its line search), timed by the thread's CPU clock.
#[cfg(target_os = "linux")]
fn cpu_time_ticks(c: &mut Criterion<thread_cpu::ThreadCpuTime>) {
    tick(
        c,
        "mpc tick, examples' scheme (semi-implicit Euler x4, 1 iteration) [thread CPU time]",
        mpc_for(SemiImplicitEuler, 4, 1, false),
    );
    tick(
        c,
        "mpc tick, examples' scheme, rollout first (TickScheme::Rollout) [thread CPU time]",
        mpc_for(SemiImplicitEuler, 4, 1, false).with_tick_scheme(TickScheme::Rollout),
    );
    let (solver, x0) = phase_solver();
    one_iteration(
        c,
        "one iteration, T=100 (from the held controls) [thread CPU time]",
        (solver, x0),
        None,
    );
    let (solver, x0) = line_search_solver();
    one_iteration(
        c,
        "one iteration with its line search, T=100 (from the held controls) [thread CPU time]",
        (solver, x0),
        None,
    );
    // The paper's C++ code's problem: its model (the `romeo-code` preset: eq. (1) with the dry
    // friction off) integrated by one RK4 step per 1 ms knot.
    let (solver, x0) = line_search_solver_for(ScrewCableSea::romeo_code(), Rk4, 1);
    one_iteration(
        c,
        "one iteration with its line search, T=100, the paper code's model (no dry friction, RK4 x1) [thread CPU time]",
        (solver, x0),
        None,
    );
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    tick(
        c,
        "mpc tick, the paper code's problem (linear, exact discretisation) [thread CPU time]",
        Mpc::new(paper_code_problem(), options, 1).unwrap(),
    );
    let (solver, x0) = paper_code_solver();
    one_iteration(
        c,
        "one iteration with its line search, T=100, the paper code's problem (linear, exact discretisation) [thread CPU time]",
        (solver, x0),
        Some(vec![SVector::zeros(); HORIZON]),
    );
}

/// The paper's C++ code's problem (`examples/paper_code_iteration.rs`): the `romeo_code`
/// parameters with the current entering as K_T·i, no dry friction, so eq. (1) is linear and
/// discretised exactly over 1 ms (its e^{A·dt}); the code's quadratic cost, target 1 rad; no
/// bounds.
fn paper_code_problem() -> Problem<impl Dynamics<4, 1> + TimeStep, impl Cost<4, 1>, 4, 1> {
    let mut sea = ScrewCableSea::romeo_code();
    sea.parameters.efficiency = 1.0;
    let dynamics = sea.zero_order_hold(DT).unwrap();
    Problem::new(dynamics, tasks::paper_code_regulation(1.0), HORIZON)
}

/// A solver on [`paper_code_problem`] after one iteration from zero controls at rest, the
/// step tests off, no regularisation to start with (as the code).
fn paper_code_solver() -> (
    Solver<impl Dynamics<4, 1>, impl Cost<4, 1>, 4, 1>,
    SVector<f64, 4>,
) {
    let options = Options {
        max_iterations: 1,
        tolerance_cost: 0.0,
        tolerance_gradient: 0.0,
        tolerance_expected_reduction: 0.0,
        exact_policy: false,
        regularization: sinew::ddp::Regularization {
            initial: 0.0,
            ..Default::default()
        },
        ..Options::default()
    };
    let mut solver = Solver::new(paper_code_problem(), options).unwrap();
    let x0 = SVector::zeros();
    let zeros = vec![SVector::zeros(); HORIZON];
    let s = solver.solve(&x0, WarmStart::Controls(&zeros)).unwrap();
    assert_eq!(s.log[0].step_length, 1.0, "the full step is taken");
    (solver, x0)
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = mpc_ticks, tick_phases, feedback_tick
}

#[cfg(target_os = "linux")]
criterion_group! {
    name = cpu_benches;
    config = Criterion::default()
        .sample_size(20)
        .with_measurement(thread_cpu::ThreadCpuTime);
    targets = cpu_time_ticks
}

#[cfg(target_os = "linux")]
criterion_main!(benches, cpu_benches);
#[cfg(not(target_os = "linux"))]
criterion_main!(benches);
