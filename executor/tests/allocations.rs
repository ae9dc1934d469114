//! The board's code does not touch the heap: a counting global allocator (per thread, so the
//! parallel test harness does not interfere) sees no allocation in `FeedbackLaw::command`,
//! `Estimator::update`, `Policy::from_slices` or `FeedbackLaw::set_policy`.

use sinew_testing::allocations_during;
use std::hint::black_box;

use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector4};
use sinew_executor::{CommandMode, Estimator, FeedbackLaw, Policy, SafeMode};

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

#[test]
fn the_counter_sees_allocations() {
    let (count, v) = allocations_during(|| vec![1.0f64; 16]);
    assert!(count >= 1 && v.len() == 16);
}

const KNOTS: usize = 50;

#[test]
fn policy_construction_and_feedback_commands_do_not_allocate() {
    // The knot data is prepared outside the measured region, as the bus driver would.
    let u = vec![SVector::from([0.3]); KNOTS];
    let x: Vec<SVector<f64, 4>> = (0..=KNOTS)
        .map(|k| SVector::from([1e-3 * k as f64, 1.0, 1e-5 * k as f64, 0.01]))
        .collect();
    let k = vec![SMatrix::<f64, 1, 4>::from_row_slice(&[-2.0, -0.05, 30.0, -0.1]); KNOTS];
    let mut law: FeedbackLaw<4, 1, KNOTS> =
        FeedbackLaw::symmetric(SVector::from([1.0]), SafeMode::motor_velocity_damping(0.01))
            .unwrap();
    let x_hat = SVector::from([0.01, 1.2, 1e-4, 0.0]);
    let nan = SVector::from([f64::NAN, 0.0, 0.0, 0.0]);

    let (count, modes) = allocations_during(|| {
        let mut modes = [0usize; 4];
        let mut tally = |mode: CommandMode| modes[mode as usize] += 1;
        tally(law.command(0.0, &x_hat).mode);
        for sequence in 1..=3 {
            let policy = Policy::from_slices(0.0, 1e-3, sequence, &u, &x, &k).unwrap();
            law.set_policy(black_box(policy)).unwrap();
        }
        assert!(law
            .set_policy(Policy::from_slices(0.0, 1e-3, 1, &u, &x, &k).unwrap())
            .is_err());
        // 5 kHz over the 50 ms horizon and 10 ms past it, half a tick off the knots.
        for tick in 0..300 {
            let t = (tick as f64 + 0.5) * 2e-4;
            tally(black_box(law.command(t, &x_hat)).mode);
        }
        tally(law.command(0.01, &nan).mode);
        tally(law.command(f64::NAN, &x_hat).mode);
        modes
    });
    assert_eq!(count, 0, "{count} heap allocations");
    // Every mode was exercised: NoPolicy, Tracking (250 ticks), Stale (50), BadInput (2).
    assert_eq!(
        modes[CommandMode::Tracking as usize]
            + modes[CommandMode::Stale as usize]
            + modes[CommandMode::NoPolicy as usize]
            + modes[CommandMode::BadInput as usize],
        303
    );
    assert_eq!(modes[CommandMode::NoPolicy as usize], 1);
    assert_eq!(modes[CommandMode::Tracking as usize], 250);
    assert_eq!(modes[CommandMode::Stale as usize], 50);
    assert_eq!(modes[CommandMode::BadInput as usize], 2);
}

#[test]
fn estimator_updates_do_not_allocate() {
    let dt = 2e-4;
    #[rustfmt::skip]
    let a = Matrix4::new(1.0, dt, 0.0, 0.0, -0.5, 0.99, 0.5, 0.0, 0.0, 0.0, 1.0, dt, 0.4, 0.0, -0.4, 0.98);
    let b = Vector4::new(0.0, 0.3, 0.0, 0.0);
    let mut estimator =
        Estimator::new(a, b, Matrix4::identity() * 1e-6, Matrix2::identity() * 1e-8)
            .unwrap()
            .with_spring(96.1, 588.0)
            .unwrap();
    let (count, torque) = allocations_during(|| {
        let mut torque = 0.0;
        for k in 0..5_000 {
            let angle = 1e-3 * k as f64;
            black_box(estimator.update([angle, angle / 96.1], 0.1));
            torque += estimator.output_torque().unwrap();
        }
        estimator.update([f64::NAN, 0.0], f64::NAN);
        torque
    });
    assert_eq!(count, 0, "{count} heap allocations");
    assert!(torque.is_finite());
    assert_eq!(estimator.rejected_measurements(), 1);
}

#[test]
fn extended_filter_updates_do_not_allocate() {
    // The generic extended Kalman filter on the McKibben pair's RK4 step (AD Jacobian), five
    // states and three sensor channels.
    use sinew_actuators::McKibbenPair;
    use sinew_executor::StateEstimator;
    use sinew_executor::{McKibbenEstimator, McKibbenNoise, McKibbenSimConfig, SensorReading};
    let pair = McKibbenPair::preset();
    let noise = McKibbenNoise::for_sim(&McKibbenSimConfig::default()).with_disturbance();
    let mut estimator = McKibbenEstimator::new(pair, 2e-4, noise);
    let x0 = SVector::from([1.9, 0.0, 0.2e6, 0.2e6]);
    estimator.reset(x0);
    let u = SVector::from([0.2e6, 0.2e6]);
    let (count, last) = allocations_during(|| {
        let mut last = SVector::zeros();
        for k in 0..2_000 {
            let reading = SensorReading {
                time: k as f64 * 2e-4,
                outputs: SVector::from([1.9 + 1e-5 * k as f64, 0.2e6, 0.2e6]),
                applied: u,
            };
            last = black_box(StateEstimator::update(&mut estimator, &reading, &u));
        }
        last
    });
    assert_eq!(count, 0, "{count} heap allocations");
    assert!(last.iter().all(|v| v.is_finite()));
}
