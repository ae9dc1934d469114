//! Where the paper's MPC tick spends its work, phase by phase, for instruction counting:
//!
//! ```sh
//! cargo build --release -p sinew-actuators --example tick_profile
//! for phase in none tick tick-rollout iteration bench-iteration derivatives backward rollout; do
//!   valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$phase \
//!     target/release/examples/tick_profile $phase 200 2>&1 | grep refs
//! done
//! target/release/examples/tick_profile time  # the phases' wall times, no valgrind
//! ```
//!
//! Every run first holds the MPC of `benches/mpc.rs` (screw-cable SEA, paper preset, semi-implicit
//! Euler in 4 sub-steps, T = 100 knots of 1 ms, one iteration per tick) at rest after a 0.5 rad
//! step for 2000 ticks (2 s), then repeats one phase N times: `tick` (a whole `Mpc::update`, on
//! the carried derivatives), `tick-rollout` (the same with `TickScheme::Rollout`, which rolls the
//! shifted controls out from the new state first),
//! `iteration` (a one-iteration solve from the held state and controls: `tick-rollout`'s work
//! without the shift), `bench-iteration` (the bench's "one iteration", from 1 mrad off rest, where the
//! step test stops the iteration before its line search), `derivatives` (f_x, f_u and the cost's
//! derivatives along the held trajectory), `backward` (one backward pass), `rollout` (one
//! forward rollout with the cost, as the line search does), `none` (nothing: the baseline to
//! subtract). (instructions of a phase − those of `none`) / N is the phase's count per call.
//! `time` runs each phase in 400 batches of 10 calls and prints the fastest and the
//! first-quartile batch's time per call (µs): on a loaded machine the fastest batches are the
//! ones no other process interrupted.

use std::hint::black_box;
use std::time::Instant;

use sinew_actuators::{tasks, ScrewCableSea};
use sinew_costs::{Cost, Reference, StepReference};
use sinew_ddp::{ControlBounds, Mpc, Options, Problem, Solver, TickScheme, WarmStart};
use sinew_dynamics::{Discretized, Dynamics, SVector, SemiImplicitEuler, TimeStep};

const DT: f64 = 1e-3;

/// A phase: its name and one call of it.
type Phase<'a> = (&'static str, Box<dyn FnMut() + 'a>);
const HORIZON: usize = 100;

fn problem<R: Reference<1>>(
    reference: R,
) -> Problem<impl Dynamics<4, 1> + TimeStep, impl Cost<4, 1>, 4, 1> {
    let sea = ScrewCableSea::paper();
    let task = tasks::position(&sea, reference);
    let dynamics = Discretized::new(sea, SemiImplicitEuler, DT).with_substeps(4);
    Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([10.0])))
}

fn main() {
    let mut args = std::env::args().skip(1);
    let phase = args.next().unwrap_or_else(|| "tick".into());
    let n: usize = args.next().map_or(1000, |s| s.parse().expect("N: a count"));
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let step = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([0.5]),
        step_knot: 20,
    };
    let mut mpc = Mpc::new(problem(step), options.clone(), 1).unwrap();
    mpc.initialize(0.0, &SVector::zeros()).unwrap();
    let mut rollout_mpc = Mpc::new(problem(step), options.clone(), 1)
        .unwrap()
        .with_tick_scheme(TickScheme::Rollout);
    rollout_mpc.initialize(0.0, &SVector::zeros()).unwrap();
    // The next state as predicted, slightly off: the estimate never matches exactly.
    let tick = |mpc: &mut Mpc<_, _, 4, 1>| {
        let t = mpc.t0() + DT;
        let x = mpc.solution().x[1] + SVector::from([1e-3, 0.0, 1e-5, 0.0]);
        black_box(mpc.update(t, &x).unwrap().cost);
    };
    for _ in 0..2000 {
        tick(&mut mpc);
        tick(&mut rollout_mpc);
    }
    // A solver on the same problem, holding the MPC's trajectory (whose horizon is past the
    // reference's step by now: the reference is 0.5 rad throughout).
    let mut solver = Solver::new(
        problem(SVector::from([0.5])),
        Options {
            max_iterations: 1,
            ..options.clone()
        },
    )
    .unwrap();
    let x0 = mpc.solution().x[0];
    let mpc_controls = mpc.solution().u.clone();
    solver
        .solve(&x0, WarmStart::Controls(&mpc_controls))
        .unwrap();
    let held = solver.solution().u.clone();
    let bench = bench_solver(&options);
    let (u, p) = (held.clone(), problem(SVector::from([0.5])));
    let rollout = || {
        let mut x = black_box(x0);
        let mut cost = 0.0;
        for (k, u) in u.iter().enumerate() {
            cost += p.cost().running(k, &x, u);
            x = p.dynamics().step(&x, u);
        }
        black_box(cost + p.cost().terminal(u.len(), &x));
    };
    let mut phases: Vec<Phase> = vec![
        ("tick", Box::new(|| tick(&mut mpc))),
        ("tick-rollout", Box::new(|| tick(&mut rollout_mpc))),
        (
            "iteration",
            Box::new(|| {
                let s = solver.solve(&x0, WarmStart::Controls(&held)).unwrap();
                black_box(s.cost);
            }),
        ),
        ("bench-iteration", Box::new(bench)),
        ("rollout", Box::new(rollout)),
    ];
    let (mut derivatives, mut backward) = phase_solvers(&options, x0, &mpc_controls);
    phases.push((
        "derivatives",
        Box::new(move || derivatives.compute_derivatives().unwrap()),
    ));
    phases.push((
        "backward",
        Box::new(move || assert!(backward.bench_backward_pass().unwrap())),
    ));
    match phase.as_str() {
        "none" => {}
        "time" => {
            for (name, f) in &mut phases {
                let mut batches: Vec<f64> = (0..400)
                    .map(|_| {
                        let started = Instant::now();
                        (0..10).for_each(|_| f());
                        started.elapsed().as_secs_f64() / 10.0
                    })
                    .collect();
                batches.sort_by(f64::total_cmp);
                println!(
                    "{name:16} fastest {:6.2} µs, first quartile {:6.2} µs",
                    batches[0] * 1e6,
                    batches[100] * 1e6
                );
            }
        }
        other => {
            let Some((_, f)) = phases.iter_mut().find(|(name, _)| *name == other) else {
                panic!("unknown phase {other}: none, time, tick, tick-rollout, iteration, bench-iteration, derivatives, backward, rollout")
            };
            (0..n).for_each(|_| f());
        }
    }
    drop(phases);
    println!("{phase} x{n}: cost {}", mpc.solution().cost);
}

/// Two solvers holding the one-iteration solve from x0 with the controls `held` (the phases
/// that call into a solver each get their own).
fn phase_solvers(
    options: &Options,
    x0: SVector<f64, 4>,
    held: &[SVector<f64, 1>],
) -> (
    Solver<impl Dynamics<4, 1> + TimeStep, impl Cost<4, 1>, 4, 1>,
    Solver<impl Dynamics<4, 1> + TimeStep, impl Cost<4, 1>, 4, 1>,
) {
    let one = || {
        let mut solver = Solver::new(
            problem(SVector::from([0.5])),
            Options {
                max_iterations: 1,
                ..options.clone()
            },
        )
        .unwrap();
        solver.solve(&x0, WarmStart::Controls(held)).unwrap();
        solver
    };
    (one(), one())
}

/// The bench's "one iteration": the problem solved at rest (0.5 rad), one iteration from a
/// 1 mrad motor-angle offset, then that iteration repeated from the controls it holds.
fn bench_solver(options: &Options) -> impl FnMut() {
    let sea = ScrewCableSea::paper();
    let rest = SVector::from([0.5 * sea.parameters.reduction, 0.0, 0.5, 0.0]);
    let x0 = rest + SVector::from([1e-3, 0.0, 0.0, 0.0]);
    let mut solver = Solver::new(problem(SVector::from([0.5])), options.clone()).unwrap();
    solver.solve(&rest, WarmStart::Zeros).unwrap();
    solver.set_iteration_limit(1);
    solver.solve(&x0, WarmStart::Previous).unwrap();
    let held = solver.solution().u.clone();
    move || {
        let s = solver.solve(&x0, WarmStart::Controls(&held)).unwrap();
        black_box(s.cost);
    }
}
