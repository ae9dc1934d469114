//! The board against the wall clock over UDP loopback: when the host stops sending, the board's
//! watchdog enters safe mode within two policy periods (of board time, read from every frame
//! the board sent) and says so in its state frames, while its clock never runs ahead of the
//! wall clock; and the board's feedback tick allocates nothing.

mod common;

use std::time::{Duration, Instant};

use nalgebra::SVector;
use sinew_can::node::NodeConfig;
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::{
    decode, encode, seconds, ControlCommand, ControlFrame, FaultCode, Frame, KnotFrame, Message,
    ModeCode, NodeId,
};
use sinew_can::{
    BoardEstimate, CanBackend, CanBackendConfig, Clock, Transport, TransportError, UdpTransport,
};
use sinew_executor::{Backend, Executor, ExecutorConfig, Policy};

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

use common::board;

#[test]
fn the_realtime_executor_drives_a_realtime_board_over_udp() {
    let mut link = UdpTransport::listen("127.0.0.1:0").unwrap();
    let addr = link.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let mut node = board();
        node.run_realtime(
            &mut link,
            Some(Duration::from_secs(5)),
            Duration::from_millis(300),
        )
        .unwrap();
        node.counters()
    });
    let config = CanBackendConfig {
        clock: Clock::FreeRunning,
        ..CanBackendConfig::new("hip", NodeId::new(1).unwrap())
    };
    let can = CanBackend::connect(
        config,
        FrameProfile::two_mass(),
        UdpTransport::connect(&addr).unwrap(),
    )
    .unwrap();
    let mut ex: Executor<_, _, _, { common::HORIZON }, BoardEstimate, 4, 1> = Executor::new(
        common::mpc(),
        common::law(),
        BoardEstimate,
        can,
        ExecutorConfig::default(),
    )
    .unwrap();
    let mut ticks = 0;
    // A debug-build MPC misses its 1 ms deadlines: the point is the plumbing, not tracking.
    let stats = ex.run_realtime(0.1, |_, _| ticks += 1).unwrap();
    assert_eq!(ticks, 500);
    assert!(stats.policies_applied >= 1, "{stats:?}");
    drop(ex);
    let counters = handle.join().unwrap();
    assert!(
        counters.applied >= 1 && counters.malformed == 0,
        "{counters:?}"
    );
}

/// The board's end of the link: every frame the board sends, with the wall time it was sent.
struct Recorded<T> {
    inner: T,
    sent: Vec<(Instant, Frame)>,
}

impl<T: Transport> Transport for Recorded<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        self.sent.push((Instant::now(), *frame));
        self.inner.send(frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        self.inner.receive(timeout)
    }
}

#[test]
fn a_silent_host_trips_the_realtime_boards_watchdog_within_two_policy_periods() {
    let link = UdpTransport::listen("127.0.0.1:0").unwrap();
    let addr = link.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let mut node = board();
        let mut link = Recorded {
            inner: link,
            sent: Vec::with_capacity(4096),
        };
        let started = Instant::now();
        node.run_realtime(
            &mut link,
            Some(Duration::from_millis(400)),
            Duration::from_secs(5),
        )
        .unwrap();
        (node.counters(), started, link.sent)
    });
    let config = CanBackendConfig {
        clock: Clock::FreeRunning,
        knots: 8,
        // Only how long a lost board takes to report: a loaded machine may stall either side.
        timeout: Duration::from_secs(2),
        ..CanBackendConfig::new("hip", NodeId::new(1).unwrap())
    };
    let watchdog = config.watchdog_s;
    let mut can = CanBackend::connect(
        config,
        FrameProfile::two_mass(),
        UdpTransport::connect(&addr).unwrap(),
    )
    .unwrap();
    // A policy from the board's newest time, 8 knots of 10 ms (70 ms, so it cannot run out
    // before the watchdog, however late it arrives); then silence.
    let now = can.read().unwrap().time;
    let u = [SVector::from([0.1]); 8];
    let x = [SVector::zeros(); 8];
    let k = [nalgebra::SMatrix::<f64, 1, 4>::zeros(); 8];
    let policy: Policy<4, 1, 8> = Policy::from_slices(now, 10e-3, 1, &u, &x, &k).unwrap();
    can.send_policy(&policy).unwrap();
    // The host sees the trip in the state frames, whenever it gets to read them: once a
    // heartbeat counts the policy applied, a state with the watchdog flag is the trip that
    // followed it (the flag clears when a policy is applied; with more than 2 ms between
    // enabling and the policy's arrival the watchdog also trips once before it).
    let mut t = now;
    let seen = loop {
        t += 2e-4;
        can.advance_to(t).unwrap();
        let s = can.read().unwrap();
        if s.status.watchdog && can.board_counters().is_some_and(|h| h.applied == 1) {
            break s;
        }
        assert!(t < now + 0.35, "no watchdog in 350 ms of board time");
    };
    assert!(seen.status.safe_mode() && seen.input == 0.0, "{seen:?}");
    assert_eq!(can.last_fault().map(|f| f.code), Some(FaultCode::Watchdog));
    drop(can);
    let (counters, started, sent) = handle.join().unwrap();

    // The timing, from every frame the board sent, on its own clock (a tick every `period`
    // whatever the scheduler did), which the wall clock cannot blur.
    let period = 1.0 / NodeConfig::new(NodeId::new(1).unwrap()).feedback_rate_hz;
    let mut states = Vec::new();
    let mut faults = Vec::new();
    for (at, frame) in &sent {
        match decode(frame).unwrap().1 {
            Message::State(s) => states.push((*at, s)),
            Message::Fault(f) => faults.push(f),
            _ => {}
        }
    }
    assert_eq!(counters.applied, 1);
    assert!(
        faults.iter().all(|f| f.code == FaultCode::Watchdog)
            && faults.len() == counters.watchdog_trips as usize,
        "{faults:?}, {counters:?}"
    );
    // The policy is held from the first state frame carrying its sequence.
    let applied = states
        .iter()
        .position(|(_, s)| s.sequence == 1)
        .expect("the board held the policy");
    let tripped = applied
        + states[applied..]
            .iter()
            .position(|(_, s)| s.status.watchdog)
            .expect("the board reported the trip");
    let (t_applied, t_tripped) = (
        seconds(states[applied].1.time_us),
        seconds(states[tripped].1.time_us),
    );
    // One trip after the policy, its fault frame stamped with the trip's tick.
    let after: Vec<_> = faults
        .iter()
        .filter(|f| seconds(f.time_us) >= t_applied)
        .collect();
    assert!(
        after.len() == 1 && after[0].time_us == states[tripped].1.time_us,
        "{after:?}"
    );
    // Tracked until the watchdog, tripped the tick it ran out: 2 ms, to the tick.
    assert!(
        states[applied..tripped]
            .iter()
            .all(|(_, s)| s.status.mode == ModeCode::Tracking && s.sequence == 1),
        "{:?}",
        &states[applied..tripped]
    );
    assert!(
        (watchdog - 1e-9..=watchdog + period + 1e-9).contains(&(t_tripped - t_applied)),
        "tripped {} s after the policy was applied",
        t_tripped - t_applied
    );
    // From the trip on, the safe command: no policy, zero current.
    assert!(
        states[tripped..]
            .iter()
            .all(|(_, s)| s.status.watchdog && s.status.safe_mode() && s.current_ma == 0),
        "{:?}",
        &states[tripped..(tripped + 3).min(states.len())]
    );
    // The board's clock follows the wall clock: it never runs ahead of it (a tick waits for
    // its time; a late one only runs late).
    let mut latest = 0.0_f64;
    for (at, s) in &states {
        let wall = at.duration_since(started).as_secs_f64();
        let board = seconds(s.time_us);
        assert!(wall >= board - 1e-6, "tick at {board} s sent at {wall} s");
        latest = latest.max(wall - board);
    }
    println!(
        "watchdog: tripped {:.1} ms after the policy (board clock); latest tick sent {:.2} ms late",
        1e3 * (t_tripped - t_applied),
        1e3 * latest
    );
}

#[test]
fn the_boards_feedback_tick_allocates_nothing() {
    let mut node = board();
    let id = NodeId::new(1).unwrap();
    node.handle(&encode(
        id,
        &Message::Control(ControlFrame {
            command: ControlCommand::Enable,
            watchdog_us: 0,
        }),
    ));
    let knots: Vec<_> = (0..3)
        .map(|index| {
            encode(
                id,
                &Message::Knot(KnotFrame {
                    sequence: 1,
                    start_time_us: 0,
                    knot_period_us: 1000,
                    index,
                    count: 3,
                    feedforward: 0.2,
                    state: [0.0; 4],
                    gain: [-1.0, -0.01, 0.0, 0.0],
                }),
            )
        })
        .collect();
    let mut sent = 0usize;
    let (allocations, ()) = sinew_testing::allocations_during(|| {
        for frame in &knots {
            node.handle(frame);
        }
        for _ in 0..20 {
            node.step(|_| sent += 1).unwrap();
        }
    });
    assert_eq!(allocations, 0);
    assert!(sent >= 20);
    assert_eq!(node.counters().applied, 1);
}
