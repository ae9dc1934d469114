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
