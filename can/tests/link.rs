//! The host and the board over an in-process link in lock-step: the CAN executor tracks like
//! the in-process simulation, survives lost, delayed and reordered frames, refuses malformed
//! ones, and both sides notice when the other goes silent.

mod common;

use std::thread::JoinHandle;
use std::time::Duration;

use common::{board, estimator, law, mpc, node_id, Board, DURATION, HORIZON, STEP};
use nalgebra::{SMatrix, SVector};
use sinew_actuators::ScrewCableSea;
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::{
    decode, encode, ControlCommand, ControlFrame, FaultCode, Frame, Function, KnotFrame, Message,
    ModeCode, NodeId,
};
use sinew_can::{
    BoardEstimate, CanBackend, CanBackendConfig, FaultConfig, Faulty, InProcess, Transport,
};
use sinew_executor::{
    Backend, BackendError, ComputeDelay, Executor, ExecutorConfig, ExecutorError, Policy,
    SimBackend, SimConfig, StateEstimator,
};

/// The board in lock-step on its own thread; it returns when the host is gone.
fn spawn_board(mut link: impl Transport + 'static) -> JoinHandle<Board> {
    std::thread::spawn(move || {
        let mut node = board();
        node.run_lockstep(&mut link, Duration::from_millis(500))
            .unwrap();
        node
    })
}

/// ∫|q − q_ref| dt (rad·s) of a trace of (t, q).
fn integrated_error(trace: &[(f64, f64)]) -> f64 {
    trace.iter().map(|(_, q)| (q - STEP).abs() * 2e-4).sum()
}

/// The in-process simulation: executor, law and estimator on the host.
fn simulated() -> f64 {
    let config = ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let backend = SimBackend::new(ScrewCableSea::paper(), SimConfig::default());
    let mut ex: Executor<_, _, _, HORIZON, _, 4, 1> =
        Executor::new(mpc(), law(), estimator(), backend, config).unwrap();
    let mut trace = Vec::new();
    ex.run_simulated(DURATION, |s, b| trace.push((s.time, b.true_state()[2])))
        .unwrap();
    integrated_error(&trace)
}

struct CanRun<T> {
    result: Result<f64, ExecutorError>,
    backend: CanBackend<T, 4>,
    safe_commands: u64,
}

/// The same run with the board behind `host_link`; q is the board's joint encoder.
fn over_can<T: Transport>(host_link: T, name: &str, duration: f64) -> CanRun<T> {
    let backend = CanBackend::connect(
        CanBackendConfig::new(name, node_id()),
        FrameProfile::two_mass(),
        host_link,
    )
    .unwrap();
    let config = ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut ex: Executor<_, _, _, HORIZON, BoardEstimate, 4, 1> =
        Executor::new(mpc(), law(), BoardEstimate, backend, config).unwrap();
    let mut trace = Vec::new();
    let result = ex.run_simulated(duration, |s, _| trace.push((s.time, s.estimate[2])));
    let safe_commands = result.as_ref().map_or(0, |s| s.safe_commands);
    let result = result.map(|_| integrated_error(&trace));
    CanRun {
        result,
        backend: ex.into_backend(),
        safe_commands,
    }
}

#[test]
fn the_can_link_tracks_like_the_in_process_simulation() {
    let reference = simulated();
    let (host, board_end) = InProcess::pair();
    let board = spawn_board(board_end);
    let run = over_can(host, "knee", DURATION);
    let can = run.result.unwrap();
    let counters = run.backend.board_counters().unwrap();
    drop(run.backend);
    let node = board.join().unwrap();
    // Every publication arrived whole and was applied; nothing was refused.
    assert_eq!(node.counters().applied, 1500 / 5);
    assert_eq!(node.counters().malformed + node.counters().bad_values, 0);
    assert!(counters.applied > 0);
    // Same integrated error within 10 % (the board applies each policy one feedback tick
    // after the MPC tick instead of two; the host sees the quantised encoder).
    assert!(
        (can - reference).abs() <= 0.1 * reference,
        "CAN {can:.5} vs in-process {reference:.5} rad·s"
    );
    // Only the first tick (before any policy) was not tracking.
    assert!(
        run.safe_commands <= 2,
        "{} safe commands",
        run.safe_commands
    );
}

/// A run with `faults` on the host's knot frames: (integrated error, board counters, faults
/// injected, publications sent).
fn faulty_run(
    faults: FaultConfig,
) -> (
    f64,
    sinew_can::protocol::HeartbeatFrame,
    sinew_can::FaultCounts,
    u32,
) {
    let (host, board_end) = InProcess::pair();
    let board = spawn_board(board_end);
    let run = over_can(Faulty::new(host, faults), "knee", DURATION);
    let iae = run.result.unwrap();
    let counts = run.backend.transport().counts();
    let publications = run.backend.counters().publications as u32;
    drop(run.backend);
    let node = board.join().unwrap();
    (iae, node.counters(), counts, publications)
}

#[test]
fn lost_delayed_and_reordered_frames_are_rejected_by_sequence_and_tracking_degrades_gracefully() {
    let knots_only = FaultConfig {
        seed: 11,
        only: Some(Function::Knot),
        ..FaultConfig::default()
    };
    let (clean, ..) = faulty_run(knots_only);
    // (what, faults, largest relative increase of the integrated error)
    let cases = [
        (
            "10 % of knot frames lost",
            FaultConfig {
                drop_fraction: 0.1,
                ..knots_only
            },
            0.4,
        ),
        (
            "10 % of knot frames reordered",
            FaultConfig {
                reorder_fraction: 0.1,
                ..knots_only
            },
            0.1,
        ),
        (
            "knot frames delayed by 2 frames (a publication arrives 1 ms late)",
            FaultConfig {
                delay_frames: 2,
                ..knots_only
            },
            0.5,
        ),
        (
            "all three",
            FaultConfig {
                drop_fraction: 0.1,
                reorder_fraction: 0.1,
                delay_frames: 2,
                ..knots_only
            },
            1.5,
        ),
    ];
    for (what, faults, bound) in cases {
        let (iae, c, counts, publications) = faulty_run(faults);
        println!(
            "{what}: IAE {iae:.5} vs {clean:.5} rad·s (+{:.1} %), {} of {publications} policies applied, {} stale knots, {} incomplete publications",
            100.0 * (iae / clean - 1.0),
            c.applied,
            c.stale,
            c.incomplete
        );
        // Publications with a lost knot are never applied; a reordered knot of an older
        // publication is refused by its sequence number.
        if faults.drop_fraction > 0.0 {
            assert!(
                counts.dropped > 0 && c.applied < publications,
                "{what}: {c:?}"
            );
        }
        if faults.reorder_fraction > 0.0 {
            assert!(counts.reordered > 0 && c.stale > 0, "{what}: {c:?}");
        }
        assert!(c.applied > publications / 2, "{what}: {c:?}");
        assert!(
            iae <= (1.0 + bound) * clean,
            "{what}: IAE {iae:.5} vs clean {clean:.5} rad·s"
        );
    }
}

/// A valid knot frame of publication `sequence`.
fn knot(sequence: u32, index: u8, count: u8) -> KnotFrame {
    KnotFrame {
        sequence,
        start_time_us: 0,
        knot_period_us: 1000,
        index,
        count,
        feedforward: 0.5,
        state: [0.0; 4],
        gain: [-1.0, -0.01, 0.0, 0.0],
    }
}

fn enable(node: &mut Board, watchdog_us: u32) {
    node.handle(&encode(
        node_id(),
        &Message::Control(ControlFrame {
            command: ControlCommand::Enable,
            watchdog_us,
        }),
    ));
}

fn publish(node: &mut Board, knots: &[KnotFrame]) {
    for k in knots {
        node.handle(&encode(node_id(), &Message::Knot(*k)));
    }
}

/// `frame` with its payload bytes `at..at + 4` replaced by `value`.
fn patched(frame: &Frame, at: usize, value: f32) -> Frame {
    let mut data = frame.data().to_vec();
    data[at..at + 4].copy_from_slice(&value.to_le_bytes());
    Frame::new(frame.id() as u32, &data).unwrap()
}

#[test]
fn malformed_frames_are_counted_and_never_applied() {
    let mut node = board();
    enable(&mut node, 0);
    publish(&mut node, &[knot(1, 0, 2), knot(1, 1, 2)]);
    assert_eq!(node.counters().applied, 1);
    let held = *node.law().policy().unwrap();

    let good = encode(node_id(), &Message::Knot(knot(2, 0, 2)));
    let knot_id = good.id() as u32;
    // Wrong length: a 32-byte knot frame.
    node.handle(&Frame::new(knot_id, &good.data()[..32]).unwrap());
    // Unknown function 0x6 and node 0.
    node.handle(&Frame::new(0x6 << 7 | 1, &[0; 8]).unwrap());
    // Board → host frames sent to the board.
    node.handle(&Frame::new(Function::State.id(node_id()) as u32, &[0; 24]).unwrap());
    // NaN feedforward, ∞ state, NaN gain.
    node.handle(&patched(&good, 12, f32::NAN));
    node.handle(&patched(&good, 20, f32::INFINITY));
    node.handle(&patched(&good, 44, f32::NAN));
    // An out-of-range gain (10⁹ A/rad) and an out-of-range feedforward (10⁴ A).
    node.handle(&patched(&good, 32, 1e9));
    node.handle(&patched(&good, 12, 1e4));
    // Knot 3 of 2.
    let mut layout = knot(2, 0, 2);
    layout.index = 3;
    let mut bad_layout = encode(node_id(), &Message::Knot(knot(2, 0, 2)))
        .data()
        .to_vec();
    bad_layout[10] = layout.index;
    node.handle(&Frame::new(knot_id, &bad_layout).unwrap());
    // Another node's frame is not ours to count.
    let other = NodeId::new(2).unwrap();
    node.handle(&encode(other, &Message::Knot(knot(9, 0, 2))));

    let c = node.counters();
    assert_eq!(c.malformed, 4, "{c:?}"); // length, unknown function, wrong direction, layout
    assert_eq!(c.bad_values, 5, "{c:?}"); // three non-finite, two out of range
    assert_eq!(c.received, 12); // and the enable and the first publication
                                // Knot 1 of publication 2 alone completes nothing: knot 0 never arrived intact.
    node.handle(&encode(node_id(), &Message::Knot(knot(2, 1, 2))));
    assert_eq!(node.counters().applied, 1);
    assert_eq!(node.law().policy(), Some(&held));
    // The whole publication, intact, is applied.
    node.handle(&good);
    assert_eq!(node.counters().applied, 2);
    assert_eq!(node.law().policy().unwrap().sequence(), 2);
}

#[test]
fn sent_policies_arrive_as_sent_up_to_f32() {
    let (host, mut board_end) = InProcess::pair();
    let handle = std::thread::spawn(move || {
        let mut node = board();
        // Enable, the first sync (one tick), then the knots.
        for _ in 0..2 {
            let frame = board_end.receive(Duration::from_secs(5)).unwrap().unwrap();
            if node.handle(&frame).is_some() {
                // The host may be gone by the heartbeat: nothing to report then.
                node.step(|f| {
                    let _ = board_end.send(&f);
                })
                .unwrap();
            }
        }
        while let Ok(Some(frame)) = board_end.receive(Duration::from_millis(200)) {
            node.handle(&frame);
        }
        node
    });
    let mut can = CanBackend::connect(
        CanBackendConfig::new("knee", node_id()),
        FrameProfile::two_mass(),
        host,
    )
    .unwrap();
    let u: Vec<_> = (0..5)
        .map(|k| SVector::from([0.3 * k as f64 - 0.7]))
        .collect();
    let x: Vec<_> = (0..6)
        .map(|k| SVector::from([1.1 * k as f64, -20.0 + k as f64, 0.01 * k as f64, 0.3]))
        .collect();
    let k: Vec<_> = (0..5)
        .map(|k| SMatrix::<f64, 1, 4>::from_row_slice(&[-3.0 - k as f64, -0.07, -150.0, -2.5]))
        .collect();
    let sent: Policy<4, 1, 8> = Policy::from_slices(0.0123, 1e-3, 77, &u, &x, &k).unwrap();
    can.send_policy(&sent).unwrap();
    drop(can);
    let node = handle.join().unwrap();
    let got = node.law().policy().expect("the publication was applied");
    assert_eq!(got.sequence(), 77);
    assert_eq!(got.len(), 2); // 3 knots: 2 knots and the terminal state
    assert!((got.start_time() - 0.0123).abs() <= 0.5e-6);
    assert!((got.knot_period() - 1e-3).abs() <= 0.5e-6);
    let close = |a: f64, b: f64| (a - b).abs() <= 6e-8 * b.abs().max(1e-30);
    for i in 0..2 {
        assert!(close(got.feedforward()[i][0], sent.feedforward()[i][0]));
        for j in 0..4 {
            assert!(close(got.states()[i][j], sent.states()[i][j]));
            assert!(close(got.gains()[i][(0, j)], sent.gains()[i][(0, j)]));
        }
    }
    for j in 0..4 {
        assert!(close(got.terminal_state()[j], sent.states()[2][j]));
    }
}

#[test]
fn host_silence_trips_the_watchdog_within_two_policy_periods() {
    let mut node = board();
    enable(&mut node, 2000); // 2 ms: two periods of a 1 kHz MPC
                             // One publication of 8 knots (7 ms of policy): without the watchdog the board would track
                             // for 7 ms.
    let knots: Vec<_> = (0..8).map(|i| knot(1, i, 8)).collect();
    publish(&mut node, &knots);
    let arrived = node.time();
    let mut states = Vec::new();
    let mut faults = Vec::new();
    for _ in 0..30 {
        node.step(|f| match decode(&f).unwrap().1 {
            Message::State(s) => states.push(s),
            Message::Fault(f) => faults.push(f),
            _ => {}
        })
        .unwrap();
    }
    let tripped = states
        .iter()
        .position(|s| s.status.watchdog)
        .expect("the watchdog fired");
    let trip_time = states[tripped].time_us as f64 * 1e-6;
    assert!(
        trip_time - arrived <= 2e-3 + 1e-9,
        "after {} s",
        trip_time - arrived
    );
    assert!(trip_time - arrived >= 2e-3 - 2e-4 - 1e-9);
    assert!(states[..tripped]
        .iter()
        .all(|s| s.status.mode == ModeCode::Tracking && !s.status.safe_mode()));
    assert!(states[tripped..]
        .iter()
        .all(|s| s.status.safe_mode() && s.status.mode == ModeCode::NoPolicy && s.current_ma == 0));
    assert_eq!(faults.len(), 1);
    assert_eq!(faults[0].code, FaultCode::Watchdog);
    assert_eq!(node.counters().watchdog_trips, 1);
    // A new publication resumes tracking.
    let knots: Vec<_> = (0..3)
        .map(|i| KnotFrame {
            start_time_us: 6000,
            ..knot(2, i, 3)
        })
        .collect();
    publish(&mut node, &knots);
    let mut resumed = None;
    node.step(|f| {
        if let Ok((_, Message::State(s))) = decode(&f) {
            resumed = Some(s);
        }
    })
    .unwrap();
    let s = resumed.unwrap();
    assert!(
        !s.status.watchdog && s.status.mode == ModeCode::Tracking,
        "{s:?}"
    );
}

/// The board's side of a link that goes silent (sends nothing more) once the board's clock
/// passes `until_us`, while the board keeps running.
struct SilentAfter<T> {
    inner: T,
    until_us: u32,
    silent: bool,
}

impl<T: Transport> Transport for SilentAfter<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), sinew_can::TransportError> {
        if let Ok((_, Message::State(s))) = decode(frame) {
            self.silent |= s.time_us > self.until_us;
        }
        if self.silent {
            return Ok(());
        }
        self.inner.send(frame)
    }
    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, sinew_can::TransportError> {
        self.inner.receive(timeout)
    }
}

#[test]
fn a_silent_board_stops_the_executor_with_an_error_naming_the_actuator() {
    let (host, board_end) = InProcess::pair();
    let board = spawn_board(SilentAfter {
        inner: board_end,
        until_us: 50_000,
        silent: false,
    });
    let run = over_can(host, "left-knee", 0.2);
    let err = run.result.expect_err("the board went silent at 50 ms");
    match &err {
        ExecutorError::Backend(BackendError::Lost { name, time }) => {
            assert_eq!(name, "left-knee");
            assert!((*time - 0.0502).abs() < 1e-6, "lost at {time} s");
        }
        other => panic!("expected a lost actuator, got {other:?}"),
    }
    assert!(err.to_string().contains("left-knee"), "{err}");
    board.join().unwrap();
}

#[test]
fn the_board_estimate_is_the_boards_state_frame() {
    let sample = sinew_can::BoardSample {
        time: 0.1,
        state: SVector::from([1.0, 2.0, 0.01, 0.02]),
        slots: [1.0, 0.01, 2.0, 0.02],
        input: 0.5,
        status: sinew_can::protocol::Status {
            mode: ModeCode::Tracking,
            enabled: true,
            watchdog: false,
            fault: false,
            clamped: false,
        },
    };
    let x = BoardEstimate.update(&sample, &SVector::zeros());
    assert_eq!(x, SVector::from([1.0, 2.0, 0.01, 0.02]));
}
