//! One backward pass and whole cold-start solves of the anchor problems.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use sinew::prelude::*;
use sinew_cli::benchmarks::{actuator_problem, unicycle_problem, UNICYCLE_X0};

fn backward_pass(c: &mut Criterion) {
    let mut solver = Solver::new(actuator_problem(1000, false), Options::default()).unwrap();
    solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    solver.compute_derivatives().unwrap();
    c.bench_function("backward pass, actuator-b T=1000 (box-QP)", |b| {
        b.iter(|| black_box(solver.bench_backward_pass().unwrap()))
    });
    let mut solver = Solver::new(unicycle_problem(100, false), Options::default()).unwrap();
    solver
        .solve(&SVector::from(UNICYCLE_X0), WarmStart::Zeros)
        .unwrap();
    solver.compute_derivatives().unwrap();
    c.bench_function("backward pass, unicycle T=100", |b| {
        b.iter(|| black_box(solver.bench_backward_pass().unwrap()))
    });
    c.bench_function("derivatives along the trajectory, unicycle T=100", |b| {
        b.iter(|| solver.compute_derivatives().unwrap())
    });
}

fn solves(c: &mut Criterion) {
    let x0 = SVector::from(UNICYCLE_X0);
    let mut solver = Solver::new(unicycle_problem(100, false), Options::default()).unwrap();
    c.bench_function("solve unicycle T=100 (iLQR)", |b| {
        b.iter(|| solver.solve(black_box(&x0), WarmStart::Zeros).unwrap().cost)
    });
    let mut solver = Solver::new(unicycle_problem(100, true), Options::full_ddp()).unwrap();
    c.bench_function("solve unicycle-boxed T=100 (full DDP)", |b| {
        b.iter(|| solver.solve(black_box(&x0), WarmStart::Zeros).unwrap().cost)
    });
    let mut solver = Solver::new(actuator_problem(1000, false), Options::default()).unwrap();
    c.bench_function("solve actuator-b T=1000 (iLQR)", |b| {
        b.iter(|| {
            solver
                .solve(black_box(&SVector::zeros()), WarmStart::Zeros)
                .unwrap()
                .cost
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = backward_pass, solves
}
criterion_main!(benches);
