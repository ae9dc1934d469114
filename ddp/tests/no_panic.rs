//! No user input makes the solver panic: arbitrary horizons, bounds, initial states, warm starts
//! and model coefficients (NaN and ±∞ included) give a solution or an error value.

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use sinew_costs::QuadraticCost;
use sinew_ddp::{ControlBounds, Mode, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::LinearDynamics;

fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0..10.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn solver_returns_a_value_for_any_input(
        horizon in 0usize..6,
        a in prop::collection::vec(any_number(), 4),
        b in prop::collection::vec(any_number(), 2),
        weights in prop::collection::vec(any_number(), 3),
        lower in any_number(),
        upper in any_number(),
        x0 in prop::collection::vec(any_number(), 2),
        warm in prop::collection::vec(any_number(), 0..7),
        full_ddp in any::<bool>(),
        constraint in prop::option::of((any_number(), any_number(), any_number())),
    ) {
        let dynamics = LinearDynamics::new(
            SMatrix::<f64, 2, 2>::from_row_slice(&a),
            SMatrix::<f64, 2, 1>::from_column_slice(&b),
            SVector::zeros(),
        );
        let cost = QuadraticCost::new(
            SMatrix::from_diagonal(&SVector::from([weights[0], weights[1]])),
            SMatrix::from_element(weights[2]),
        )
        .with_terminal(SMatrix::identity(), SVector::zeros());
        let mut problem = Problem::new(dynamics, cost, horizon)
            .with_bounds(ControlBounds::new(SVector::from([lower]), SVector::from([upper])));
        if let Some((row, lo, hi)) = constraint {
            problem = problem.with_linear_constraint(SVector::from([row]), lo, hi);
        }
        let options = Options {
            mode: if full_ddp { Mode::FullDdp } else { Mode::IterativeLqr },
            max_iterations: 20,
            ..Options::default()
        };
        if let Ok(mut solver) = Solver::new(problem, options) {
            let warm: Vec<SVector<f64, 1>> = warm.iter().map(|&v| SVector::from([v])).collect();
            let x0 = SVector::from([x0[0], x0[1]]);
            let _ = solver.solve(&x0, WarmStart::Controls(&warm));
            let _ = solver.solve(&x0, WarmStart::Previous);
            let _ = solver.solve(&x0, WarmStart::Zeros);
            // Whatever happened, the kept trajectory has the right shape.
            prop_assert_eq!(solver.solution().x.len(), horizon + 1);
        }
    }
}
