//! The board against the wall clock over UDP loopback: when the host stops sending, the board's
//! watchdog enters safe mode within two policy periods (of board time) and says so in its
//! state frames; and the board's feedback tick allocates nothing.

mod common;

use std::time::Duration;

use nalgebra::SVector;
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::{
    encode, ControlCommand, ControlFrame, KnotFrame, Message, ModeCode, NodeId,
};
use sinew_can::{BoardEstimate, CanBackend, CanBackendConfig, Clock, UdpTransport};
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

#[test]
fn a_silent_host_trips_the_realtime_boards_watchdog_within_two_policy_periods() {
    let mut link = UdpTransport::listen("127.0.0.1:0").unwrap();
    let addr = link.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let mut node = board();
        node.run_realtime(
            &mut link,
            Some(Duration::from_millis(400)),
            Duration::from_secs(5),
        )
        .unwrap();
        node.counters()
    });
    let config = CanBackendConfig {
        clock: Clock::FreeRunning,
        knots: 8,
        ..CanBackendConfig::new("hip", NodeId::new(1).unwrap())
    };
    let mut can = CanBackend::connect(
        config,
        FrameProfile::two_mass(),
        UdpTransport::connect(&addr).unwrap(),
    )
    .unwrap();
    // A policy of 7 ms from now; then silence.
    let now = can.time();
    let u = [SVector::from([0.1]); 8];
    let x = [SVector::zeros(); 8];
    let k = [nalgebra::SMatrix::<f64, 1, 4>::zeros(); 8];
    let policy: Policy<4, 1, 8> = Policy::from_slices(now, 1e-3, 1, &u, &x, &k).unwrap();
    can.send_policy(&policy).unwrap();
    // Follow the board's state frames for 20 ms of board time.
    let mut tracking_since = None;
    let mut tripped_at = None;
    let mut t = now;
    while t < now + 20e-3 {
        t += 2e-4;
        can.advance_to(t).unwrap();
        let s = can.read().unwrap();
        if s.status.mode == ModeCode::Tracking && tracking_since.is_none() {
            tracking_since = Some(s.time);
        }
        if s.status.watchdog && tripped_at.is_none() {
            tripped_at = Some(s.time);
            assert!(s.status.safe_mode() && s.input == 0.0, "{s:?}");
        }
    }
    let (applied, tripped) = (
        tracking_since.expect("the policy was tracked"),
        tripped_at.expect("the watchdog fired"),
    );
    // Tripped 2 ms after it was applied. The exact bound (to the tick) is asserted in simulated
    // time (link.rs); on the wall clock of a shared 2-core machine the board's thread can be
    // descheduled for a few ms, so the upper bound here allows scheduling slack.
    assert!(
        tripped - applied <= 2e-3 + 2e-4 + 8e-3,
        "{} s",
        tripped - applied
    );
    assert!(
        tripped - applied >= 2e-3 - 2e-4 - 1e-9,
        "{} s",
        tripped - applied
    );
    assert_eq!(
        can.last_fault().map(|f| f.code),
        Some(sinew_can::protocol::FaultCode::Watchdog)
    );
    drop(can);
    let counters = handle.join().unwrap();
    assert_eq!((counters.applied, counters.watchdog_trips), (1, 1));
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
