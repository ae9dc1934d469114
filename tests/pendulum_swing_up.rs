//! Pendulum swing-up from rest: iLQR and full DDP converge to the same optimum, which swings
//! the pendulum up (θ_T = π) under the torque limit — a torque smaller than m g l, so the
//! optimum must pump energy.

use std::f64::consts::PI;

use sinew::prelude::*;

const HORIZON: usize = 150; // 6 s at dt = 0.04 s
const LIMIT: f64 = 3.0; // N·m, below m g l = 9.81 N·m: no direct lift

fn problem(
) -> Problem<Discretized<Pendulum, Rk4>, TrackingCost<2, 1, SVector<f64, 2>, SVector<f64, 1>>, 2, 1>
{
    let cost = TrackingCost::new(
        SMatrix::from_diagonal(&SVector::from([0.01, 0.001])),
        SVector::from([PI, 0.0]),
        SMatrix::from_element(0.01),
        SVector::zeros(),
    )
    .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([1000.0, 100.0])));
    Problem::new(
        Discretized::new(Pendulum::default(), Rk4, 0.04),
        cost,
        HORIZON,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([LIMIT])))
}

fn solve(mode: Mode) -> Solution<2, 1> {
    let options = Options {
        mode,
        max_iterations: 1000,
        tolerance_cost: 1e-10,
        ..Options::default()
    };
    let mut solver = Solver::new(problem(), options).unwrap();
    // Rest, hanging down; a small push breaks the symmetry the same way for both modes.
    let u0 = vec![SVector::from([0.5]); HORIZON];
    solver
        .solve(&SVector::zeros(), WarmStart::Controls(&u0))
        .unwrap()
        .clone()
}

#[test]
fn both_modes_swing_up_to_the_same_optimum() {
    let ilqr = solve(Mode::IterativeLqr);
    let ddp = solve(Mode::FullDdp);
    for s in [&ilqr, &ddp] {
        assert!(s.converged(), "{:?}", s.status);
        let end = s.x[HORIZON];
        assert!(
            (end[0].abs() - PI).abs() < 0.02 && end[1].abs() < 0.1,
            "x_T = {end}"
        );
        assert!(s.max_abs_control() <= LIMIT + 1e-12);
        // The limit binds: it takes several swings.
        assert!(s.u.iter().filter(|u| u[0].abs() == LIMIT).count() > 5);
    }
    assert!(
        (ilqr.cost - ddp.cost).abs() / ddp.cost < 1e-6,
        "iLQR {} vs DDP {}",
        ilqr.cost,
        ddp.cost
    );
    let max_du = ilqr
        .u
        .iter()
        .zip(&ddp.u)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(max_du < 1e-2, "max |Δu| = {max_du} N·m");
}
