//! The two-mass Kalman filter against independent truths: closed-form and numerically
//! integrated discretisations, a simulated noisy actuator (against the finite-difference
//! velocity of the encoders), exact convergence without noise, and the steady-state
//! covariance of the discrete Riccati equation solved here by iteration.

use nalgebra::{Matrix2, Matrix4, SMatrix, Vector2, Vector4};
use sinew_executor::{Estimator, EstimatorError, ModelMatrix};

/// 5 kHz, the drive's rate.
const DT: f64 = 2e-4;

/// The Romeo screw-nut-cable bench (docs/reference.md §1), without dry friction, as x' = A x + B i.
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

/// White random accelerations on both inertias, intensity in (rad/s²)²·s: sampled at 5 kHz
/// they are ≈ 0.04 A of current noise on the motor (71 rad/s² RMS) and ≈ 0.012 N·m of torque
/// disturbance on the bench load (141 rad/s² RMS).
fn process_intensity() -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(0.0, 1.0, 0.0, 4.0))
}

/// Encoder noise: 5e-4 rad on the motor (≈ 4096 counts/turn), 2e-5 rad on the joint.
const SIGMA: [f64; 2] = [5e-4, 2e-5];

fn encoder_noise() -> Matrix2<f64> {
    Matrix2::from_diagonal(&Vector2::new(SIGMA[0] * SIGMA[0], SIGMA[1] * SIGMA[1]))
}

fn estimator() -> Estimator {
    let (a, b) = romeo();
    Estimator::from_continuous(a, b, DT, process_intensity(), encoder_noise()).unwrap()
}

/// xorshift64* with Box–Muller normals.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The excitation current (A): two sines and a slow square wave, well inside ±1 A.
fn current(k: usize) -> f64 {
    let t = k as f64 * DT;
    let square = if (t * 2.0).fract() < 0.5 { 0.2 } else { -0.2 };
    0.3 * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
        + 0.1 * (2.0 * std::f64::consts::PI * 40.0 * t).sin()
        + square
}

/// x(dt) of x' = A x + b u (u constant) by RK4 with `steps` sub-steps.
fn rk4(a: &Matrix4<f64>, b: &Vector4<f64>, x: Vector4<f64>, u: f64, steps: usize) -> Vector4<f64> {
    let h = DT / steps as f64;
    let f = |x: &Vector4<f64>| a * x + b * u;
    let mut x = x;
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

fn relative_error<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn double_integrators_discretise_to_the_closed_form() {
    // Two decoupled double integrators: A_d = [[1, dt], [0, 1]], B_d = [dt²/2, dt]·b,
    // Q_d = q [[dt³/3, dt²/2], [dt²/2, dt]] per block.
    let dt = 1e-3;
    let mut a = Matrix4::zeros();
    a[(0, 1)] = 1.0;
    a[(2, 3)] = 1.0;
    let b = Vector4::new(0.0, 50.0, 0.0, 0.0);
    let (q1, q2) = (3.0, 7.0);
    let q_c = Matrix4::from_diagonal(&Vector4::new(0.0, q1, 0.0, q2));
    let e = Estimator::from_continuous(a, b, dt, q_c, encoder_noise()).unwrap();
    #[rustfmt::skip]
    let a_d = Matrix4::new(1.0, dt, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 0.0, 1.0);
    let b_d = Vector4::new(50.0 * dt * dt / 2.0, 50.0 * dt, 0.0, 0.0);
    let block = |q: f64| {
        Matrix2::new(
            q * dt.powi(3) / 3.0,
            q * dt * dt / 2.0,
            q * dt * dt / 2.0,
            q * dt,
        )
    };
    let mut q_d = Matrix4::zeros();
    q_d.fixed_view_mut::<2, 2>(0, 0).copy_from(&block(q1));
    q_d.fixed_view_mut::<2, 2>(2, 2).copy_from(&block(q2));
    assert!(relative_error(e.transition(), &a_d) < 1e-14);
    assert!(relative_error(e.input(), &b_d) < 1e-13);
    assert!(relative_error(e.process_noise(), &q_d) < 1e-12);
    assert_eq!(e.measurement_noise(), &encoder_noise());
}

#[test]
fn the_actuator_discretises_as_its_integrated_ode() {
    let (a, b) = romeo();
    let e = estimator();
    // Columns of A_d: free responses from unit states; B_d: the response to a unit current.
    let steps = 4000;
    let mut a_rk4 = Matrix4::zeros();
    for j in 0..4 {
        a_rk4.set_column(
            j,
            &rk4(&a, &b, Matrix4::identity().column(j).into(), 0.0, steps),
        );
    }
    let b_rk4 = rk4(&a, &b, Vector4::zeros(), 1.0, steps);
    // The stiff load mode (2.6e3 rad/s, damping 3.3e3 /s) makes entries span 9 decades: compare
    // each against its own column scale.
    for j in 0..4 {
        let error = (e.transition().column(j) - a_rk4.column(j)).norm() / a_rk4.column(j).norm();
        assert!(error < 1e-10, "column {j}: {error:e}");
    }
    assert!(relative_error(e.input(), &b_rk4) < 1e-10);
    // Q_d = P(dt) of the Lyapunov ODE P' = A P + P Aᵀ + Q_c, P(0) = 0, by RK4.
    let q_c = process_intensity();
    let f = |p: &Matrix4<f64>| a * p + p * a.transpose() + q_c;
    let h = DT / steps as f64;
    let mut p = Matrix4::zeros();
    for _ in 0..steps {
        let k1 = f(&p);
        let k2 = f(&(p + k1 * (h / 2.0)));
        let k3 = f(&(p + k2 * (h / 2.0)));
        let k4 = f(&(p + k3 * h));
        p += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    for (i, j) in [(1, 1), (3, 3), (0, 0), (2, 2), (0, 1), (2, 3), (1, 3)] {
        let scale = (p[(i, i)] * p[(j, j)]).sqrt();
        let error = (e.process_noise()[(i, j)] - p[(i, j)]).abs() / scale;
        assert!(error < 1e-9, "Q_d({i}, {j}): {error:e}");
    }
    assert_eq!(e.process_noise(), &e.process_noise().transpose());
}

#[test]
fn without_noise_the_filter_converges_to_the_true_state() {
    let mut e = estimator();
    let (a, b) = (*e.transition(), *e.input());
    let mut x = Vector4::new(0.5, 3.0, 0.004, -1.0);
    let mut worst_late = 0.0_f64;
    for k in 0..20_000 {
        let i = current(k);
        x = a * x + b * i;
        let estimate = *e.update([x[0], x[2]], i);
        if k >= 19_000 {
            // Relative to the state's size, per component.
            for j in 0..4 {
                worst_late = worst_late.max((estimate[j] - x[j]).abs() / x[j].abs().max(1.0));
            }
        }
    }
    println!("noise-free: worst error over the last 1000 samples {worst_late:.2e}");
    assert!(worst_late < 1e-9, "{worst_late:e}");
}

/// Solves the prior-covariance DARE P = A P Aᵀ − A P Hᵀ (H P Hᵀ + R)⁻¹ H P Aᵀ + Q by
/// fixed-point iteration with a general inverse, and returns (P_prior, P_posterior).
fn riccati(e: &Estimator) -> (Matrix4<f64>, Matrix4<f64>) {
    let (a, q, r) = (*e.transition(), *e.process_noise(), *e.measurement_noise());
    #[rustfmt::skip]
    let h = SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let posterior = |p: &Matrix4<f64>| {
        let s = h * p * h.transpose() + r;
        p - p * h.transpose() * s.try_inverse().unwrap() * h * p
    };
    let mut p = q;
    for iteration in 0.. {
        let next = a * posterior(&p) * a.transpose() + q;
        let change = (next - p).norm() / next.norm();
        p = next;
        if change < 1e-15 || iteration > 1_000_000 {
            break;
        }
    }
    let residual = a * posterior(&p) * a.transpose() + q - p;
    assert!(
        residual.norm() < 1e-12 * p.norm(),
        "DARE residual {:e}",
        residual.norm()
    );
    (p, posterior(&p))
}

#[test]
fn the_steady_state_covariance_solves_the_riccati_equation() {
    let mut e = estimator();
    let (_, expected) = riccati(&e);
    // P does not depend on the data.
    for _ in 0..50_000 {
        e.update([0.0, 0.0], 0.0);
    }
    let p = e.covariance();
    for i in 0..4 {
        for j in 0..4 {
            let scale = (expected[(i, i)] * expected[(j, j)]).sqrt();
            let error = (p[(i, j)] - expected[(i, j)]).abs() / scale;
            assert!(error < 1e-8, "P({i}, {j}): {error:e}");
        }
    }
    println!(
        "steady state σ: θm {:.3e} rad, θ̇m {:.3e} rad/s, q {:.3e} rad, q̇ {:.3e} rad/s",
        p[(0, 0)].sqrt(),
        p[(1, 1)].sqrt(),
        p[(2, 2)].sqrt(),
        p[(3, 3)].sqrt()
    );
}

#[test]
fn velocity_estimates_beat_finite_differences_of_noisy_encoders() {
    let mut e = estimator();
    let (a, b) = (*e.transition(), *e.input());
    let noise = e
        .process_noise()
        .cholesky()
        .expect("Q_d is positive definite")
        .l();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut x = Vector4::zeros();
    let mut previous = [0.0; 2];
    let n = 40_000;
    let warm_up = 2_000;
    let (mut kf, mut fd, mut count) = ([0.0; 2], [0.0; 2], 0.0);
    let mut squared = Vector4::zeros();
    for k in 0..n {
        let i = current(k);
        let w = noise * Vector4::from_fn(|_, _| rng.normal());
        x = a * x + b * i + w;
        let z = [
            x[0] + SIGMA[0] * rng.normal(),
            x[2] + SIGMA[1] * rng.normal(),
        ];
        let estimate = *e.update(z, i);
        if k >= warm_up {
            // The naive estimator: backward difference of the noisy encoder.
            let naive = [(z[0] - previous[0]) / DT, (z[1] - previous[1]) / DT];
            for (m, state) in [(0, 1), (1, 3)] {
                kf[m] += (estimate[state] - x[state]).powi(2);
                fd[m] += (naive[m] - x[state]).powi(2);
            }
            squared += (estimate - x).map(|v| v * v);
            count += 1.0;
        }
        previous = z;
    }
    let rms = |s: f64| (s / count).sqrt();
    let names = ["motor", "joint"];
    for m in 0..2 {
        let (kf, fd) = (rms(kf[m]), rms(fd[m]));
        println!(
            "{} velocity RMS error: Kalman {kf:.4} rad/s, finite difference {fd:.4} rad/s, ratio {:.1}",
            names[m],
            fd / kf
        );
        assert!(
            kf * 3.0 < fd,
            "{}: Kalman {kf} vs finite difference {fd}",
            names[m]
        );
    }
    // The filter is consistent: its error variance is the covariance it reports (±15 %).
    let p = e.covariance();
    for j in 0..4 {
        let ratio = squared[j] / count / p[(j, j)];
        println!("state {j}: empirical / reported error variance {ratio:.3}");
        assert!((0.85..1.15).contains(&ratio), "state {j}: {ratio}");
    }
}

#[test]
fn non_finite_samples_are_rejected_and_counted() {
    let mut e = estimator();
    e.reset(
        Vector4::new(0.1, 2.0, 0.001, 0.5),
        Matrix4::identity() * 1e-6,
    )
    .unwrap();
    let (a, b) = (*e.transition(), *e.input());
    let before = *e.state();
    let p_before = *e.covariance();
    // A NaN encoder: prediction only.
    let after = *e.update([f64::NAN, 0.001], 0.3);
    assert!(relative_error(&after, &(a * before + b * 0.3)) < 1e-15);
    let predicted = a * p_before * a.transpose() + e.process_noise();
    assert!(relative_error(e.covariance(), &predicted) < 1e-15);
    assert_eq!(e.rejected_measurements(), 1);
    e.update([0.1, f64::INFINITY], 0.3);
    assert_eq!(e.rejected_measurements(), 2);
    assert_eq!(e.rejected_currents(), 0);
    // A NaN current: the last finite current (0.3 A) is used instead.
    let before = *e.state();
    let after = *e.update([f64::NAN, f64::NAN], f64::NAN);
    assert!(relative_error(&after, &(a * before + b * 0.3)) < 1e-15);
    assert_eq!((e.rejected_measurements(), e.rejected_currents()), (3, 1));
    assert!(e.state().iter().all(|v| v.is_finite()));
    // Good samples are used again.
    e.update([0.1, 0.001], 0.0);
    assert_eq!(e.rejected_measurements(), 3);
}

#[test]
fn spring_deflection_and_torque_follow_from_the_estimate() {
    let e = estimator();
    assert_eq!(e.spring_deflection(), None);
    assert_eq!(e.output_torque(), None);
    let mut e = estimator().with_spring(96.1, 588.0).unwrap();
    e.reset(Vector4::new(0.961, 4.0, 0.005, -2.0), Matrix4::identity())
        .unwrap();
    // δ = 0.961/96.1 − 0.005 = 0.005 rad; τ = 588·0.005 = 2.94 N·m.
    assert!((e.spring_deflection().unwrap() - 0.005).abs() < 1e-15);
    assert!((e.output_torque().unwrap() - 2.94).abs() < 1e-12);
    assert_eq!((e.motor_angle(), e.motor_velocity()), (0.961, 4.0));
    assert_eq!((e.joint_angle(), e.joint_velocity()), (0.005, -2.0));
    assert_eq!(e.spring(), Some((96.1, 588.0)));
}

#[test]
fn invalid_models_are_refused_with_the_matrix_named() {
    let (a, b) = romeo();
    let q = process_intensity();
    let r = encoder_noise();
    let mut bad = a;
    bad[(3, 2)] = f64::NAN;
    assert_eq!(
        Estimator::new(bad, b, q, r).unwrap_err(),
        EstimatorError::NonFinite {
            matrix: ModelMatrix::Transition,
            row: 3,
            col: 2
        }
    );
    let mut bad = q;
    bad[(0, 1)] = 1.0;
    assert_eq!(
        Estimator::new(a, b, bad, r).unwrap_err(),
        EstimatorError::NotSymmetric {
            matrix: ModelMatrix::ProcessNoise,
            row: 0,
            col: 1
        }
    );
    let mut bad = q;
    bad[(1, 1)] = -1.0;
    assert_eq!(
        Estimator::new(a, b, bad, r).unwrap_err(),
        EstimatorError::NegativeVariance {
            matrix: ModelMatrix::ProcessNoise,
            index: 1
        }
    );
    for bad in [Matrix2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0)] {
        assert_eq!(
            Estimator::new(a, b, q, bad).unwrap_err(),
            EstimatorError::MeasurementNoiseNotPositiveDefinite
        );
    }
    for dt in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            Estimator::from_continuous(a, b, dt, q, r).unwrap_err(),
            EstimatorError::InvalidSamplePeriod { .. }
        ));
    }
    for (reduction, stiffness) in [
        (0.0, 1.0),
        (1.0, 0.0),
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
    ] {
        assert!(matches!(
            estimator().with_spring(reduction, stiffness).unwrap_err(),
            EstimatorError::InvalidSpring { .. }
        ));
    }
    let mut e = estimator();
    assert!(e
        .reset(Vector4::new(f64::NAN, 0.0, 0.0, 0.0), Matrix4::identity())
        .is_err());
    assert_eq!(e.state(), &Vector4::zeros());
    assert!(EstimatorError::MeasurementNoiseNotPositiveDefinite
        .to_string()
        .contains("positive definite"));
}
