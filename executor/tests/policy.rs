//! `Policy::from_slices`: a horizon longer than the capacity is an error naming both lengths,
//! the terminal state, and errors that name the knot and the quantity.

use nalgebra::{SMatrix, SVector};
use sinew_executor::{KnotQuantity, Policy, PolicyError};

type U = SVector<f64, 1>;
type X = SVector<f64, 4>;
type G = SMatrix<f64, 1, 4>;

/// Knot k: u = [k], x = [k, 10k, 100k, 1000k], K = [−k, …].
fn knots(n: usize) -> (Vec<U>, Vec<X>, Vec<G>) {
    let u = (0..n).map(|k| U::from([k as f64])).collect();
    let x = (0..n)
        .map(|k| X::from([1.0, 10.0, 100.0, 1000.0]) * k as f64)
        .collect();
    let g = (0..n)
        .map(|k| G::from_row_slice(&[-1.0, -2.0, -3.0, -4.0]) * k as f64)
        .collect();
    (u, x, g)
}

#[test]
fn a_horizon_longer_than_the_capacity_is_an_error_naming_both() {
    // 10 controls, 10 gains, 11 states (a DDP solution over 10 knots) into room for 4.
    let (u, x, g) = knots(11);
    let e = Policy::<4, 1, 4>::from_slices(1.0, 0.5, 3, &u[..10], &x, &g[..10]).unwrap_err();
    assert_eq!(
        e,
        PolicyError::HorizonExceedsCapacity {
            knots: 10,
            capacity: 4
        }
    );
    let message = e.to_string();
    assert!(
        message.contains("10 knots") && message.contains("capacity 4"),
        "{message}"
    );
    // One knot over is refused too; the capacity itself fits whole.
    assert!(Policy::<4, 1, 9>::from_slices(1.0, 0.5, 3, &u[..10], &x, &g[..10]).is_err());
    let policy: Policy<4, 1, 10> =
        Policy::from_slices(1.0, 0.5, 3, &u[..10], &x, &g[..10]).unwrap();
    assert_eq!(policy.len(), 10);
    assert!(!policy.is_empty());
    assert_eq!(policy.sequence(), 3);
    assert_eq!(policy.start_time(), 1.0);
    assert_eq!(policy.knot_period(), 0.5);
    assert_eq!(policy.end_time(), 6.0);
    assert_eq!(policy.feedforward(), &u[..10]);
    assert_eq!(policy.states(), &x[..10]);
    assert_eq!(policy.gains(), &g[..10]);
    assert_eq!(policy.terminal_state(), &x[10]);
}

#[test]
fn the_shortest_slice_sets_the_length() {
    // As a DDP solution: T controls and gains, T + 1 states.
    let (u, x, g) = knots(6);
    let policy: Policy<4, 1, 16> = Policy::from_slices(0.0, 1e-3, 0, &u[..5], &x, &g[..5]).unwrap();
    assert_eq!(policy.len(), 5);
    assert_eq!(policy.terminal_state(), &x[5]);
    assert!((policy.end_time() - 5e-3).abs() < 1e-15);
    // As many states as controls: the last state is held.
    let policy: Policy<4, 1, 16> = Policy::from_slices(0.0, 1e-3, 0, &u, &x[..3], &g).unwrap();
    assert_eq!(policy.len(), 3);
    assert_eq!(policy.terminal_state(), &x[2]);
    // Exactly the capacity, with no extra state.
    let policy: Policy<4, 1, 6> = Policy::from_slices(0.0, 1e-3, 0, &u, &x, &g).unwrap();
    assert_eq!(policy.len(), 6);
    assert_eq!(policy.terminal_state(), &x[5]);
}

#[test]
fn the_policy_is_plain_data() {
    fn is_copy<T: Copy>() {}
    is_copy::<Policy<4, 1, 100>>();
    let (u, x, g) = knots(3);
    let a: Policy<4, 1, 3> = Policy::from_slices(0.0, 1.0, 0, &u, &x, &g).unwrap();
    let b = a;
    assert_eq!(a, b);
    // Fixed size: (NU + NX + NU·NX)·CAP + NX values and a few scalars, no pointer to a heap.
    assert!(core::mem::size_of::<Policy<4, 1, 3>>() >= 8 * ((1 + 4 + 4) * 3 + 4));
}

fn error(u: &[U], x: &[X], g: &[G], t0: f64, dt: f64) -> PolicyError {
    Policy::<4, 1, 8>::from_slices(t0, dt, 0, u, x, g).unwrap_err()
}

#[test]
fn bad_timing_is_refused() {
    let (u, x, g) = knots(3);
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = error(&u, &x, &g, 0.0, dt);
        assert!(
            matches!(e, PolicyError::InvalidKnotPeriod { dt: d } if d.to_bits() == dt.to_bits()),
            "{e:?}"
        );
    }
    // A finite dt whose horizon end overflows.
    assert!(matches!(
        error(&u, &x, &g, 0.0, f64::MAX),
        PolicyError::InvalidKnotPeriod { .. }
    ));
    for t0 in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            error(&u, &x, &g, t0, 1.0),
            PolicyError::NonFiniteStartTime { .. }
        ));
    }
    assert_eq!(error(&[], &x, &g, 0.0, 1.0), PolicyError::NoKnots);
    assert_eq!(error(&u, &[], &g, 0.0, 1.0), PolicyError::NoKnots);
    let (u0, x0, g0) = knots(2);
    assert_eq!(
        Policy::<4, 1, 0>::from_slices(0.0, 1.0, 0, &u0, &x0, &g0).unwrap_err(),
        PolicyError::HorizonExceedsCapacity {
            knots: 2,
            capacity: 0
        }
    );
}

#[test]
fn non_finite_values_are_named_by_knot_and_quantity() {
    let (mut u, x, g) = knots(4);
    u[2][0] = f64::NAN;
    let e = error(&u, &x, &g, 0.0, 1.0);
    assert!(matches!(
        e,
        PolicyError::NonFinite { knot: 2, quantity: KnotQuantity::Feedforward { input: 0 }, value } if value.is_nan()
    ));
    assert_eq!(
        e.to_string(),
        "knot 2: feedforward u*[0] = NaN is not finite"
    );

    let (u, mut x, g) = knots(4);
    x[1][3] = f64::INFINITY;
    let e = error(&u, &x, &g, 0.0, 1.0);
    assert_eq!(
        e,
        PolicyError::NonFinite {
            knot: 1,
            quantity: KnotQuantity::State { state: 3 },
            value: f64::INFINITY
        }
    );
    assert_eq!(e.to_string(), "knot 1: state x*[3] = inf is not finite");

    let (u, x, mut g) = knots(4);
    g[3][(0, 2)] = f64::NEG_INFINITY;
    let e = error(&u, &x, &g, 0.0, 1.0);
    assert_eq!(
        e,
        PolicyError::NonFinite {
            knot: 3,
            quantity: KnotQuantity::Gain { input: 0, state: 2 },
            value: f64::NEG_INFINITY
        }
    );
    assert_eq!(e.to_string(), "knot 3: gain K[0, 2] = -inf is not finite");

    // The terminal state is checked as knot len …
    let (u, mut x, g) = knots(5);
    x[4][0] = f64::NAN;
    let e = Policy::<4, 1, 8>::from_slices(0.0, 1.0, 0, &u[..4], &x, &g[..4]).unwrap_err();
    assert!(matches!(
        e,
        PolicyError::NonFinite {
            knot: 4,
            quantity: KnotQuantity::State { state: 0 },
            ..
        }
    ));
    // … and states past it are not read.
    let (u, mut x, g) = knots(10);
    x[9][0] = f64::NAN;
    assert!(Policy::<4, 1, 8>::from_slices(0.0, 1.0, 0, &u[..8], &x, &g[..8]).is_ok());
}
