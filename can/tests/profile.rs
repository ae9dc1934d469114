//! A second frame profile through the same board node and host backend: a joint-only model
//! (a pendulum, x = [q, q̇], one torque input, one joint encoder) deployed over the Sinew
//! protocol with the generic extended Kalman filter on the board. Truths: the same executor
//! with the law and filter on the host (in-process) and the plant's true state.

use std::thread::JoinHandle;
use std::time::Duration;

use nalgebra::{SMatrix, SVector};
use sinew_can::node::{Node, NodeConfig};
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::{decode, encode, ControlCommand, ControlFrame, Message, NodeId};
use sinew_can::{BoardEstimate, CanBackend, CanBackendConfig, InProcess};
use sinew_costs::TrackingCost;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
use sinew_dynamics::{models::Pendulum, Discretized, Rk4};
use sinew_executor::{
    encoder_step, ComputeDelay, Executor, ExecutorConfig, FeedbackLaw, LinearSensor, ModelFilter,
    SafeMode, SimBackend, SimSettings,
};

const HORIZON: usize = 80;
const TARGET: f64 = 0.5; // rad
const DURATION: f64 = 1.0; // s
const LIMIT: f64 = 20.0; // N·m

type Filter = ModelFilter<Pendulum, 2, 1, 1>;
type Sim = SimBackend<Pendulum, 2, 1, 1>;

fn id() -> NodeId {
    NodeId::new(5).unwrap()
}

fn sensor() -> LinearSensor<2, 1> {
    LinearSensor::new(
        SMatrix::<f64, 1, 2>::new(1.0, 0.0),
        SVector::zeros(),
        SVector::from([encoder_step(16384)]),
    )
    .unwrap()
}

fn plant() -> Sim {
    SimBackend::new(Pendulum::default(), SimSettings::new(sensor()))
}

fn filter() -> Filter {
    ModelFilter::for_model(
        Pendulum::default(),
        2e-4,
        sensor(),
        SVector::from([0.0, 10.0]),
    )
    .unwrap()
}

fn law<const CAP: usize>() -> FeedbackLaw<2, 1, CAP> {
    FeedbackLaw::symmetric(SVector::from([LIMIT]), SafeMode::ZeroInput).unwrap()
}

type Cost = TrackingCost<2, 1, SVector<f64, 2>, SVector<f64, 1>>;

fn mpc() -> Mpc<Discretized<Pendulum, Rk4>, Cost, 2, 1> {
    let p = Pendulum::default();
    // Hold torque at the target: m g l sin q*.
    let hold = p.mass * p.gravity * p.length * TARGET.sin();
    let cost = TrackingCost::new(
        SMatrix::from_diagonal(&SVector::from([100.0, 0.1])),
        SVector::from([TARGET, 0.0]),
        SMatrix::from_element(1e-3),
        SVector::from([hold]),
    )
    .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([1e3, 10.0])));
    let problem = Problem::new(Discretized::new(p, Rk4, 1e-3), cost, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([LIMIT])));
    Mpc::new(problem, Options::default(), 2).unwrap()
}

fn config() -> ExecutorConfig {
    ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    }
}

fn integrated_error(trace: &[(f64, f64)]) -> f64 {
    trace.iter().map(|(_, q)| (q - TARGET).abs() * 2e-4).sum()
}

fn board() -> Node<Filter, Sim, 2, 1> {
    Node::new(
        NodeConfig::new(id()),
        FrameProfile::joint(),
        law(),
        filter(),
        plant(),
    )
    .unwrap()
}

fn spawn_board(mut link: InProcess) -> JoinHandle<Node<Filter, Sim, 2, 1>> {
    std::thread::spawn(move || {
        let mut node = board();
        node.run_lockstep(&mut link, Duration::from_millis(500))
            .unwrap();
        node
    })
}

#[test]
fn a_joint_only_model_runs_through_the_board_node_like_in_process() {
    // In-process: law and filter on the host.
    let mut ex: Executor<_, _, _, HORIZON, _, 2, 1> =
        Executor::new(mpc(), law(), filter(), plant(), config()).unwrap();
    let mut trace = Vec::new();
    ex.run_simulated(DURATION, |s, b| trace.push((s.time, b.true_state()[0])))
        .unwrap();
    let reference = integrated_error(&trace);
    let in_process_end = *ex.backend().true_state();

    // Over the protocol: the board node runs the law and the filter, laid out by the profile.
    let (host, board_end) = InProcess::pair();
    let node = spawn_board(board_end);
    let can = CanBackend::connect(
        CanBackendConfig::new("pendulum", id()),
        FrameProfile::joint(),
        host,
    )
    .unwrap();
    let mut ex: Executor<_, _, _, HORIZON, BoardEstimate, 2, 1> =
        Executor::new(mpc(), law(), BoardEstimate, can, config()).unwrap();
    let mut trace = Vec::new();
    let stats = ex
        .run_simulated(DURATION, |s, _| trace.push((s.time, s.estimate[0])))
        .unwrap();
    let over_can = integrated_error(&trace);
    let last = *ex.backend().latest().unwrap();
    drop(ex);
    let node = node.join().unwrap();
    let end = *node.plant().true_state();
    println!(
        "pendulum to {TARGET} rad: IAE over CAN {over_can:.5} vs in-process {reference:.5} rad·s; \
         end q = {:.5} (in-process {:.5}) rad",
        end[0], in_process_end[0]
    );
    // Every publication was applied, nothing refused.
    let c = node.counters();
    assert_eq!(c.applied as usize, (DURATION * 1000.0) as usize);
    assert_eq!(c.malformed + c.bad_values + c.stale, 0, "{c:?}");
    assert!(
        stats.safe_commands <= 2,
        "{} safe commands",
        stats.safe_commands
    );
    // The plant reached and holds the target (the hold torque is in the cost's reference).
    assert!(
        (end[0] - TARGET).abs() < 5e-3 && end[1].abs() < 0.05,
        "{end}"
    );
    // The same tracking as in-process, within 10 %.
    assert!(
        (over_can - reference).abs() <= 0.1 * reference,
        "CAN {over_can:.5} vs in-process {reference:.5} rad·s"
    );
    // The host's estimate is the board's: q from the encoder slot (within one count of the
    // true angle), q̇ from the filter; the motor slots travel as 0.
    assert_eq!((last.slots[0], last.slots[2]), (0.0, 0.0));
    assert!((last.state[0] - end[0]).abs() <= encoder_step(16384) + 1e-6);
    assert!(last.state[1].abs() < 0.05);
}

#[test]
fn knots_are_read_through_the_profile() {
    // A knot frame holding q* = 0.3 rad with K on the joint slots: the board's policy has
    // x* = [0.3, 0] and K = [-50, -5] (N·m/rad, N·m·s/rad).
    let mut node = board();
    let enable = ControlFrame {
        command: ControlCommand::Enable,
        watchdog_us: 100_000,
    };
    node.handle(&encode(id(), &Message::Control(enable)));
    for index in 0..2u8 {
        let knot = sinew_can::protocol::KnotFrame {
            sequence: 1,
            start_time_us: 0,
            knot_period_us: 50_000,
            index,
            count: 2,
            feedforward: 1.0,
            state: [7.0, 7.0, 0.3, 0.0], // motor slots are not this profile's: ignored
            gain: [9.0, 9.0, -50.0, -5.0],
        };
        node.handle(&encode(id(), &Message::Knot(knot)));
    }
    assert_eq!(node.counters().applied, 1);
    let policy = node.law().policy().unwrap();
    assert_eq!(policy.states()[0], SVector::from([0.3f32 as f64, 0.0]));
    assert_eq!(
        policy.gains()[0],
        SMatrix::<f64, 1, 2>::from_row_slice(&[-50.0, -5.0])
    );
    // At rest at q = 0 the board commands u* + K (x̂ − x*) = 1 + (−50)(0 − 0.3) = 16 N·m.
    let mut sent = Vec::new();
    node.step(|f| sent.push(f)).unwrap();
    let Ok((_, Message::State(state))) = decode(&sent[0]) else {
        panic!("{sent:?}")
    };
    assert!(
        (state.current_ma as f64 * 1e-3 - 16.0).abs() < 2e-3,
        "{state:?}"
    );
    assert_eq!((state.motor_angle, state.motor_velocity), (0.0, 0.0));
}

#[test]
fn a_profile_reading_a_missing_sensor_channel_is_refused() {
    // The two-mass layout on a 2-state plant does not type-check; a joint profile that reads
    // sensor channel 1 of a one-channel plant is refused with the slot and channel.
    let mut report = FrameProfile::joint().report_slots();
    report[1] = Some(sinew_can::profile::ReportSlot {
        state: 0,
        source: sinew_can::profile::Source::Sensor(1),
    });
    let profile = FrameProfile::<2>::new(FrameProfile::joint().knot_slots(), report).unwrap();
    let err = Node::new(NodeConfig::new(id()), profile, law(), filter(), plant())
        .err()
        .unwrap();
    assert!(err.to_string().contains("sensor channel 1"), "{err}");
}
