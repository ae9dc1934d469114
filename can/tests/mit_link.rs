//! The MIT motor and its host: the impedance loop against the statics of the plant, the
//! watchdog in simulated time, the stiff-joint projection against the full law, and the MPC
//! step on the stiff SEA through `MitBackend` (in process and over UDP on loopback) against
//! the in-process two-rate run.

use std::f64::consts::TAU;
use std::time::{Duration, Instant};

use nalgebra::{SMatrix, SVector};
use sinew_actuators::tasks::{OutputTracking, TaskWeights};
use sinew_actuators::StiffSea;
use sinew_can::mit::{
    encode_command, impedance_command, model, Command, MitBackend, MitBackendConfig, MitMotor,
    MitMotorConfig, MitNode, MotorMode, SafeCommand, ENTER_MOTOR_MODE,
};
use sinew_can::protocol::Frame;
use sinew_can::{Clock, InProcess, Transport, UdpTransport};
use sinew_costs::StepReference;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
use sinew_dynamics::{Discretized, SemiImplicitEuler};
use sinew_executor::{
    sim_estimator, ComputeDelay, Estimator, Executor, ExecutorConfig, FeedbackLaw, SafeMode,
    SimBackend, SimConfig,
};

const PERIOD: f64 = 2e-4; // s, the bus (and in-process feedback) period
const HORIZON: usize = 100;
const STEP: f64 = 0.5; // rad
const DURATION: f64 = 0.4; // s
const JOINT_ENCODER: u16 = 0x400 + 1;

fn plant() -> StiffSea {
    StiffSea::preset()
}

fn motor(sim: SimConfig) -> MitMotor<StiffSea> {
    let p = plant().parameters;
    let limits = model("sinew-stiff-sea").unwrap().limits;
    let mut config =
        MitMotorConfig::new(1, limits, p.reduction, p.torque_constant, p.current_limit);
    config.joint_encoder_id = Some(JOINT_ENCODER);
    MitMotor::new(config, SimBackend::new(plant(), sim)).unwrap()
}

fn frame(bytes: &[u8; 8]) -> Frame {
    Frame::new(1, bytes).unwrap()
}

fn command_frame(c: &Command) -> Frame {
    let (bytes, _) = encode_command(&model("sinew-stiff-sea").unwrap().limits, c);
    frame(&bytes)
}

#[test]
fn the_impedance_loop_settles_where_the_statics_say() {
    // Holding p_des = 1 rad with kp = 400 N·m/rad against gravity: at rest the motor torque
    // kp·(p_des − p) is the spring's k_s·(p − q) and the gravity torque m·g·l·sin q.
    let mut m = motor(SimConfig::default());
    m.receive(&frame(&ENTER_MOTOR_MODE));
    let hold = Command {
        position: 1.0,
        velocity: 0.0,
        kp: 400.0,
        kd: 40.0,
        torque: 0.0,
    };
    for _ in 0..10_000 {
        m.receive(&command_frame(&hold)).unwrap();
        m.advance(PERIOD).unwrap();
    }
    let p = plant().parameters;
    let x = *m.true_state();
    let (motor_out, q) = (x[0] / p.reduction, x[2]);
    let gravity = p.link_mass * p.gravity * p.link_com_distance * q.sin();
    let kp = model("sinew-stiff-sea").unwrap().limits.kp;
    let kp_sent = kp.from_raw(kp.to_raw(400.0).0) as f64;
    let p_sent = {
        let r = model("sinew-stiff-sea").unwrap().limits.position;
        r.from_raw(r.to_raw(1.0).0) as f64
    };
    let motor_torque = kp_sent * (p_sent - motor_out);
    let spring = p.stiffness * (motor_out - q);
    // Dry friction (2 N·m at the output, smoothed) may hold the motor off by its budget.
    let friction = p.reduction * p.coulomb_friction;
    assert!(
        (motor_torque - spring).abs() <= friction + 0.2,
        "motor {motor_torque} vs spring {spring}"
    );
    assert!(
        (spring - gravity).abs() < 0.2,
        "spring {spring} vs gravity {gravity}"
    );
    assert!(gravity > 5.0 && (p_sent - motor_out) > 0.01, "a real load");
}

#[test]
fn a_silent_host_gets_the_safe_command_within_two_periods() {
    for safe in [SafeCommand::Damping { kd: 5.0 }, SafeCommand::ZeroTorque] {
        let mut m = motor(SimConfig::default());
        let mut config = *m.config();
        config.safe = safe;
        config.watchdog_s = 2.0 * PERIOD;
        m = MitMotor::new(config, SimBackend::new(plant(), SimConfig::default())).unwrap();
        m.receive(&frame(&ENTER_MOTOR_MODE));
        let push = Command {
            position: 0.0,
            velocity: 0.0,
            kp: 0.0,
            kd: 0.0,
            torque: 50.0,
        };
        m.receive(&command_frame(&push)).unwrap();
        // Still tracking just before two periods of silence...
        m.advance(2.0 * PERIOD - 5e-5).unwrap();
        assert_eq!(m.mode(), MotorMode::Tracking);
        assert!(m.torque() > 45.0, "pushing: {}", m.torque());
        // ... and safe one loop tick after.
        m.advance(1e-4).unwrap();
        assert_eq!(m.mode(), MotorMode::Safe);
        assert_eq!(m.counters().watchdog_trips, 1);
        let v = m.true_state()[1] / plant().parameters.reduction;
        match safe {
            SafeCommand::Damping { kd } => {
                assert!(v > 0.01, "the push moved the motor: {v}");
                // −kd·v on the motor's filtered encoder velocity (within the 12 mA-class
                // current noise and the velocity filter's lag).
                let expected = -(kd as f64) * v;
                assert!(
                    m.torque() < 0.0 && (m.torque() - expected).abs() < 0.5 * expected.abs() + 0.5,
                    "damping {} vs −kd·v = {expected}",
                    m.torque()
                );
            }
            SafeCommand::ZeroTorque => assert_eq!(m.torque(), 0.0),
        }
        // A new command brings tracking back.
        m.receive(&command_frame(&push)).unwrap();
        assert_eq!(m.mode(), MotorMode::Tracking);
    }
}

#[test]
fn the_projection_is_the_full_law_on_a_rigid_joint_and_drops_the_deflection_feedback() {
    let p = plant().parameters;
    let (n, kt) = (p.reduction, p.torque_constant);
    let gain = SMatrix::<f64, 1, 4>::new(-0.8, -0.01, -30.0, -0.5);
    let x_star = SVector::from([20.0, 3.0, 0.19, 0.03]);
    let u_star = 1.5;
    let c = impedance_command(u_star, &x_star, &gain, n, kt);
    let full = |x: &SVector<f64, 4>| n * kt * (u_star + (gain * (x - x_star))[0]);
    let deflection = |x: &SVector<f64, 4>| (x[0] / n - x[2], x[1] / n - x[3]);
    let (d_star, dd_star) = deflection(&x_star);
    for x in [
        SVector::from([25.0, -2.0, 0.25 - d_star, -0.02 - dd_star]),
        SVector::from([10.0, 1.0, 0.1 - d_star, 0.01 - dd_star]),
    ] {
        // Same deflection as planned: the command is the full law.
        let mit = c.torque_at((x[0] / n) as f32, (x[1] / n) as f32) as f64;
        assert!(
            (mit - full(&x)).abs() < 1e-3 * full(&x).abs().max(1.0),
            "{mit} vs {}",
            full(&x)
        );
        // Another deflection: the difference is −N·K_T·(K₂(δ − δ*) + K₃(δ̇ − δ̇*)).
        let mut y = x;
        y[2] -= 0.01;
        y[3] += 0.2;
        let (d, dd) = deflection(&y);
        let dropped = -n * kt * (gain[2] * (d - d_star) + gain[3] * (dd - dd_star));
        let mit = c.torque_at((y[0] / n) as f32, (y[1] / n) as f32) as f64;
        assert!((full(&y) - mit - dropped).abs() < 1e-3 * dropped.abs().max(1.0));
    }
}

type Task = OutputTracking<4, 1, StepReference<1>>;
type Model = Discretized<StiffSea, SemiImplicitEuler>;

/// The MPC of examples/position_control on the stiff SEA (shorter run).
fn mpc() -> Mpc<Model, Task, 4, 1> {
    let p = plant().parameters;
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference: StepReference {
            before: SVector::from([0.0]),
            after: SVector::from([STEP]),
            step_knot: 0,
        },
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2 / (p.reduction * p.reduction), 0.0, 1e2]),
        },
    };
    let problem = Problem::new(
        Discretized::new(plant(), SemiImplicitEuler, 1e-3).with_substeps(4),
        task,
        HORIZON,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([p.current_limit])));
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    Mpc::new(problem, options, 1).unwrap()
}

fn estimator(motor_encoder_counts: u32) -> Estimator {
    let mut linear = plant();
    linear.parameters.coulomb_friction = 0.0;
    let p = linear.parameters;
    let sim = SimConfig {
        motor_encoder_counts,
        ..SimConfig::default()
    };
    sim_estimator(linear, p.reduction, p.stiffness, &sim, 1.0 / PERIOD).unwrap()
}

fn executor_config() -> ExecutorConfig {
    ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    }
}

fn iae(trace: &[f64]) -> f64 {
    trace.iter().map(|q| (q - STEP).abs() * PERIOD).sum()
}

/// The in-process two-rate run: law and filter on the host, the plant simulated.
fn in_process() -> f64 {
    let p = plant().parameters;
    let law =
        FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroInput).unwrap();
    let backend = SimBackend::new(plant(), SimConfig::default());
    let mut ex: Executor<_, _, _, HORIZON, _, 4, 1> =
        Executor::new(mpc(), law, estimator(4096), backend, executor_config()).unwrap();
    let mut q = Vec::new();
    ex.run_simulated(DURATION, |_, b| q.push(b.true_state()[2]))
        .unwrap();
    iae(&q)
}

/// The same step with the MIT motor behind `host_link` (its node on its own thread): the
/// joint angle from the output encoder. Returns the IAE and the host's counters.
fn over_mit<T: Transport>(host_link: T) -> (f64, sinew_can::mit::MitHostCounters) {
    let p = plant().parameters;
    let limits = model("sinew-stiff-sea").unwrap().limits;
    let config = MitBackendConfig {
        name: "stiff-sea (MIT motor 1)".into(),
        motor_id: 1,
        master_id: 0,
        joint_encoder_id: Some(JOINT_ENCODER),
        limits,
        reduction: p.reduction,
        torque_constant: p.torque_constant,
        stiffness: p.stiffness,
        clock: Clock::Lockstep,
        period_s: PERIOD,
        safe_kd: 10.0,
        timeout: Duration::from_secs(2),
    };
    let backend = MitBackend::connect(config, host_link).unwrap();
    let law =
        FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroInput).unwrap();
    // The filter's motor-encoder variance from the MIT position step (N·step on θm).
    let counts = (TAU / (p.reduction * limits.position.step() as f64)).round() as u32;
    let mut ex: Executor<_, _, _, HORIZON, _, 4, 1> =
        Executor::new(mpc(), law, estimator(counts), backend, executor_config()).unwrap();
    let mut q = Vec::new();
    ex.run_simulated(DURATION, |_, b| q.push(b.joint_angle().unwrap()))
        .unwrap();
    let backend = ex.into_backend();
    (iae(&q), backend.counters())
}

fn spawn_node(mut link: impl Transport + 'static) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut node = MitNode::new(motor(SimConfig::default()), PERIOD).unwrap();
        node.run_lockstep(&mut link, Duration::from_millis(500))
            .unwrap();
        node.motor().counters().commands
    })
}

#[test]
fn the_mpc_step_through_an_mit_motor_tracks_like_the_in_process_run_in_process_and_over_udp() {
    let reference = in_process();
    let (host, bus) = InProcess::pair();
    let node = spawn_node(bus);
    let (local, counters) = over_mit(host);
    assert_eq!(node.join().unwrap(), counters.commands);
    let ticks = (DURATION / PERIOD).round() as u64;
    assert_eq!(counters.commands, ticks);
    assert_eq!(counters.replies, ticks + 1, "one reply per frame");
    assert_eq!(counters.safe_commands, 0, "a policy was always valid");

    let board = UdpTransport::listen("127.0.0.1:0").unwrap();
    let addr = board.local_addr().unwrap().to_string();
    let node = spawn_node(board);
    let (udp, udp_counters) = over_mit(UdpTransport::connect(&addr).unwrap());
    assert_eq!(node.join().unwrap(), udp_counters.commands);
    eprintln!(
        "IAE in-process {reference:.5}, MIT in-process {local:.5}, MIT over UDP {udp:.5} rad·s; {} of {} commands saturated",
        counters.saturated_commands, counters.commands
    );
    // Lock-step: the UDP run is the in-process one, frame for frame.
    assert_eq!(udp, local);
    assert!(
        (local - reference).abs() <= 0.1 * reference,
        "MIT {local:.5} vs in-process {reference:.5} rad·s"
    );
}

#[test]
fn in_real_time_the_motor_answers_at_once_and_a_silent_host_trips_the_watchdog() {
    use sinew_executor::Backend;
    let (host, bus) = InProcess::pair();
    let idle = Duration::from_millis(300);
    let node = std::thread::spawn(move || {
        // A 20 ms watchdog: the host's 5 kHz ticks on a shared machine jitter by milliseconds.
        let mut m = motor(SimConfig::default());
        let mut config = *m.config();
        config.watchdog_s = 2e-2;
        m = MitMotor::new(config, SimBackend::new(plant(), SimConfig::default())).unwrap();
        let mut node = MitNode::new(m, PERIOD).unwrap();
        let mut bus = Heard {
            inner: bus,
            last: None,
        };
        // A node that gives up after 300 ms of silence: a host stalled by a loaded machine
        // for less than that still finds its motor.
        let started = Instant::now();
        node.run_realtime(&mut bus, idle).unwrap();
        let (ran, heard) = (
            started.elapsed(),
            bus.last.expect("frames").duration_since(started),
        );
        (
            node.motor().counters(),
            node.motor().mode(),
            node.motor().time(),
            ran,
            heard,
        )
    });
    let p = plant().parameters;
    let config = MitBackendConfig {
        name: "real-time motor".into(),
        motor_id: 1,
        master_id: 0,
        joint_encoder_id: Some(JOINT_ENCODER),
        limits: model("sinew-stiff-sea").unwrap().limits,
        reduction: p.reduction,
        torque_constant: p.torque_constant,
        stiffness: p.stiffness,
        clock: Clock::FreeRunning,
        period_s: PERIOD,
        safe_kd: 10.0,
        timeout: Duration::from_secs(1),
    };
    let mut backend = MitBackend::connect(config, host).unwrap();
    // 20 ms of damping commands (no policy) at 5 kHz of wall time.
    for k in 1..=100 {
        backend.advance_to(k as f64 * PERIOD).unwrap();
    }
    let m = backend.read().unwrap();
    let step = model("sinew-stiff-sea").unwrap().limits.position.step() as f64;
    assert!(
        m.outputs[0].abs() <= p.reduction * step,
        "at rest: {}",
        m.outputs[0]
    );
    assert_eq!(backend.counters().replies, 101);
    // The host goes silent (but keeps the link open): the watchdog trips on the wall clock.
    std::thread::sleep(Duration::from_millis(400));
    drop(backend);
    let (counters, mode, time, ran, heard) = node.join().unwrap();
    assert_eq!(counters.commands, 100);
    assert!(counters.watchdog_trips >= 1);
    assert_eq!(mode, MotorMode::Safe);
    // The motor's clock follows the node's wall clock: it ran through the silence after the
    // last frame the node heard, and never ahead of the wall clock (one loop tick of slack).
    let (ran, heard) = (ran.as_secs_f64(), heard.as_secs_f64());
    assert!(
        time >= heard + idle.as_secs_f64() - 1e-4 && time <= ran + 1e-4,
        "motor clock {time} s, last frame at {heard} s, node ran {ran} s"
    );
}

/// The node's end of the bus, noting the wall time of the last frame it received.
struct Heard<T> {
    inner: T,
    last: Option<Instant>,
}

impl<T: Transport> Transport for Heard<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), sinew_can::TransportError> {
        self.inner.send(frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, sinew_can::TransportError> {
        let frame = self.inner.receive(timeout)?;
        if frame.is_some() {
            self.last = Some(Instant::now());
        }
        Ok(frame)
    }
}
