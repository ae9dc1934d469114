//! The feedback law against the policy formula evaluated by hand on a 3-knot policy, its
//! clamping, the safe modes, the sequence rule, and (proptest) a finite command within the
//! limits for any input.

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use sinew_executor::{
    Command, CommandMode, FeedbackLaw, LimitsError, Policy, SafeMode, SequenceError,
};

const T0: f64 = 2.0;
// Not a binary fraction, so t0 + k·dt − t0 ≠ k·dt: the knot lookup has to cope with rounding.
const DT: f64 = 0.01;

const U: [[f64; 1]; 3] = [[0.2], [0.6], [-0.4]];
const X: [[f64; 4]; 3] = [
    [0.1, 1.0, 0.001, 0.5],
    [0.2, 2.0, 0.002, 0.25],
    [0.25, -1.0, 0.004, 0.0],
];
const K: [[f64; 4]; 3] = [
    [-3.0, -0.1, 20.0, -0.5],
    [-2.0, -0.2, 10.0, 0.0],
    [-1.0, 0.0, 5.0, -0.3],
];
const X_HAT: [f64; 4] = [0.15, 1.2, 0.0, 0.4];
const TERMINAL: [f64; 4] = [0.35, -1.0, 0.006, 0.2];

fn policy(sequence: u32, terminal: bool) -> Policy<4, 1, 8> {
    let u: Vec<SVector<f64, 1>> = U.iter().map(|u| SVector::from(*u)).collect();
    let mut x: Vec<SVector<f64, 4>> = X.iter().map(|x| SVector::from(*x)).collect();
    if terminal {
        x.push(SVector::from(TERMINAL));
    }
    let k: Vec<SMatrix<f64, 1, 4>> = K.iter().map(|k| SMatrix::from_row_slice(k)).collect();
    Policy::from_slices(T0, DT, sequence, &u, &x, &k).unwrap()
}

fn law() -> FeedbackLaw<4, 1, 8> {
    FeedbackLaw::symmetric(SVector::from([1.0]), SafeMode::ZeroInput).unwrap()
}

/// u + Σ_j K_j (x̂_j − x*_j) on plain arrays.
fn by_hand(u: f64, x_star: [f64; 4], k: [f64; 4]) -> f64 {
    u + (0..4).map(|j| k[j] * (X_HAT[j] - x_star[j])).sum::<f64>()
}

fn midpoint(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    core::array::from_fn(|j| 0.5 * (a[j] + b[j]))
}

fn tracked(law: &mut FeedbackLaw<4, 1, 8>, t: f64) -> f64 {
    let command = law.command(t, &SVector::from(X_HAT));
    assert_eq!(command.mode, CommandMode::Tracking, "t = {t}");
    assert!(!command.clamped);
    command.input[0]
}

#[test]
fn command_equals_the_formula_at_knots_and_midway() {
    let mut law = law();
    law.set_policy(policy(1, false)).unwrap();
    // Worked out on paper: 0.2 − 3·0.05 − 0.1·0.2 + 20·(−0.001) − 0.5·(−0.1) = 0.06.
    assert!((tracked(&mut law, T0) - 0.06).abs() < 1e-12);
    // Midway 0–1: u* = 0.4, x* = mean of knots 0 and 1, K = K₀: 0.3875.
    assert!((tracked(&mut law, T0 + 0.5 * DT) - 0.3875).abs() < 1e-9);
    // Knot 1 (K₁ takes over exactly at the knot): 0.84.
    assert!((tracked(&mut law, T0 + DT) - 0.84).abs() < 1e-12);
    // Midway 1–2: 0.08. Knot 2: −0.44.
    assert!((tracked(&mut law, T0 + 1.5 * DT) - 0.08).abs() < 1e-9);
    assert!((tracked(&mut law, T0 + 2.0 * DT) - (-0.44)).abs() < 1e-12);

    // The same with the helper at many times: the general formula.
    for k in 0..3 {
        let t = T0 + k as f64 * DT;
        let expected = by_hand(U[k][0], X[k], K[k]);
        assert!((tracked(&mut law, t) - expected).abs() < 1e-12, "knot {k}");
    }
    for k in 0..2 {
        let t = T0 + (k as f64 + 0.5) * DT;
        let u_mid = 0.5 * (U[k][0] + U[k + 1][0]);
        let expected = by_hand(u_mid, midpoint(X[k], X[k + 1]), K[k]);
        assert!(
            (tracked(&mut law, t) - expected).abs() < 1e-9,
            "after knot {k}"
        );
    }
    // A quarter of the way: linear interpolation, not a midpoint special case.
    let t = T0 + 1.25 * DT;
    let x_star: [f64; 4] = core::array::from_fn(|j| 0.75 * X[1][j] + 0.25 * X[2][j]);
    let expected = by_hand(0.75 * U[1][0] + 0.25 * U[2][0], x_star, K[1]);
    assert!((tracked(&mut law, t) - expected).abs() < 1e-9);
}

#[test]
fn before_the_start_knot_zero_is_used_and_the_last_interval_holds() {
    let mut law = law();
    law.set_policy(policy(1, false)).unwrap();
    assert!((tracked(&mut law, T0 - 0.5) - 0.06).abs() < 1e-12);
    // No terminal state: u*, x* of knot 2 held over [t0 + 2dt, t0 + 3dt).
    assert!((tracked(&mut law, T0 + 2.5 * DT) - (-0.44)).abs() < 1e-9);
    assert!((tracked(&mut law, T0 + 3.0 * DT - 1e-7) - (-0.44)).abs() < 1e-9);
    // With a terminal state x* runs towards it: x* = mean(x₂, x_T), u* = u₂: −0.365.
    law.set_policy(policy(2, true)).unwrap();
    let expected = by_hand(U[2][0], midpoint(X[2], TERMINAL), K[2]);
    assert!((expected - (-0.365)).abs() < 1e-12);
    assert!((tracked(&mut law, T0 + 2.5 * DT) - expected).abs() < 1e-9);
}

#[test]
fn the_command_is_clamped_per_input() {
    // Two inputs; u = u* + K x̂ with x* = 0.
    let u = [SVector::from([0.5, -0.5]); 2];
    let x = [SVector::<f64, 2>::zeros(); 2];
    let k = [SMatrix::<f64, 2, 2>::from_row_slice(&[10.0, 0.0, 0.0, 10.0]); 2];
    let mut law: FeedbackLaw<2, 2, 4> = FeedbackLaw::new(
        SVector::from([-1.0, -2.0]),
        SVector::from([1.0, 3.0]),
        SafeMode::ZeroInput,
    )
    .unwrap();
    law.set_policy(Policy::from_slices(0.0, 0.1, 0, &u, &x, &k).unwrap())
        .unwrap();
    let within = law.command(0.0, &SVector::from([0.02, 0.1]));
    assert_eq!(within.mode, CommandMode::Tracking);
    assert!(!within.clamped);
    assert!((within.input - SVector::from([0.7, 0.5])).norm() < 1e-12);
    // Input 0 above its upper limit, input 1 below its lower one.
    let both = law.command(0.05, &SVector::from([1.0, -1.0]));
    assert_eq!(both.mode, CommandMode::Tracking);
    assert!(both.clamped);
    assert_eq!(both.input, SVector::from([1.0, -2.0]));
    // Just inside the asymmetric box, then one input clamped: enough to report it.
    let inside = law.command(0.05, &SVector::from([0.0, 0.3]));
    assert!(!inside.clamped);
    assert!((inside.input - SVector::from([0.5, 2.5])).norm() < 1e-12);
    let one = law.command(0.05, &SVector::from([0.0, 0.4]));
    assert!(one.clamped);
    assert_eq!(one.input, SVector::from([0.5, 3.0]));
}

fn damping_law(kd: f64) -> FeedbackLaw<4, 1, 8> {
    FeedbackLaw::symmetric(SVector::from([1.0]), SafeMode::motor_velocity_damping(kd)).unwrap()
}

fn safe(command: Command<1>, mode: CommandMode, current: f64) {
    assert_eq!(command.mode, mode);
    assert!(
        (command.input[0] - current).abs() < 1e-15,
        "{command:?} ≠ {current}"
    );
}

#[test]
fn no_policy_and_stale_policy_use_the_safe_mode() {
    let x_hat = SVector::from([5.0, 20.0, 0.1, -3.0]);
    // Zero current, with and without a policy that has gone stale.
    let mut law = law();
    safe(law.command(T0, &x_hat), CommandMode::NoPolicy, 0.0);
    law.set_policy(policy(1, false)).unwrap();
    let end = T0 + 3.0 * DT;
    assert!((law.policy().unwrap().end_time() - end).abs() < 1e-15);
    safe(law.command(end, &x_hat), CommandMode::Stale, 0.0);
    safe(law.command(end + 100.0, &x_hat), CommandMode::Stale, 0.0);
    assert_eq!(law.command(end - 1e-6, &x_hat).mode, CommandMode::Tracking);
    // Damping on the motor velocity only: i = −kd·θ̇m, whatever the angles.
    let mut law = damping_law(0.02);
    safe(law.command(T0, &x_hat), CommandMode::NoPolicy, -0.4);
    law.set_policy(policy(1, false)).unwrap();
    safe(law.command(end, &x_hat), CommandMode::Stale, -0.4);
    // The safe command is clamped too.
    let fast = SVector::from([0.0, -500.0, 0.0, 0.0]);
    let command = law.command(end, &fast);
    safe(command, CommandMode::Stale, 1.0);
    assert!(command.clamped);
    // Clearing the policy returns to NoPolicy.
    law.clear_policy();
    safe(law.command(T0, &x_hat), CommandMode::NoPolicy, -0.4);
    assert_eq!(law.safe_commands(), 4);
}

#[test]
fn non_finite_input_gives_a_finite_safe_command() {
    let mut law = damping_law(0.02);
    law.set_policy(policy(1, false)).unwrap();
    let good = SVector::from(X_HAT);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for j in 0..4 {
            let mut x_hat = good;
            x_hat[j] = bad;
            let command = law.command(T0, &x_hat);
            assert_eq!(command.mode, CommandMode::BadInput);
            assert!(command.input[0].is_finite());
            // The damping meets the bad value (0 · NaN is NaN too): zero current.
            safe(command, CommandMode::BadInput, 0.0);
        }
        // A bad time with a good estimate: damping on the good estimate.
        safe(law.command(bad, &good), CommandMode::BadInput, -0.02 * 1.2);
    }
    // NaN damping gains: zero current.
    law.set_safe_mode(SafeMode::motor_velocity_damping(f64::NAN));
    safe(law.command(f64::NAN, &good), CommandMode::BadInput, 0.0);
    safe(law.command(100.0, &good), CommandMode::Stale, 0.0);
    // An estimate so large that the affine law overflows (finite but absurd) is bad input.
    law.set_safe_mode(SafeMode::ZeroInput);
    let huge = SVector::from([f64::MAX, f64::MAX, -f64::MAX, 0.0]);
    safe(law.command(T0, &huge), CommandMode::BadInput, 0.0);
}

#[test]
fn older_or_equal_sequence_numbers_are_rejected() {
    let mut law = law();
    // Any policy is accepted when none is held.
    law.set_policy(policy(10, false)).unwrap();
    assert_eq!(
        law.set_policy(policy(9, true)),
        Err(SequenceError {
            held: 10,
            offered: 9
        })
    );
    assert_eq!(
        law.set_policy(policy(10, true)),
        Err(SequenceError {
            held: 10,
            offered: 10
        })
    );
    // The old policy is kept: no terminal state, so the last interval still holds −0.44.
    assert_eq!(law.policy().unwrap().sequence(), 10);
    assert!((tracked(&mut law, T0 + 2.5 * DT) - (-0.44)).abs() < 1e-9);
    law.set_policy(policy(11, true)).unwrap();
    assert_eq!(law.policy().unwrap().sequence(), 11);
    // Serial-number arithmetic: the counter may wrap.
    let mut law = self::law();
    law.set_policy(policy(u32::MAX - 1, false)).unwrap();
    law.set_policy(policy(u32::MAX, false)).unwrap();
    law.set_policy(policy(0, false)).unwrap();
    law.set_policy(policy(5, false)).unwrap();
    assert!(law.set_policy(policy(u32::MAX, false)).is_err());
    // Half the number space ahead counts as behind.
    assert!(law.set_policy(policy(5 + (1 << 31), false)).is_err());
    law.set_policy(policy(5 + (1 << 31) - 1, false)).unwrap();
    // After clear_policy anything goes.
    law.clear_policy();
    law.set_policy(policy(0, false)).unwrap();
    let message = SequenceError {
        held: 3,
        offered: 2,
    }
    .to_string();
    assert!(message.contains('2') && message.contains('3'));
}

#[test]
fn limits_must_be_finite_and_admit_zero() {
    let check = |lower: f64, upper: f64| {
        FeedbackLaw::<4, 1, 2>::new(
            SVector::from([lower]),
            SVector::from([upper]),
            SafeMode::ZeroInput,
        )
        .map(|_| ())
    };
    assert!(check(-1.0, 1.0).is_ok());
    assert!(check(0.0, 0.0).is_ok());
    for (lower, upper) in [
        (1.0, 2.0),
        (-2.0, -1.0),
        (1.0, -1.0),
        (f64::NAN, 1.0),
        (-1.0, f64::NAN),
        (f64::NEG_INFINITY, 1.0),
        (-1.0, f64::INFINITY),
    ] {
        let error = check(lower, upper).unwrap_err();
        assert_eq!(error.input, 0);
        assert!(
            error.lower.to_bits() == lower.to_bits() && error.upper.to_bits() == upper.to_bits()
        );
    }
    // set_limits keeps the old limits on error.
    let mut law = law();
    assert_eq!(
        law.set_limits(SVector::from([-1.0]), SVector::from([-0.5])),
        Err(LimitsError {
            input: 0,
            lower: -1.0,
            upper: -0.5
        })
    );
    assert_eq!(law.limits().1[0], 1.0);
    law.set_limits(SVector::from([-0.1]), SVector::from([0.2]))
        .unwrap();
    law.set_policy(policy(1, false)).unwrap();
    let command = law.command(T0 + DT, &SVector::from(X_HAT));
    assert!(command.clamped && command.input[0] == 0.2);
}

/// Any f64, with the special values and huge magnitudes much more often than uniform.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(f64::MAX), Just(-f64::MAX), Just(1e300), Just(-1e300)],
    ]
}

/// Finite knot values, from tiny to huge.
fn knot_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0..100.0f64,
        1 => any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn the_command_is_always_finite_and_within_limits(
        values in prop::collection::vec(knot_value(), 3 * (2 + 4 + 8)),
        t0 in -1e3..1e3f64,
        dt in 1e-6..1.0f64,
        knots in 1usize..=3,
        limits in prop::array::uniform4(0.0..50.0f64),
        damping in prop::option::of(prop::array::uniform8(any_value())),
        t in any_value(),
        t_offset in -2.0..5.0f64,
        x_hat in prop::array::uniform4(any_value()),
        has_policy in any::<bool>(),
    ) {
        let chunk = |k: usize| &values[k * 14..(k + 1) * 14];
        let u: Vec<SVector<f64, 2>> = (0..knots).map(|k| SVector::from_column_slice(&chunk(k)[..2])).collect();
        let x: Vec<SVector<f64, 4>> = (0..knots).map(|k| SVector::from_column_slice(&chunk(k)[2..6])).collect();
        let gains: Vec<SMatrix<f64, 2, 4>> = (0..knots).map(|k| SMatrix::from_column_slice(&chunk(k)[6..])).collect();
        let lower = SVector::from([-limits[0], -limits[1]]);
        let upper = SVector::from([limits[2], limits[3]]);
        let safe_mode = match damping {
            None => SafeMode::ZeroInput,
            Some(g) => SafeMode::Damping { gains: SMatrix::from_column_slice(&g) },
        };
        let mut law: FeedbackLaw<4, 2, 3> = FeedbackLaw::new(lower, upper, safe_mode).unwrap();
        if has_policy {
            // Keep t0 + len·dt finite, as from_slices requires.
            let policy = Policy::from_slices(t0, dt, 0, &u, &x, &gains).unwrap();
            law.set_policy(policy).unwrap();
        }
        // Half the time near the horizon, to hit the knots, the interior and the end.
        let times = [t, t0 + t_offset * knots as f64 * dt];
        for t in times {
            let command = law.command(t, &SVector::from(x_hat));
            for i in 0..2 {
                let c = command.input[i];
                prop_assert!(c.is_finite(), "{command:?}");
                prop_assert!(lower[i] <= c && c <= upper[i], "{command:?}");
            }
            let bad = !t.is_finite() || x_hat.iter().any(|v| !v.is_finite());
            if bad {
                prop_assert_eq!(command.mode, CommandMode::BadInput);
            }
            if !has_policy && !bad {
                prop_assert_eq!(command.mode, CommandMode::NoPolicy);
            }
        }
    }
}
