//! Equality constraints: a double integrator driven to a terminal state with least effort
//! (Knots::Terminal, two equality rows). Truth: the minimum-energy control u* = Gᵀ(GGᵀ)⁻¹d of
//! the reachability map G, and its multiplier ν = −r(GGᵀ)⁻¹d.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use sinew_costs::QuadraticCost;
use sinew_ddp::{Knots, LinearRows, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::LinearDynamics;

const T: usize = 30;
const DT: f64 = 0.1;
const R: f64 = 0.5;

#[test]
fn terminal_equality_gives_the_minimum_energy_control() {
    let a = SMatrix::<f64, 2, 2>::new(1.0, DT, 0.0, 1.0);
    let b = SMatrix::<f64, 2, 1>::new(0.5 * DT * DT, DT);
    let x0 = SVector::<f64, 2>::new(0.2, -0.1);
    let target = SVector::<f64, 2>::new(1.0, 0.0);

    // G = [A^{T−1}B … AB B], d = target − A^T x0.
    let mut g = DMatrix::<f64>::zeros(2, T);
    let mut power = SMatrix::<f64, 2, 2>::identity();
    for k in (0..T).rev() {
        let column = power * b;
        g[(0, k)] = column[0];
        g[(1, k)] = column[1];
        power *= a;
    }
    let free = power * x0;
    let d = DVector::from_column_slice((target - free).as_slice());
    let gram = &g * g.transpose();
    let w = gram.clone().lu().solve(&d).unwrap();
    let u_star = g.transpose() * &w;
    let cost_star = 0.5 * R * u_star.norm_squared();
    let nu = -w * R;

    let cost = QuadraticCost::new(SMatrix::<f64, 2, 2>::zeros(), SMatrix::from_element(R))
        .with_terminal(SMatrix::zeros(), SVector::zeros());
    let e = |i: usize| SVector::<f64, 2>::from_fn(|j, _| if i == j { 1.0 } else { 0.0 });
    let z = SVector::<f64, 1>::zeros();
    let problem = Problem::new(LinearDynamics::new(a, b, SVector::zeros()), cost, T)
        .with_constraint(
            "terminal state",
            Knots::Terminal,
            LinearRows::equalities(&[(e(0), z, target[0]), (e(1), z, target[1])]),
        );
    let mut solver = Solver::new(problem, Options::default()).unwrap();
    let s = solver.solve(&x0, WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);
    assert!(s.max_violation <= 1e-8, "violation {:e}", s.max_violation);
    assert!(
        ((s.cost - cost_star) / cost_star).abs() < 1e-7,
        "{} vs {cost_star}",
        s.cost
    );
    for k in 0..T {
        assert!((s.u[k][0] - u_star[k]).abs() < 1e-5, "u[{k}]");
    }
    let terminal = s.multipliers_at(T);
    for i in 0..2 {
        assert!(
            (terminal[i] - nu[i]).abs() < 1e-4 * nu.amax(),
            "ν[{i}] = {} vs {}",
            terminal[i],
            nu[i]
        );
    }
    // Running knots carry no multiplier of a terminal constraint.
    assert!((0..T).all(|k| s.multipliers_at(k).iter().all(|v| *v == 0.0)));
}
