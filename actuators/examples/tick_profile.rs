//! Where the paper's MPC tick spends its work, phase by phase, for instruction counting:
//!
//! ```sh
//! cargo build --release -p sinew-actuators --example tick_profile
//! for phase in none tick derivatives backward rollout; do
//!   valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$phase \
//!     target/release/examples/tick_profile $phase 2000 2>&1 | grep refs
//! done
//! ```
//!
//! Every run first holds the MPC of `benches/mpc.rs` (screw-cable SEA, paper preset, semi-implicit
//! Euler in 4 sub-steps, T = 100 knots of 1 ms, one iteration per tick) at rest after a 0.5 rad
//! step for 2000 ticks (2 s), then repeats one phase N times: `tick` (a whole `Mpc::update`),
//! `derivatives` (f_x, f_u and the cost's derivatives along the held trajectory), `backward` (one
//! backward pass), `rollout` (one forward rollout with the cost, as the line search does), `none`
//! (nothing: the baseline to subtract). (instructions of a phase − those of `none`) / N is the
//! phase's count per call.

use std::hint::black_box;

use sinew_actuators::{tasks, ScrewCableSea};
use sinew_costs::{Cost, Reference, StepReference};
use sinew_ddp::{ControlBounds, Mpc, Options, Problem, Solver, WarmStart};
use sinew_dynamics::{Discretized, Dynamics, SVector, SemiImplicitEuler, TimeStep};

const DT: f64 = 1e-3;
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
    let mut t = 0.0;
    let mut tick = |mpc: &mut Mpc<_, _, 4, 1>| {
        t += DT;
        // The next state as predicted, slightly off: the estimate never matches exactly.
        let x = mpc.solution().x[1] + SVector::from([1e-3, 0.0, 1e-5, 0.0]);
        black_box(mpc.update(t, &x).unwrap().cost);
    };
    for _ in 0..2000 {
        tick(&mut mpc);
    }
    // A solver on the same problem, holding the MPC's trajectory (whose horizon is past the
    // reference's step by now: the reference is 0.5 rad throughout).
    let mut solver = Solver::new(
        problem(SVector::from([0.5])),
        Options {
            max_iterations: 1,
            ..options
        },
    )
    .unwrap();
    let x0 = mpc.solution().x[0];
    solver
        .solve(&x0, WarmStart::Controls(&mpc.solution().u.clone()))
        .unwrap();
    match phase.as_str() {
        "none" => {}
        "tick" => (0..n).for_each(|_| tick(&mut mpc)),
        "derivatives" => (0..n).for_each(|_| solver.compute_derivatives().unwrap()),
        "backward" => (0..n).for_each(|_| assert!(solver.bench_backward_pass().unwrap())),
        "rollout" => {
            let s = solver.solution();
            let (u, p) = (s.u.clone(), solver.problem());
            for _ in 0..n {
                let mut x = black_box(x0);
                let mut cost = 0.0;
                for (k, u) in u.iter().enumerate() {
                    cost += p.cost().running(k, &x, u);
                    x = p.dynamics().step(&x, u);
                }
                black_box(cost + p.cost().terminal(u.len(), &x));
            }
        }
        other => panic!("unknown phase {other}: none, tick, derivatives, backward, rollout"),
    }
    println!("{phase} x{n}: cost {}", mpc.solution().cost);
}
