//! The forward-mode AD derivatives of every textbook model against central finite differences,
//! and the analytic override of `LinearDynamics` against the AD default.
//!
//! Tolerances.
//! - First order, `h = 1e-6`: central differences have truncation error O(h²‖f'''‖) ≈ 1e-12
//!   and round-off O(ε‖f‖/h) ≈ 1e-10 for the bounded states used here (measured worst: 3e-9),
//!   so 1e-6 leaves a wide margin; the smallest sizeable entries (f_u of the dt = 0.01 models,
//!   ~1e-2) are still checked to 1e-4 relative.
//! - Second order, `h = 1e-4` for both nested central differences: truncation O(h²) ≈ 1e-8,
//!   round-off O(ε‖λ‖‖f‖/h²) ≈ 2e-16 · 2 · 10 / 1e-8 ≈ 5e-7 in the worst case here (‖λ‖∞ ≤ 2,
//!   ‖f‖∞ ≲ 10; measured worst over 3·10³ samples per model: 1.5e-7, and 2e-6 for the cart-pole
//!   vector field whose ‖f‖ reaches ~30). Hence 1e-5. The error is measured relative to
//!   max(1, |entry|), so entries far below 1e-5 (the cart-pole f_uu at dt = 0.01 is ~1e-6) are
//!   not resolved by the discretised models; the `Curved` map below has O(1) entries in every
//!   block so that each AD pass is still checked with full sensitivity.

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use sinew_dynamics::models::{CartPole, LinearDynamics, Pendulum, Unicycle};
use sinew_dynamics::{
    check, Discretized, Dynamics, ExplicitEuler, Linearization, Rk4, Scalar, SecondOrder,
    SemiImplicitEuler,
};

const FIRST_ORDER_H: f64 = 1e-6;
const FIRST_ORDER_TOL: f64 = 1e-6;
const SECOND_ORDER_H: f64 = 1e-4;
const SECOND_ORDER_TOL: f64 = 1e-5;
const DT: f64 = 0.01;

/// A model seen only through its `step`: every derivative comes from the trait defaults (AD).
struct AdOnly<D>(D);

impl<D: Dynamics<NX, NU>, const NX: usize, const NU: usize> Dynamics<NX, NU> for AdOnly<D> {
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        self.0.step(x, u)
    }
}

/// A fixed, "random-looking" 4×2 linear model (no structure the AD could get right by luck).
fn linear_model() -> LinearDynamics<4, 2> {
    #[rustfmt::skip]
    let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
         0.91, -0.23,  0.07,  0.40,
         0.13,  1.02, -0.51,  0.02,
        -0.37,  0.29,  0.88, -0.14,
         0.05, -0.61,  0.33,  0.97,
    ]);
    #[rustfmt::skip]
    let b = SMatrix::<f64, 4, 2>::from_row_slice(&[
         0.30, -0.12,
        -0.07,  0.45,
         0.21,  0.09,
        -0.58,  0.16,
    ]);
    LinearDynamics::new(a, b, SVector::from([0.11, -0.27, 0.05, 0.33]))
}

fn pendulum_rk4() -> Discretized<Pendulum, Rk4> {
    Discretized::new(Pendulum::default(), Rk4, DT)
}

fn pendulum_euler() -> Discretized<Pendulum, ExplicitEuler> {
    Discretized::new(Pendulum::default(), ExplicitEuler, DT)
}

fn pendulum_semi_implicit() -> Discretized<Pendulum, SemiImplicitEuler> {
    Discretized::new(Pendulum::default(), SemiImplicitEuler, DT)
}

fn cartpole_rk4() -> Discretized<CartPole, Rk4> {
    Discretized::new(CartPole::default(), Rk4, DT)
}

fn cartpole_rk4_substeps() -> Discretized<CartPole, Rk4> {
    Discretized::new(CartPole::default(), Rk4, DT).with_substeps(3)
}

/// An SVector with every entry in `range`.
fn vector<const N: usize>(range: std::ops::Range<f64>) -> impl Strategy<Value = SVector<f64, N>> {
    proptest::array::uniform::<_, N>(range).prop_map(SVector::from)
}

/// Unicycle state [p_x, p_y, θ].
fn unicycle_state() -> impl Strategy<Value = SVector<f64, 3>> {
    (-2.0..2.0, -2.0..2.0, -3.2..3.2).prop_map(|(a, b, c)| SVector::from([a, b, c]))
}

/// Pendulum state [θ, ω].
fn pendulum_state() -> impl Strategy<Value = SVector<f64, 2>> {
    (-3.2..3.2, -5.0..5.0).prop_map(|(a, b)| SVector::from([a, b]))
}

/// Cart-pole state [p, θ, ṗ, θ̇].
fn cartpole_state() -> impl Strategy<Value = SVector<f64, 4>> {
    (-2.0..2.0, -3.2..3.2, -3.0..3.0, -5.0..5.0)
        .prop_map(|(a, b, c, d)| SVector::from([a, b, c, d]))
}

/// AD `linearize` against `check::finite_difference_linearization`.
fn assert_first_order<D, const NX: usize, const NU: usize>(
    model: &D,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) -> Result<(), TestCaseError>
where
    D: Dynamics<NX, NU>,
{
    let mut ad = Linearization::default();
    model.linearize(x, u, &mut ad);
    let fd = check::finite_difference_linearization(model, x, u, FIRST_ORDER_H);
    let (ef, efx, efu) = (
        check::max_relative_error(ad.f.as_slice(), fd.f.as_slice()),
        check::max_relative_error(ad.f_x.as_slice(), fd.f_x.as_slice()),
        check::max_relative_error(ad.f_u.as_slice(), fd.f_u.as_slice()),
    );
    prop_assert!(ef < 1e-14, "f: {ef:e}\nad {:?}\nfd {:?}", ad.f, fd.f);
    prop_assert!(
        efx < FIRST_ORDER_TOL,
        "f_x: {efx:e}\nad {}\nfd {}",
        ad.f_x,
        fd.f_x
    );
    prop_assert!(
        efu < FIRST_ORDER_TOL,
        "f_u: {efu:e}\nad {}\nfd {}",
        ad.f_u,
        fd.f_u
    );
    Ok(())
}

/// AD `contract_second_order` against `check::finite_difference_second_order`.
fn assert_second_order<D, const NX: usize, const NU: usize>(
    model: &D,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    lambda: &SVector<f64, NX>,
) -> Result<(), TestCaseError>
where
    D: Dynamics<NX, NU>,
{
    let mut ad = SecondOrder::default();
    model.contract_second_order(x, u, lambda, &mut ad);
    let fd = check::finite_difference_second_order(model, x, u, lambda, SECOND_ORDER_H);
    let (exx, eux, euu) = (
        check::max_relative_error(ad.xx.as_slice(), fd.xx.as_slice()),
        check::max_relative_error(ad.ux.as_slice(), fd.ux.as_slice()),
        check::max_relative_error(ad.uu.as_slice(), fd.uu.as_slice()),
    );
    prop_assert!(
        exx < SECOND_ORDER_TOL,
        "xx: {exx:e}\nad {}\nfd {}",
        ad.xx,
        fd.xx
    );
    prop_assert!(
        eux < SECOND_ORDER_TOL,
        "ux: {eux:e}\nad {}\nfd {}",
        ad.ux,
        fd.ux
    );
    prop_assert!(
        euu < SECOND_ORDER_TOL,
        "uu: {euu:e}\nad {}\nfd {}",
        ad.uu,
        fd.uu
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    // Truth: central finite differences of LinearDynamics::step (AD default, AdOnly wrapper).
    #[test]
    fn linear_first_order_matches_fd(x in vector::<4>(-3.0..3.0), u in vector::<2>(-3.0..3.0)) {
        assert_first_order(&AdOnly(linear_model()), &x, &u)?;
    }

    // Truth: nested central finite differences of LinearDynamics::step (zero curvature).
    #[test]
    fn linear_second_order_matches_fd(
        x in vector::<4>(-3.0..3.0),
        u in vector::<2>(-3.0..3.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        assert_second_order(&AdOnly(linear_model()), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the analytic override LinearDynamics::linearize.
    #[test]
    fn linear_analytic_override_matches_fd(
        x in vector::<4>(-3.0..3.0),
        u in vector::<2>(-3.0..3.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        assert_first_order(&linear_model(), &x, &u)?;
        assert_second_order(&linear_model(), &x, &u, &lambda)?;
    }

    // Truth: the AD default (trait `linearize`/`contract_second_order` on a step-only wrapper).
    #[test]
    fn linear_analytic_override_matches_ad_default(
        x in vector::<4>(-3.0..3.0),
        u in vector::<2>(-3.0..3.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        let model = linear_model();
        let (mut analytic, mut ad) = (Linearization::default(), Linearization::default());
        model.linearize(&x, &u, &mut analytic);
        Dynamics::linearize(&AdOnly(model), &x, &u, &mut ad);
        prop_assert!(check::max_relative_error(analytic.f.as_slice(), ad.f.as_slice()) < 1e-14);
        prop_assert!(check::max_relative_error(analytic.f_x.as_slice(), ad.f_x.as_slice()) < 1e-14);
        prop_assert!(check::max_relative_error(analytic.f_u.as_slice(), ad.f_u.as_slice()) < 1e-14);

        // Poison the outputs first: both implementations must write every block.
        let poisoned = SecondOrder {
            xx: SMatrix::repeat(f64::NAN),
            ux: SMatrix::repeat(f64::NAN),
            uu: SMatrix::repeat(f64::NAN),
        };
        let (mut analytic2, mut ad2) = (poisoned, poisoned);
        model.contract_second_order(&x, &u, &lambda, &mut analytic2);
        Dynamics::contract_second_order(&AdOnly(model), &x, &u, &lambda, &mut ad2);
        prop_assert_eq!(analytic2, ad2);
        prop_assert_eq!(ad2, SecondOrder::default());
    }

    // Truth: central finite differences of Unicycle::step.
    #[test]
    fn unicycle_first_order_matches_fd(x in unicycle_state(), u in vector::<2>(-2.0..2.0)) {
        assert_first_order(&Unicycle::default(), &x, &u)?;
    }

    // Truth: nested central finite differences of Unicycle::step.
    #[test]
    fn unicycle_second_order_matches_fd(
        x in unicycle_state(),
        u in vector::<2>(-2.0..2.0),
        lambda in vector::<3>(-2.0..2.0),
    ) {
        assert_second_order(&Unicycle::default(), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the RK4-discretised pendulum.
    #[test]
    fn pendulum_rk4_first_order_matches_fd(x in pendulum_state(), u in vector::<1>(-5.0..5.0)) {
        assert_first_order(&pendulum_rk4(), &x, &u)?;
    }

    // Truth: nested central finite differences of the RK4-discretised pendulum.
    #[test]
    fn pendulum_rk4_second_order_matches_fd(
        x in pendulum_state(),
        u in vector::<1>(-5.0..5.0),
        lambda in vector::<2>(-2.0..2.0),
    ) {
        assert_second_order(&pendulum_rk4(), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the explicit-Euler pendulum.
    #[test]
    fn pendulum_euler_first_order_matches_fd(x in pendulum_state(), u in vector::<1>(-5.0..5.0)) {
        assert_first_order(&pendulum_euler(), &x, &u)?;
    }

    // Truth: nested central finite differences of the explicit-Euler pendulum.
    #[test]
    fn pendulum_euler_second_order_matches_fd(
        x in pendulum_state(),
        u in vector::<1>(-5.0..5.0),
        lambda in vector::<2>(-2.0..2.0),
    ) {
        assert_second_order(&pendulum_euler(), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the semi-implicit-Euler pendulum.
    #[test]
    fn pendulum_semi_implicit_first_order_matches_fd(
        x in pendulum_state(),
        u in vector::<1>(-5.0..5.0),
    ) {
        assert_first_order(&pendulum_semi_implicit(), &x, &u)?;
    }

    // Truth: nested central finite differences of the semi-implicit-Euler pendulum.
    #[test]
    fn pendulum_semi_implicit_second_order_matches_fd(
        x in pendulum_state(),
        u in vector::<1>(-5.0..5.0),
        lambda in vector::<2>(-2.0..2.0),
    ) {
        assert_second_order(&pendulum_semi_implicit(), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the RK4-discretised cart-pole.
    #[test]
    fn cartpole_rk4_first_order_matches_fd(x in cartpole_state(), u in vector::<1>(-10.0..10.0)) {
        assert_first_order(&cartpole_rk4(), &x, &u)?;
    }

    // Truth: nested central finite differences of the RK4-discretised cart-pole.
    #[test]
    fn cartpole_rk4_second_order_matches_fd(
        x in cartpole_state(),
        u in vector::<1>(-10.0..10.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        assert_second_order(&cartpole_rk4(), &x, &u, &lambda)?;
    }

    // Truth: central finite differences of the cart-pole with 3 RK4 substeps per period.
    #[test]
    fn cartpole_substeps_first_order_matches_fd(
        x in cartpole_state(),
        u in vector::<1>(-10.0..10.0),
    ) {
        assert_first_order(&cartpole_rk4_substeps(), &x, &u)?;
    }

    // Truth: nested central finite differences of the cart-pole with 3 RK4 substeps per period.
    #[test]
    fn cartpole_substeps_second_order_matches_fd(
        x in cartpole_state(),
        u in vector::<1>(-10.0..10.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        assert_second_order(&cartpole_rk4_substeps(), &x, &u, &lambda)?;
    }
}

/// A discrete map with O(1) curvature in every block (xx, ux and uu), so that the 1e-5 tolerance
/// of the nested finite differences is small against each second derivative: the discretised
/// models at dt = 0.01 have second derivatives as small as ~1e-6 (cart-pole f_uu).
struct Curved;

impl Dynamics<3, 2> for Curved {
    fn step<S: Scalar>(&self, x: &SVector<S, 3>, u: &SVector<S, 2>) -> SVector<S, 3> {
        SVector::from([
            (x[0] * u[0]).sin() + x[1] * x[1] * u[1],
            (x[1] * 0.3).exp() * u[1].cos() + x[0] * u[0] * u[0],
            x[2] * x[0] / (u[1] * u[1] + 1.0) + (x[2] * 0.5 + u[0]).sin(),
        ])
    }
}

/// The cart-pole's continuous vector field as a one-step map x⁺ = f_c(x, u): its curvature in
/// x and in (u, x) is O(1), not O(dt).
struct VectorField;

impl Dynamics<4, 1> for VectorField {
    fn step<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        sinew_dynamics::ContinuousDynamics::derivative(&CartPole::default(), x, u)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    // Truth: nested central finite differences of a map with O(1) Hessian blocks.
    #[test]
    fn curved_map_derivatives_match_fd(
        x in vector::<3>(-1.5..1.5),
        u in vector::<2>(-1.5..1.5),
        lambda in vector::<3>(-2.0..2.0),
    ) {
        assert_first_order(&Curved, &x, &u)?;
        assert_second_order(&Curved, &x, &u, &lambda)?;
    }

    // Truth: nested central finite differences of the cart-pole vector field.
    #[test]
    fn cartpole_vector_field_derivatives_match_fd(
        // Narrower θ̇ and F than elsewhere: ‖f_c‖ reaches ~30 m/s² here (vs ≲ 10 for a step
        // map), and the nested-difference round-off grows with it.
        x in (-2.0..2.0, -3.2..3.2, -3.0..3.0, -3.0..3.0f64)
            .prop_map(|(a, b, c, d)| SVector::from([a, b, c, d])),
        u in vector::<1>(-5.0..5.0),
        lambda in vector::<4>(-2.0..2.0),
    ) {
        assert_first_order(&VectorField, &x, &u)?;
        assert_second_order(&VectorField, &x, &u, &lambda)?;
    }
}

// Truth: the chain rule — f_x of 3 substeps is J₃J₂J₁, the product of single dt/3-step Jacobians.
#[test]
fn substep_jacobian_is_the_product_of_single_step_jacobians() {
    let whole = cartpole_rk4_substeps();
    let third = Discretized::new(CartPole::default(), Rk4, DT / 3.0);
    let (x0, u) = (SVector::from([0.3, 2.1, -0.4, 1.7]), SVector::from([3.0]));
    let mut lin = Linearization::default();
    let (mut product_x, mut product_u) = (SMatrix::<f64, 4, 4>::identity(), SMatrix::zeros());
    let mut x = x0;
    for _ in 0..3 {
        third.linearize(&x, &u, &mut lin);
        // x_{i+1} = g(x_i, u): d x_{i+1}/du = g_x · d x_i/du + g_u.
        product_u = lin.f_x * product_u + lin.f_u;
        product_x = lin.f_x * product_x;
        x = lin.f;
    }
    whole.linearize(&x0, &u, &mut lin);
    assert!(check::max_relative_error(lin.f.as_slice(), x.as_slice()) < 1e-14);
    assert!(check::max_relative_error(lin.f_x.as_slice(), product_x.as_slice()) < 1e-12);
    assert!(check::max_relative_error(lin.f_u.as_slice(), product_u.as_slice()) < 1e-12);
}

// Truth: a NaN is close to nothing, and slices of different lengths are not comparable.
#[test]
fn max_relative_error_rejects_nan_and_length_mismatch() {
    assert!(check::max_relative_error(&[1.0, 2.0], &[1.0, 2.0]) == 0.0);
    assert!((check::max_relative_error(&[1.0, 2.5], &[1.0, 2.0]) - 0.25).abs() < 1e-15);
    assert!(check::max_relative_error(&[1.0, f64::NAN], &[1.0, 2.0]) > 1e300);
    assert!(check::max_relative_error(&[1.0, 2.0], &[f64::NAN, 2.0]) > 1e300);
    assert!(check::max_relative_error(&[1.0], &[1.0, 2.0]) > 1e300);
}
