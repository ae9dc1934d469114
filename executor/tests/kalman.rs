//! The generic Kalman filter against independent truths: the two-mass filter as it was
//! written before it became an instance of the generic one (its code kept here, verbatim in
//! its arithmetic), the general S⁻¹ against nalgebra's inverse, and an extended filter on a
//! nonlinear model converging to the simulated true state; the decoupled update against the
//! scalar filter of a directly measured state.

use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector2, Vector4};
use sinew_dynamics::{models::Pendulum, Discretized, Dynamics, Rk4};
use sinew_executor::{
    Estimator, EstimatorError, KalmanFilter, LinearSensor, LinearTransition, Linearized,
    MeasurementModel,
};

const DT: f64 = 2e-4;

/// The two-mass filter's predict and correct as they were before the generic filter (a 2 × 2
/// measurement update with H written into the code).
struct OldTwoMass {
    a: Matrix4<f64>,
    b: Vector4<f64>,
    q: Matrix4<f64>,
    r: Matrix2<f64>,
    x: Vector4<f64>,
    p: Matrix4<f64>,
    last_current: f64,
}

impl OldTwoMass {
    fn update(&mut self, encoders: [f64; 2], current: f64) -> Vector4<f64> {
        let current = if current.is_finite() {
            self.last_current = current;
            current
        } else {
            self.last_current
        };
        self.x = self.a * self.x + self.b * current;
        self.p = self.a * self.p * self.a.transpose() + self.q;
        if encoders[0].is_finite() && encoders[1].is_finite() {
            let p_ht = SMatrix::<f64, 4, 2>::from_columns(&[self.p.column(0), self.p.column(2)]);
            let s = Matrix2::new(p_ht[(0, 0)], p_ht[(0, 1)], p_ht[(2, 0)], p_ht[(2, 1)]) + self.r;
            let det = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
            assert!(det > 0.0);
            let s_inv = Matrix2::new(s[(1, 1)], -s[(0, 1)], -s[(1, 0)], s[(0, 0)]) / det;
            let gain = p_ht * s_inv;
            let innovation = Vector2::new(encoders[0] - self.x[0], encoders[1] - self.x[2]);
            self.x += gain * innovation;
            let mut i_kh = Matrix4::<f64>::identity();
            for row in 0..4 {
                i_kh[(row, 0)] -= gain[(row, 0)];
                i_kh[(row, 2)] -= gain[(row, 1)];
            }
            let p: Matrix4<f64> =
                i_kh * self.p * i_kh.transpose() + gain * self.r * gain.transpose();
            self.p = (p + p.transpose()) * 0.5;
        }
        self.x
    }
}

/// xorshift64* with Box–Muller normals.
struct Rng(u64);

impl Rng {
    fn normal(&mut self) -> f64 {
        let mut uniform = || {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u1, u2) = (uniform(), uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The Romeo screw-nut-cable bench without dry friction, x' = A x + B i.
fn romeo() -> (Matrix4<f64>, Vector4<f64>) {
    let (k, r, j_m, j_l) = (588.0, 96.1, 1.83e-5, 8.5e-5);
    let (d_m, d_l, mu_kt) = (5.65e-5, 0.278, 0.52 * 0.0578);
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -k / (r * r * j_m), -d_m / j_m, k / (r * j_m), 0.0,
        0.0, 0.0, 0.0, 1.0,
        k / (r * j_l), 0.0, -k / j_l, -d_l / j_l,
    );
    (a, Vector4::new(0.0, mu_kt / j_m, 0.0, 0.0))
}

#[test]
fn the_generic_two_mass_filter_gives_the_old_estimates() {
    let (a_c, b_c) = romeo();
    let q_c = Matrix4::from_diagonal(&Vector4::new(0.0, 1.0, 0.0, 4.0));
    let r = Matrix2::from_diagonal(&Vector2::new(2.5e-7, 4e-10));
    let mut new = Estimator::from_continuous(a_c, b_c, DT, q_c, r).unwrap();
    let mut old = OldTwoMass {
        a: *new.transition(),
        b: *new.input(),
        q: *new.process_noise(),
        r,
        x: Vector4::zeros(),
        p: Matrix4::identity(),
        last_current: 0.0,
    };
    // The true plant, excited by a current with a square wave and two sines, measured by
    // noisy encoders; a few NaN samples and currents on the way.
    let (mut x, mut rng) = (Vector4::new(0.3, 0.0, 0.003, 0.0), Rng(7));
    let mut worst = 0.0_f64;
    for k in 0..10_000 {
        let t = k as f64 * DT;
        let mut i = 0.3 * (std::f64::consts::TAU * 3.0 * t).sin()
            + if (2.0 * t).fract() < 0.5 { 0.2 } else { -0.2 };
        x = old.a * x + old.b * i + Vector4::new(0.0, 1e-2, 0.0, 2e-2) * rng.normal();
        let mut z = [x[0] + 5e-4 * rng.normal(), x[2] + 2e-5 * rng.normal()];
        if k % 997 == 0 {
            z[k % 2] = f64::NAN;
        }
        if k % 1301 == 0 {
            i = f64::NAN;
        }
        let reference = old.update(z, i);
        let estimate = *new.update(z, i);
        for j in 0..4 {
            worst = worst.max((estimate[j] - reference[j]).abs() / reference[j].abs().max(1.0));
        }
    }
    println!("generic vs old two-mass filter: worst difference {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
    assert_eq!(new.covariance(), &old.p);
    assert_eq!(new.rejected_measurements(), 11);
    assert_eq!(new.rejected_currents(), 8);
}

#[test]
fn the_measurement_update_of_three_channels_matches_a_general_inverse() {
    // One update by hand with nalgebra's LU inverse against the filter's own elimination.
    let dt = 1e-3;
    let a = SMatrix::<f64, 3, 3>::new(1.0, dt, 0.0, -0.2 * dt, 1.0, dt, 0.0, -dt, 0.99);
    let b = SMatrix::<f64, 3, 1>::new(0.0, 0.0, dt);
    let h = SMatrix::<f64, 3, 3>::new(1.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.5, 2.0);
    let sensor = LinearSensor::new(
        h,
        SVector::from([1e-2, 3e-2, 2e-2]),
        SVector::from([1e-3, 0.0, 0.0]),
    )
    .unwrap();
    let q = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([1e-6, 4e-6, 1e-5]));
    let mut filter = KalmanFilter::new(LinearTransition { a, b }, sensor, q).unwrap();
    let x0 = SVector::from([0.1, -0.2, 0.3]);
    let p0 = SMatrix::<f64, 3, 3>::new(0.5, 0.1, 0.0, 0.1, 0.4, 0.05, 0.0, 0.05, 0.3);
    filter.reset(x0, p0).unwrap();
    let (y, u) = (SVector::from([0.2, 0.1, 0.4]), SVector::from([1.5]));
    let estimate = *filter.update(&y, &u);

    let x_prior = a * x0 + b * u;
    let p_prior = a * p0 * a.transpose() + q;
    let r = *sensor.covariance();
    let s = h * p_prior * h.transpose() + r;
    let gain = p_prior * h.transpose() * s.try_inverse().unwrap();
    let expected = x_prior + gain * (y - h * x_prior);
    let p_post = (SMatrix::<f64, 3, 3>::identity() - gain * h) * p_prior;
    assert!(
        (estimate - expected).norm() < 1e-14,
        "{:e}",
        (estimate - expected).norm()
    );
    // Joseph form equals (I − K H) P⁻ at the optimal gain.
    assert!((filter.covariance() - p_post).norm() < 1e-14);
    // R = diag(σ² + s²/12).
    assert_eq!(r[(0, 0)], 1e-4 + 1e-6 / 12.0);
}

#[test]
fn an_extended_filter_on_a_nonlinear_model_converges_to_the_true_state() {
    // A pendulum swinging at up to 1.2 rad, its angle measured with 1 mrad noise at 1 kHz;
    // the filter starts 0.3 rad and 2 rad/s off.
    let dt = 1e-3;
    let truth = Discretized::new(Pendulum::default(), Rk4, dt);
    let model = Linearized(Discretized::new(Pendulum::default(), Rk4, dt));
    let sensor = LinearSensor::new(
        SMatrix::<f64, 1, 2>::new(1.0, 0.0),
        SVector::from([1e-3]),
        SVector::zeros(),
    )
    .unwrap();
    let q = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.0, 1e-7]));
    let mut ekf = KalmanFilter::new(model, sensor, q).unwrap();
    let mut x = SVector::from([1.2, 0.0]);
    ekf.reset(x + SVector::from([-0.3, 2.0]), SMatrix::identity())
        .unwrap();
    let mut rng = Rng(3);
    let (mut worst_angle, mut worst_velocity) = (0.0_f64, 0.0_f64);
    for k in 0..5000 {
        let u = SVector::from([0.0]);
        x = truth.step(&x, &u);
        let estimate = *ekf.update(&SVector::from([x[0] + 1e-3 * rng.normal()]), &u);
        if k >= 4000 {
            worst_angle = worst_angle.max((estimate[0] - x[0]).abs());
            worst_velocity = worst_velocity.max((estimate[1] - x[1]).abs());
        }
    }
    println!("EKF on the pendulum, last second: |angle error| ≤ {worst_angle:.1e} rad, |velocity error| ≤ {worst_velocity:.1e} rad/s");
    // Well below the 1 mrad sensor noise, and a velocity the finite difference (√2·1e-3/dt
    // = 1.4 rad/s of noise) could not give.
    assert!(worst_angle < 5e-4, "{worst_angle:e}");
    assert!(worst_velocity < 2e-2, "{worst_velocity:e}");
}

#[test]
fn a_decoupled_update_corrects_a_directly_measured_state_from_its_own_sensor_only() {
    // x⁺ = [x₀ + 0.5 x₁, x₁], both states measured: x₁ drives x₀, so after one prediction
    // they are correlated and the coupled update moves x₁ with x₀'s innovation too.
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.5, 0.0, 1.0);
    let model = LinearTransition {
        a,
        b: SMatrix::<f64, 2, 1>::zeros(),
    };
    let (r0, r1) = (0.04_f64, 0.25_f64);
    let sensor = LinearSensor::new(
        SMatrix::identity(),
        SVector::from([r0.sqrt(), r1.sqrt()]),
        SVector::zeros(),
    )
    .unwrap();
    let coupled = KalmanFilter::new(model, sensor, SMatrix::zeros()).unwrap();
    let mut decoupled = coupled.with_correction_blocks([0, 1], [0, 1]).unwrap();
    let mut coupled = coupled;
    // From x = 0, P = I: x₁⁻ = 0 with variance 1, and x₀'s innovation is far off.
    let (y, u) = (SVector::from([3.0, 0.2]), SVector::from([0.0]));
    let x_coupled = *coupled.update(&y, &u);
    let x_decoupled = *decoupled.update(&y, &u);
    // The scalar filter of x₁ alone: gain 1/(1 + r₁), posterior variance r₁/(1 + r₁).
    let gain = 1.0 / (1.0 + r1);
    assert!((x_decoupled[1] - gain * 0.2).abs() < 1e-14, "{x_decoupled}");
    assert!(
        (decoupled.covariance()[(1, 1)] - r1 / (1.0 + r1)).abs() < 1e-14,
        "{}",
        decoupled.covariance()
    );
    assert!((x_coupled[1] - gain * 0.2).abs() > 0.1, "{x_coupled}");
    // The decoupled gain is not the optimal one, so its posterior variance of x₀ is larger.
    assert!(decoupled.covariance()[(0, 0)] > coupled.covariance()[(0, 0)]);
    assert_eq!(
        decoupled.correction_mask(),
        &SMatrix::<f64, 2, 2>::identity()
    );
    // A channel in a block with no state is refused, by name.
    assert_eq!(
        coupled.with_correction_blocks([0, 0], [0, 3]).unwrap_err(),
        EstimatorError::ChannelCorrectsNothing {
            channel: 1,
            block: 3
        }
    );
}
