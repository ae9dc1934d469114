//! A new user's path through Sinew's public API: a model of their own, a DDP solve, `Mpc`
//! over it, and a two-rate run (MPC + feedback law on an extended Kalman filter, simulated
//! plant with biased parameters) through the executor.

use sinew::executor::CommandMode;
use sinew::prelude::*;
use sinew_downstream::{GearedServo, RampTracking};

/// Knot period of the plan (s): 500 Hz.
const DT: f64 = 2e-3;
/// Supply voltage (V).
const SUPPLY: f64 = 12.0;
const TARGET: f64 = 1.0;

fn ramp() -> RampTracking {
    // 1 rad in 0.15 s.
    RampTracking {
        rate_per_knot: TARGET * DT / 0.15,
        target: TARGET,
        angle_weight: 1e3,
        voltage_weight: 1e-4,
    }
}

fn servo_problem<C: Cost<3, 1>>(
    cost: C,
    horizon: usize,
) -> Problem<Discretized<GearedServo, Rk4>, C, 3, 1> {
    Problem::new(
        Discretized::new(GearedServo::nominal(), Rk4, DT),
        cost,
        horizon,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([SUPPLY])))
}

// Truth: static balance while the link is held (v = 0, the motor torque holds gravity:
// i = mgl·sin q/(NK), V = R·i), checked half-way through the hold, where the horizon's end does
// not pull on the plan (the cost has no term after the last knot, so the plan lets the current
// sag in its last milliseconds); the target at the end; the supply bound.
#[test]
fn a_ddp_solve_lifts_the_link_and_holds_it_against_gravity() {
    let horizon = 200;
    let mut solver = Solver::new(servo_problem(ramp(), horizon), Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);
    let servo = GearedServo::nominal();
    let end = s.x[horizon];
    assert!((end[0] - TARGET).abs() < 5e-3, "q_T = {}", end[0]);
    assert!(end[1].abs() < 0.05, "v_T = {}", end[1]);
    // The ramp reaches the target at knot 75 (0.15 s); knot 150 is 0.15 s into the hold.
    let held = s.x[150];
    assert!((held[0] - TARGET).abs() < 5e-3, "q = {}", held[0]);
    assert!(held[1].abs() < 1e-2, "v = {}", held[1]);
    let holding_voltage = servo.holding_voltage(held[0]);
    let holding_current = holding_voltage / servo.resistance;
    assert!(
        (held[2] - holding_current).abs() < 0.02 * holding_current,
        "i = {} A, gravity needs {holding_current} A",
        held[2]
    );
    let u = s.u[150][0];
    assert!(
        (u - holding_voltage).abs() < 0.02 * holding_voltage,
        "V = {u} vs {holding_voltage} V"
    );
    assert!(s.max_abs_control() <= SUPPLY);
}

// Truth: the ramp itself, followed in closed loop on the model, and the knots the horizon
// moved (it shifts by the elapsed knots); a borrowed cost works as an owned one.
#[test]
fn mpc_over_a_borrowed_user_cost_follows_the_ramp() {
    let cost = ramp();
    let mut mpc = Mpc::new(servo_problem(&cost, 60), Options::default(), 2).unwrap();
    assert_eq!(mpc.dt(), DT); // from the Discretized model
    let plant = Discretized::new(GearedServo::nominal(), Rk4, DT);
    let mut x = SVector::zeros();
    mpc.initialize(0.0, &x).unwrap();
    let knots = 150;
    let mut worst_tracking_error: f64 = 0.0;
    for k in 1..=knots {
        x = plant.step(&x, &mpc.solution().u[0]);
        mpc.update(k as f64 * DT, &x).unwrap();
        if k > 25 {
            worst_tracking_error = worst_tracking_error.max((x[0] - cost.reference(k)).abs());
        }
    }
    assert_eq!(mpc.start_knot(), knots);
    assert!(
        worst_tracking_error < 0.05,
        "{worst_tracking_error} rad off the ramp"
    );
    assert!((x[0] - TARGET).abs() < 0.02, "q = {}", x[0]);
}

// Truth: the set point, reached on a plant whose inertia, friction and gravity are off from
// the model the MPC and the filter use; the run never fell back to the safe mode.
#[test]
fn a_two_rate_run_on_a_biased_plant_reaches_the_target() {
    let nominal = GearedServo::nominal();
    let real = GearedServo {
        inertia: nominal.inertia * 1.2,
        damping: nominal.damping * 1.5,
        gravity_torque: nominal.gravity_torque * 0.8,
        ..nominal
    };
    const HORIZON: usize = 60;
    let mpc = Mpc::new(servo_problem(ramp(), HORIZON), Options::default(), 1).unwrap();
    // Sensors: a 4096-count encoder on the output shaft, a current sensor with 10 mA noise.
    let h = SMatrix::<f64, 2, 3>::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let sensor = LinearSensor::new(
        h,
        SVector::from([0.0, 0.01]),
        SVector::from([encoder_step(4096), 0.0]),
    )
    .unwrap();
    let feedback_dt = 2e-4;
    let filter =
        ModelFilter::for_model(nominal, feedback_dt, sensor, SVector::from([0.0, 1e3, 1e2]))
            .unwrap();
    let plant = SimBackend::new(real, SimSettings::new(sensor));
    // Safe mode: brake with the back-EMF, V = −0.5 V·s/rad · v.
    let safe = SafeMode::Damping {
        gains: SMatrix::<f64, 1, 3>::new(0.0, 0.5, 0.0),
    };
    let law = FeedbackLaw::<3, 1, HORIZON>::symmetric(SVector::from([SUPPLY]), safe).unwrap();
    let config = ExecutorConfig {
        feedback_rate_hz: 1.0 / feedback_dt,
        mpc_rate_hz: 1.0 / DT,
        terms: PolicyTerms::BOTH,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, filter, plant, config).unwrap();
    // The first policy reaches the board after the compute and bus delays: the ticks before
    // it run the safe mode, every tick after it tracks.
    let first_policy = 2e-4 + ExecutorConfig::default().bus_delay_s;
    let (mut waiting, mut untracked) = (0, 0);
    let mut last = (0.0, SVector::<f64, 3>::zeros());
    let stats = executor
        .run_simulated(0.4, |sample, sim| {
            let tracking = sample.mode == CommandMode::Tracking;
            if sample.time < first_policy - 1e-9 {
                waiting += 1;
            } else if !tracking {
                untracked += 1;
            }
            last = (sample.time, *sim.true_state());
        })
        .unwrap();
    assert!((last.0 - 0.4).abs() < 1e-3, "ran to t = {} s", last.0);
    assert!((last.1[0] - TARGET).abs() < 0.03, "q = {} rad", last.1[0]);
    assert_eq!(stats.mpc_errors, 0);
    assert_eq!(
        untracked, 0,
        "ticks off the policy after the first one arrived"
    );
    assert_eq!(waiting, 2); // 0.4 ms at 5 kHz
    assert_eq!(stats.safe_commands, waiting);
}
