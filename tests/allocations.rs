//! `Solver::solve` does not touch the heap once `Solver::new` has run: a counting global
//! allocator (per thread, so the parallel test harness does not interfere) proves it.

use sinew::prelude::*;
use sinew_cli::benchmarks::{actuator_problem, unicycle_problem, UNICYCLE_X0};
use sinew_testing::allocations_during;

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

#[test]
fn the_counter_sees_allocations() {
    let (count, v) = allocations_during(|| vec![1.0f64; 16]);
    assert!(count >= 1 && v.len() == 16);
}

#[test]
fn boxed_unicycle_full_ddp_solves_without_allocating() {
    let options = Options {
        mode: Mode::FullDdp,
        ..Options::default()
    };
    let mut solver = Solver::new(unicycle_problem(100, true), options).unwrap();
    let x0 = SVector::from(UNICYCLE_X0);
    let (count, iterations) =
        allocations_during(|| solver.solve(&x0, WarmStart::Zeros).unwrap().iterations);
    assert!(
        iterations > 10,
        "the solve must actually iterate ({iterations})"
    );
    assert_eq!(count, 0, "{count} heap allocations during solve");
    // A warm-started re-solve as MPC does it.
    let (count, _) =
        allocations_during(|| solver.solve(&x0, WarmStart::Previous).unwrap().iterations);
    assert_eq!(count, 0);
}

#[test]
fn actuator_ilqr_with_automatic_differentiation_solves_without_allocating() {
    let mut solver = Solver::new(actuator_problem(1000, false), Options::default()).unwrap();
    let (count, converged) = allocations_during(|| {
        solver
            .solve(&SVector::zeros(), WarmStart::Zeros)
            .unwrap()
            .converged()
    });
    assert!(converged);
    assert_eq!(count, 0, "{count} heap allocations during solve");
}

#[test]
fn pendulum_full_ddp_with_ad_costs_solves_without_allocating() {
    // An AD cost (no analytic override) and AD second-order dynamics.
    struct SwingUp;
    impl Cost<2, 1> for SwingUp {
        fn running<S: Scalar>(&self, _k: usize, _x: &SVector<S, 2>, u: &SVector<S, 1>) -> S {
            u[0] * u[0] * 0.01
        }
        fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, 2>) -> S {
            let dq = x[0] - std::f64::consts::PI;
            dq * dq * 100.0 + x[1] * x[1] * 10.0
        }
    }
    let dynamics = Discretized::new(Pendulum::default(), Rk4, 0.05);
    let problem = Problem::new(dynamics, SwingUp, 60)
        .with_bounds(ControlBounds::symmetric(SVector::from([5.0])));
    let mut solver = Solver::new(problem, Options::full_ddp()).unwrap();
    let (count, iterations) = allocations_during(|| {
        solver
            .solve(&SVector::zeros(), WarmStart::Zeros)
            .unwrap()
            .iterations
    });
    assert!(iterations > 3);
    assert_eq!(count, 0, "{count} heap allocations during solve");
}

#[test]
fn constrained_point_mass_solves_and_runs_as_mpc_without_allocating() {
    use sinew_cli::benchmarks::point_mass_problem;
    let mut solver = Solver::new(point_mass_problem(100), Options::default()).unwrap();
    let (count, (iterations, violation)) = allocations_during(|| {
        let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
        (s.iterations, s.max_violation)
    });
    assert!(
        iterations > 10 && violation <= 1e-8,
        "{iterations} iterations, {violation:e}"
    );
    assert_eq!(
        count, 0,
        "{count} heap allocations during a constrained solve"
    );

    // Receding horizon: multipliers shift with the trajectory, updates allocate nothing.
    let mut mpc = sinew::ddp::Mpc::new(point_mass_problem(100), Options::default(), 2).unwrap();
    mpc.initialize(0.0, &SVector::zeros()).unwrap();
    let mut x = mpc.solution().x[1];
    let (count, _) = allocations_during(|| {
        for step in 1..=20 {
            mpc.update(0.05 * step as f64, &x).unwrap();
            x = mpc.solution().x[1];
        }
    });
    assert_eq!(
        count, 0,
        "{count} heap allocations in 20 constrained MPC updates"
    );
    assert!(mpc.solution().max_violation < 1e-4);
}
