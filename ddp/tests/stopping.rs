//! The stopping rule does not depend on the horizon: crocoddyl's unicycle towards the origin
//! (x0 = [−1, −1, 1], l = ½‖10x‖² + ½‖u‖², l_T = ½‖10x‖², dt = 0.1 s) reaches crocoddyl
//! 3.2.1's optimum (DDP, th_stop 1e-9; bench-compare/reference/unicycle_optima.json) to 1e-7
//! relative at T = 20, 100 and 1000 with the default options.

use nalgebra::{SMatrix, SVector};
use sinew_costs::QuadraticCost;
use sinew_ddp::{Mode, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::Unicycle;

fn solve(horizon: usize, mode: Mode) -> (f64, usize, sinew_ddp::Status) {
    let cost = QuadraticCost::new(
        SMatrix::<f64, 3, 3>::identity() * 100.0,
        SMatrix::identity(),
    )
    .with_terminal(SMatrix::identity() * 100.0, SVector::zeros());
    let problem = Problem::new(Unicycle::default(), cost, horizon);
    let options = Options {
        mode,
        ..Options::default()
    };
    let mut solver = Solver::new(problem, options).unwrap();
    let s = solver
        .solve(&SVector::from([-1.0, -1.0, 1.0]), WarmStart::Zeros)
        .unwrap();
    (s.cost, s.iterations, s.status)
}

#[test]
fn unicycle_reaches_crocoddyls_optimum_at_every_horizon() {
    // crocoddyl 3.2.1 SolverDDP, th_stop = 1e-9 (shared anchors, reference/unicycle.json).
    for (horizon, optimum) in [
        (20, 249.56089793083197),
        (100, 250.0393199732009),
        (1000, 250.15780493250605),
    ] {
        for mode in [Mode::IterativeLqr, Mode::FullDdp] {
            let (cost, iterations, status) = solve(horizon, mode);
            let relative = (cost - optimum) / optimum;
            assert!(status.converged(), "T = {horizon} {mode:?}: {status:?}");
            assert!(
                relative.abs() < 1e-7,
                "T = {horizon} {mode:?}: {cost} after {iterations} iterations ({status:?}), {relative:e} from crocoddyl"
            );
        }
    }
}
