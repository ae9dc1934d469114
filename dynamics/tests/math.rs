//! The overflow-free tanh equals f64::tanh and its derivative 1 − tanh² (first and second
//! order, through num-dual) over the whole real line, where num-dual's own gives NaN.

use num_dual::{Dual2_64, Dual64};
use proptest::prelude::*;
use sinew_dynamics::math::tanh;

proptest! {
    #[test]
    fn value_and_derivatives_match_the_analytic_ones(z in -1e4f64..1e4) {
        let t = z.tanh();
        let first = tanh(Dual64::new(z, 1.0));
        prop_assert!((first.re - t).abs() <= 1e-15); // within an ulp of f64::tanh
        prop_assert!((tanh(z) - t).abs() <= 1e-15);
        prop_assert!((first.eps - (1.0 - t * t)).abs() <= 1e-14, "d/dz at {}: {}", z, first.eps);
        let second = tanh(Dual2_64::new(z, 1.0, 0.0));
        prop_assert!((second.v2 - (-2.0 * t * (1.0 - t * t))).abs() <= 1e-13, "d²/dz² at {}: {}", z, second.v2);
    }
}

#[test]
fn saturated_arguments_stay_finite() {
    for z in [710.0, 800.0, 1e6, -1e6, f64::MAX / 4.0] {
        let d = tanh(Dual64::new(z, 1.0));
        assert_eq!(d.re, z.signum());
        assert_eq!(d.eps, 0.0);
    }
}

#[test]
fn the_saturation_shortcut_is_exact_in_f64() {
    // A fine grid through the shortcut's threshold (|z| = 19.1) and the transition region.
    for i in -25_000..=25_000 {
        let z = i as f64 * 1e-3;
        let t = z.tanh();
        let first = tanh(Dual64::new(z, 1.0));
        assert!((first.re - t).abs() <= 1e-15, "tanh({z}) = {}", first.re);
        assert!(
            (first.eps - (1.0 - t * t)).abs() <= 1e-14,
            "d/dz at {z}: {}",
            first.eps
        );
        let second = tanh(Dual2_64::new(z, 1.0, 0.0));
        let exact = -2.0 * t * (1.0 - t * t);
        assert!(
            (second.v2 - exact).abs() <= 1e-13,
            "d²/dz² at {z}: {}",
            second.v2
        );
    }
}

/// The distance in units in the last place between two f64 of the same sign.
fn ulps(a: f64, b: f64) -> u64 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
}

#[test]
fn the_f64_evaluation_is_within_4_ulp_of_std() {
    let mut worst = (0, 0.0);
    let mut check = |z: f64| {
        let error = ulps(tanh(z), z.tanh());
        if error > worst.0 {
            worst = (error, z);
        }
    };
    // A fine grid through both branches, their boundary at |z| = 0.625 and the saturation.
    for i in -400_000..=400_000 {
        check(i as f64 * 6e-5);
    }
    // Arguments down to the subnormals, where the rational branch must keep the relative
    // accuracy (1 − e^{−2|z|} would lose it: the old formula was 5e-9 off at 1e-8).
    for i in 0..=3_000 {
        let z = 10f64.powf(-300.0 + i as f64 * 0.1);
        check(z);
        check(-z);
    }
    // The neighbours of the boundaries, to the last bit.
    for boundary in [0.625, 19.1] {
        let mut z = boundary;
        for _ in 0..100 {
            check(z);
            check(-z);
            z = f64::from_bits(z.to_bits() - 1);
        }
    }
    assert!(worst.0 <= 4, "{} ulp at z = {}", worst.0, worst.1);
}

#[test]
fn every_scalar_type_has_the_f64_value_and_the_derivatives_of_one_minus_tanh_squared() {
    use num_dual::Dual3_64;
    for i in -4_000..=4_000 {
        let z = i as f64 * 6e-3;
        let t = tanh(z);
        let s = 1.0 - t * t;
        let first = tanh(Dual64::new(z, 1.0));
        assert_eq!(first.re, t);
        assert_eq!(first.eps, s);
        let third = tanh(Dual3_64::new(z, 1.0, 0.0, 0.0));
        assert_eq!(third.re, t);
        assert!((third.v1 - s).abs() <= 1e-15);
        assert!((third.v2 - (-2.0 * t * s)).abs() <= 1e-14, "d²/dz² at {z}");
        let exact = -2.0 * s * (1.0 - 3.0 * t * t);
        assert!(
            (third.v3 - exact).abs() <= 1e-13,
            "d³/dz³ at {z}: {}",
            third.v3
        );
    }
}
