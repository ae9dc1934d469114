//! Exact discretisation of linear (affine) continuous-time models with the input held over
//! each step (zero-order hold), by one matrix exponential of the augmented system.

use nalgebra::{DMatrix, SMatrix, SVector};

use crate::{ContinuousDynamics, Linearization};

use super::LinearDynamics;

/// Why a zero-order-hold discretisation was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiscretizationError {
    /// The step is not a finite positive number of seconds.
    #[error("time step dt = {dt} s: must be finite and > 0")]
    TimeStep {
        /// The step given (s).
        dt: f64,
    },
    /// An entry of a continuous-time matrix (or of the model's expansion) is NaN or infinite.
    #[error("{matrix}[({row}, {column})] = {value} is not finite")]
    NonFinite {
        /// `"A"`, `"B"` or `"c"` (ẋ = A x + B u + c).
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry (0 for c).
        column: usize,
        /// The entry.
        value: f64,
    },
}

/// The first non-finite entry of `m`, as the error naming it.
fn check_finite<const R: usize, const C: usize>(
    matrix: &'static str,
    m: &SMatrix<f64, R, C>,
) -> Result<(), DiscretizationError> {
    for column in 0..C {
        for row in 0..R {
            let value = m[(row, column)];
            if !value.is_finite() {
                return Err(DiscretizationError::NonFinite {
                    matrix,
                    row,
                    column,
                    value,
                });
            }
        }
    }
    Ok(())
}

impl<const NX: usize, const NU: usize> LinearDynamics<NX, NU> {
    /// The exact discretisation of ẋ = A x + B u + c (state units per second) over a step of
    /// `dt` seconds with u held constant: x⁺ = A_d x + B_d u + c_d with A_d = e^{A·dt},
    /// B_d = ∫₀^dt e^{Aτ} dτ · B and c_d = ∫₀^dt e^{Aτ} dτ · c, read off one exponential of the
    /// augmented matrix [[A, B, c], [0, 0, 0]]·dt (Van Loan), computed once here (Padé
    /// approximation with scaling and squaring). No integrator error: for a linear model
    /// this is the solution of the differential equation itself.
    ///
    /// ```
    /// use sinew_dynamics::{models::LinearDynamics, SMatrix, SVector};
    ///
    /// // A double integrator, position and velocity driven by an acceleration, dt = 0.1 s.
    /// let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
    /// let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    /// let d = LinearDynamics::zero_order_hold(&a, &b, &SVector::zeros(), 0.1).unwrap();
    /// assert!((d.a[(0, 1)] - 0.1).abs() < 1e-15); // x⁺ = x + dt·v + dt²/2·u
    /// assert!((d.b[(0, 0)] - 0.005).abs() < 1e-15);
    /// assert!(LinearDynamics::zero_order_hold(&a, &b, &SVector::zeros(), 0.0).is_err());
    /// ```
    pub fn zero_order_hold(
        a: &SMatrix<f64, NX, NX>,
        b: &SMatrix<f64, NX, NU>,
        c: &SVector<f64, NX>,
        dt: f64,
    ) -> Result<Self, DiscretizationError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DiscretizationError::TimeStep { dt });
        }
        check_finite("A", a)?;
        check_finite("B", b)?;
        check_finite("c", c)?;
        // Columns: the state, the inputs, and the drift as an input held at 1.
        let n = NX + NU + 1;
        let mut augmented = DMatrix::<f64>::zeros(n, n);
        for i in 0..NX {
            for j in 0..NX {
                augmented[(i, j)] = a[(i, j)] * dt;
            }
            for j in 0..NU {
                augmented[(i, NX + j)] = b[(i, j)] * dt;
            }
            augmented[(i, NX + NU)] = c[i] * dt;
        }
        let exponential = augmented.exp();
        let discrete = Self::new(
            SMatrix::from_fn(|i, j| exponential[(i, j)]),
            SMatrix::from_fn(|i, j| exponential[(i, NX + j)]),
            SVector::from_fn(|i, _| exponential[(i, NX + NU)]),
        );
        check_finite("A", &discrete.a)?;
        check_finite("B", &discrete.b)?;
        check_finite("c", &discrete.c)?;
        Ok(discrete)
    }

    /// [`zero_order_hold`](LinearDynamics::zero_order_hold) of a continuous model's first-order
    /// expansion about the operating point (x_op, u_op): A = ∂ẋ/∂x, B = ∂ẋ/∂u (the model's
    /// analytic [`jacobian`](ContinuousDynamics::jacobian), else forward-mode AD of its
    /// `derivative`) and c = ẋ(x_op, u_op) − A x_op − B u_op. Exact for a model that is affine
    /// in (x, u) (the screw-cable SEA without dry friction or effects); for any other, the
    /// linear model of the plant about that point.
    ///
    /// ```
    /// use sinew_dynamics::{models::{LinearDynamics, Pendulum}, Dynamics, SVector};
    ///
    /// // The pendulum about its hanging rest: a lightly damped oscillator, dt = 10 ms.
    /// let pendulum = Pendulum::default();
    /// let d = LinearDynamics::zero_order_hold_of(&pendulum, &SVector::zeros(), &SVector::zeros(), 0.01)
    ///     .unwrap();
    /// let x1 = d.step(&SVector::from([1e-3, 0.0]), &SVector::zeros());
    /// assert!(x1[0] < 1e-3 && x1[1] < 0.0); // falls back towards rest
    /// ```
    pub fn zero_order_hold_of<M>(
        model: &M,
        x_op: &SVector<f64, NX>,
        u_op: &SVector<f64, NU>,
        dt: f64,
    ) -> Result<Self, DiscretizationError>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        let mut expansion = Linearization::default();
        if !model.jacobian(x_op, u_op, &mut expansion) {
            crate::continuous::rate_expansion_by_ad(model, x_op, u_op, &mut expansion);
        }
        let Linearization { f, f_x, f_u } = expansion;
        let drift = f - f_x * x_op - f_u * u_op;
        Self::zero_order_hold(&f_x, &f_u, &drift, dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{models::Pendulum, Discretized, Dynamics, Rk4, Scalar};

    /// A two-mass spring (motor and load joined by a spring, both damped, the motor driven),
    /// affine with a constant load torque: ẋ = A x + B u + c.
    struct TwoMass;
    impl ContinuousDynamics<4, 1> for TwoMass {
        fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
            let spring = (x[0] * (1.0 / 96.1) - x[2]) * 588.0;
            SVector::from([
                x[1],
                (u[0] * 0.0578 - x[1] * 5.65e-5 - spring * (1.0 / 96.1)) * (1.0 / 1.83e-5),
                x[3],
                (spring - x[3] * 0.278 - S::from(0.05)) * (1.0 / 8.5e-5),
            ])
        }
    }

    /// Against the analytic solution of the double integrator with a constant drift.
    #[test]
    fn double_integrator_is_exact() {
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
        let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
        let g = SVector::from([0.0, -9.81]);
        for dt in [1e-4, 0.05, 2.0] {
            let d = LinearDynamics::zero_order_hold(&a, &b, &g, dt).unwrap();
            let want_a = SMatrix::<f64, 2, 2>::new(1.0, dt, 0.0, 1.0);
            let want_b = SMatrix::<f64, 2, 1>::new(0.5 * dt * dt, dt);
            let want_c = SVector::from([-9.81 * 0.5 * dt * dt, -9.81 * dt]);
            assert!((d.a - want_a).amax() <= 1e-14, "{}", d.a);
            assert!((d.b - want_b).amax() <= 1e-14 * dt.max(1.0), "{}", d.b);
            assert!((d.c - want_c).amax() <= 1e-13 * dt.max(1.0), "{}", d.c);
        }
    }

    /// The two-mass spring's exact step against RK4 in 20 000 sub-steps (whose own error,
    /// O(h⁴) at ωh ≈ 1.3e-4, is far below 1e-12), from several states and inputs.
    #[test]
    fn two_mass_spring_matches_fine_rk4() {
        let dt = 1e-3;
        let exact =
            LinearDynamics::zero_order_hold_of(&TwoMass, &SVector::zeros(), &SVector::zeros(), dt)
                .unwrap();
        let fine: Discretized<TwoMass, Rk4> =
            Discretized::new(TwoMass, Rk4, dt).with_substeps(20_000);
        for (x, u) in [
            (SVector::from([0.0, 0.0, 0.0, 0.0]), 0.0),
            (SVector::from([12.0, -300.0, 0.1, 2.0]), 1.5),
            (SVector::from([-40.0, 900.0, -0.4, -3.0]), -10.0),
        ] {
            let (x, u): (SVector<f64, 4>, _) = (x, SVector::from([u]));
            let (got, want) = (exact.step(&x, &u), fine.step(&x, &u));
            let scale = want.amax().max(1.0);
            assert!((got - want).amax() <= 1e-11 * scale, "{got} vs {want}");
        }
    }

    /// About a point off rest, the pendulum's expansion: c carries ẋ at the point, and for a
    /// short step A_d ≈ I + A·dt with A its AD Jacobian.
    #[test]
    fn expansion_of_a_nonlinear_model() {
        let pendulum = Pendulum::default();
        let (x_op, u_op) = (SVector::from([0.7, -0.3]), SVector::from([0.2]));
        let dt = 1e-6;
        let d = LinearDynamics::zero_order_hold_of(&pendulum, &x_op, &u_op, dt).unwrap();
        // At the operating point the linear step is the model's to O(dt²).
        let rate = pendulum.derivative(&x_op, &u_op);
        let step = d.step(&x_op, &u_op);
        assert!((step - (x_op + rate * dt)).amax() <= 1e-11, "{step}");
    }

    #[test]
    fn bad_input_is_named() {
        let a = SMatrix::<f64, 2, 2>::identity();
        let b = SMatrix::<f64, 2, 1>::zeros();
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let error = LinearDynamics::zero_order_hold(&a, &b, &SVector::zeros(), dt);
            assert!(matches!(error, Err(DiscretizationError::TimeStep { .. })));
        }
        let mut bad = a;
        bad[(1, 0)] = f64::NAN;
        let error = LinearDynamics::zero_order_hold(&bad, &b, &SVector::zeros(), 1e-3).unwrap_err();
        assert!(matches!(
            error,
            DiscretizationError::NonFinite {
                matrix: "A",
                row: 1,
                column: 0,
                ..
            }
        ));
        assert_eq!(error.to_string(), "A[(1, 0)] = NaN is not finite");
        // An exponential that overflows is refused too.
        let fast = SMatrix::<f64, 2, 2>::identity() * 1e6;
        let error = LinearDynamics::zero_order_hold(&fast, &b, &SVector::zeros(), 1.0);
        assert!(matches!(error, Err(DiscretizationError::NonFinite { .. })));
    }
}
