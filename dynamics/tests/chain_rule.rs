//! Discretized::linearize by the chain rule through the integrator's stages (for models with an
//! analytic continuous Jacobian) equals AD through the whole step and central finite
//! differences, for every integrator and several sub-step counts; `check` catches a wrong
//! analytic Jacobian.

use proptest::prelude::*;
use sinew_dynamics::{
    check, math::tanh, ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, Integrator,
    Linearization, Rk4, SMatrix, SVector, Scalar, SemiImplicitEuler,
};

/// A pendulum with viscous and smoothed dry friction, torque input: θ̈ = (u − b θ̇ − c tanh(s θ̇)
/// − m g l sin θ)/(m l²). `wrong` flips the sign of one Jacobian entry.
#[derive(Clone, Copy)]
struct FrictionPendulum {
    wrong: bool,
}

const M: f64 = 0.8;
const L: f64 = 0.4;
const G: f64 = 9.81;
const B: f64 = 0.05;
const C: f64 = 0.3;
const SHARPNESS: f64 = 20.0;

impl ContinuousDynamics<2, 1> for FrictionPendulum {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        let acc = (u[0] - x[1] * B - tanh(x[1] * SHARPNESS) * C - x[0].sin() * (M * G * L))
            * (1.0 / (M * L * L));
        SVector::from([x[1], acc])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }

    fn jacobian(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        out: &mut Linearization<2, 1>,
    ) -> bool {
        let inertia = M * L * L;
        let t = (x[1] * SHARPNESS).tanh();
        out.f = self.derivative(x, u);
        let d_angle = -M * G * L * x[0].cos() / inertia;
        let d_velocity = -(B + C * SHARPNESS * (1.0 - t * t)) / inertia;
        out.f_x = SMatrix::<f64, 2, 2>::new(
            0.0,
            1.0,
            if self.wrong { -d_angle } else { d_angle },
            d_velocity,
        );
        out.f_u = SMatrix::<f64, 2, 1>::new(0.0, 1.0 / inertia);
        true
    }
}

/// The same model without an analytic Jacobian: Discretized falls back to AD.
#[derive(Clone, Copy)]
struct AdOnly(FrictionPendulum);

impl ContinuousDynamics<2, 1> for AdOnly {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        self.0.derivative(x, u)
    }
    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }
}

fn compare<I: Integrator + Copy>(integrator: I, substeps: usize, x: SVector<f64, 2>, u: f64) {
    let u = SVector::from([u]);
    let analytic = Discretized::new(FrictionPendulum { wrong: false }, integrator, 0.01)
        .with_substeps(substeps);
    let ad = Discretized::new(AdOnly(FrictionPendulum { wrong: false }), integrator, 0.01)
        .with_substeps(substeps);
    let (mut chained, mut through) = (Linearization::default(), Linearization::default());
    analytic.linearize(&x, &u, &mut chained);
    ad.linearize(&x, &u, &mut through);
    let fd = check::finite_difference_linearization(&analytic, &x, &u, 1e-6);
    let step = analytic.step(&x, &u);
    for (what, a, b, tol) in [
        ("f vs step", chained.f.as_slice(), step.as_slice(), 1e-13),
        (
            "f_x vs AD",
            chained.f_x.as_slice(),
            through.f_x.as_slice(),
            1e-12,
        ),
        (
            "f_u vs AD",
            chained.f_u.as_slice(),
            through.f_u.as_slice(),
            1e-12,
        ),
        ("f_x vs FD", chained.f_x.as_slice(), fd.f_x.as_slice(), 1e-6),
        ("f_u vs FD", chained.f_u.as_slice(), fd.f_u.as_slice(), 1e-6),
    ] {
        let error = check::max_relative_error(a, b);
        assert!(
            error < tol,
            "{what}: {error:e} ({substeps} sub-steps, x {x:?})"
        );
    }
}

proptest! {
    #[test]
    fn chained_linearization_equals_ad_and_finite_differences(
        angle in -3.0f64..3.0,
        velocity in -5.0f64..5.0,
        torque in -2.0f64..2.0,
        substeps in 1usize..5,
    ) {
        let x = SVector::from([angle, velocity]);
        compare(ExplicitEuler, substeps, x, torque);
        compare(SemiImplicitEuler, substeps, x, torque);
        compare(Rk4, substeps, x, torque);
    }
}

#[test]
fn at_rest_where_the_friction_is_steepest() {
    for integrator_substeps in 1..4 {
        let x = SVector::from([0.2, 0.0]);
        compare(ExplicitEuler, integrator_substeps, x, 0.1);
        compare(SemiImplicitEuler, integrator_substeps, x, 0.1);
        compare(Rk4, integrator_substeps, x, 0.1);
    }
}

#[test]
fn check_flags_a_wrong_analytic_jacobian_and_reports_none_without_one() {
    let (x, u) = (SVector::from([0.4, 0.3]), SVector::from([0.0]));
    let right = check::continuous_jacobian_error(&FrictionPendulum { wrong: false }, &x, &u);
    assert!(right.unwrap() < 1e-14, "{right:?}");
    let wrong = check::continuous_jacobian_error(&FrictionPendulum { wrong: true }, &x, &u);
    assert!(wrong.unwrap() > 1.0, "{wrong:?}");
    let none = check::continuous_jacobian_error(&AdOnly(FrictionPendulum { wrong: false }), &x, &u);
    assert_eq!(none, None);
}
