//! The frame codec: encode → decode is the identity (the quantisation is in the field types
//! and the documented conversions), arbitrary bytes never panic, every layout matches the
//! shipped DBC file bit for bit, and the bus-load figures reproduce docs/reference.md §7.

use proptest::prelude::*;
use sinew_can::busload::{
    actuator_load, actuators_per_bus, classic_frame_bits, fd_frame_time_s, Traffic,
};
use sinew_can::dbc::{dbc, field_values, message, signal_value, MESSAGES};
use sinew_can::protocol::*;

fn finite() -> impl Strategy<Value = f32> {
    prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO
}

fn node() -> impl Strategy<Value = NodeId> {
    (1u8..=127).prop_map(|n| NodeId::new(n).unwrap())
}

fn status() -> impl Strategy<Value = Status> {
    (0u8..4, any::<[bool; 4]>()).prop_map(|(mode, b)| Status {
        mode: [
            ModeCode::Tracking,
            ModeCode::Stale,
            ModeCode::NoPolicy,
            ModeCode::BadInput,
        ][mode as usize],
        enabled: b[0],
        watchdog: b[1],
        fault: b[2],
        clamped: b[3],
    })
}

fn knot() -> impl Strategy<Value = KnotFrame> {
    (
        any::<(u32, u32)>(),
        1u16..,
        (2u8..=MAX_KNOTS as u8).prop_flat_map(|count| (0..count, Just(count))),
        finite(),
        prop::array::uniform4(finite()),
        prop::array::uniform4(finite()),
    )
        .prop_map(
            |((sequence, start_time_us), knot_period_us, (index, count), u, state, gain)| {
                KnotFrame {
                    sequence,
                    start_time_us,
                    knot_period_us,
                    index,
                    count,
                    feedforward: u,
                    state,
                    gain,
                }
            },
        )
}

fn message_strategy() -> impl Strategy<Value = Message> {
    prop_oneof![
        knot().prop_map(Message::Knot),
        (
            any::<u32>(),
            prop::array::uniform4(finite()),
            any::<i16>(),
            status(),
            any::<u8>()
        )
            .prop_map(|(time_us, v, current_ma, status, sequence)| {
                Message::State(StateFrame {
                    time_us,
                    motor_angle: v[0],
                    joint_angle: v[1],
                    motor_velocity: v[2],
                    joint_velocity: v[3],
                    current_ma,
                    status,
                    sequence,
                })
            }),
        (any::<bool>(), any::<u32>()).prop_map(|(on, watchdog_us)| {
            Message::Control(ControlFrame {
                command: if on {
                    ControlCommand::Enable
                } else {
                    ControlCommand::Disable
                },
                watchdog_us,
            })
        }),
        any::<u32>().prop_map(|until_us| Message::Sync(SyncFrame { until_us })),
        (any::<bool>(), any::<u32>()).prop_map(|(w, time_us)| {
            Message::Fault(FaultFrame {
                code: if w {
                    FaultCode::Watchdog
                } else {
                    FaultCode::Plant
                },
                time_us,
            })
        }),
        any::<[u32; 8]>().prop_map(|c| Message::Heartbeat(HeartbeatFrame {
            time_us: c[0],
            received: c[1],
            malformed: c[2],
            bad_values: c[3],
            stale: c[4],
            applied: c[5],
            incomplete: c[6],
            watchdog_trips: c[7],
        })),
    ]
}

proptest! {
    #[test]
    fn encode_then_decode_is_the_identity(node in node(), message in message_strategy()) {
        let frame = encode(node, &message);
        prop_assert_eq!(frame.data().len(), message.function().payload_len());
        prop_assert_eq!(frame.id(), message.function().id(node));
        let decoded = decode(&frame);
        prop_assert_eq!(decoded, Ok((node, message)));
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(bytes in prop::collection::vec(any::<u8>(), 0..80)) {
        // The fuzz target's body: decodes or refuses, and re-encodes what it accepts
        // to the same bytes (asserted inside).
        let _ = decode_arbitrary(&bytes);
    }

    #[test]
    fn corrupted_valid_frames_never_panic_the_decoder(
        node in node(),
        message in message_strategy(),
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
    ) {
        // Near-valid input reaches deep into the decoder, where random bytes rarely get.
        let frame = encode(node, &message);
        let mut bytes = frame.id().to_le_bytes().to_vec();
        bytes.extend_from_slice(frame.data());
        for (at, value) in flips {
            let i = at.index(bytes.len());
            bytes[i] ^= value;
        }
        let _ = decode_arbitrary(&bytes);
    }

    #[test]
    fn times_and_currents_round_to_the_documented_step(seconds_in in 0.0..4294.0f64, amps in -32.7..32.7f64) {
        let us = micros(seconds_in).unwrap();
        prop_assert!((seconds(us) - seconds_in).abs() <= 0.5e-6 + 1e-12);
        let ma = milliamps(amps).unwrap();
        prop_assert!((ma as f64 * 1e-3 - amps).abs() <= 0.5e-3 + 1e-12);
    }

    #[test]
    fn every_dbc_signal_reads_the_encoded_field(node in node(), sent in message_strategy()) {
        let frame = encode(node, &sent);
        let spec = message(frame.id() >> 7).unwrap();
        let fields = field_values(&sent);
        prop_assert_eq!(fields.len(), spec.signals.len());
        for signal in spec.signals {
            let expected = fields.iter().find(|(n, _)| *n == signal.name).unwrap().1;
            let got = signal_value(&frame, signal);
            prop_assert!(
                got == expected || (got - expected).abs() <= 1e-12 * expected.abs(),
                "{}.{}: DBC reads {} for {}", spec.name, signal.name, got, expected
            );
        }
    }
}

#[test]
fn the_shipped_dbc_file_is_the_generated_one() {
    let nodes: Vec<NodeId> = (1..=4).map(|n| NodeId::new(n).unwrap()).collect();
    let shipped = include_str!("../sinew.dbc");
    assert_eq!(
        shipped,
        dbc(&nodes),
        "can/sinew.dbc is out of date: regenerate it with `cargo run -p sinew-can --example write_dbc`"
    );
}

#[test]
fn the_dbc_signals_cover_every_payload_bit_once_at_most() {
    for m in &MESSAGES {
        let mut used = vec![false; 8 * m.function.payload_len()];
        for s in m.signals {
            assert!(
                s.start + s.bits <= used.len(),
                "{}.{} runs past the payload",
                m.name,
                s.name
            );
            for (bit, slot) in used.iter_mut().enumerate().skip(s.start).take(s.bits) {
                assert!(!*slot, "{}.{} overlaps bit {bit}", m.name, s.name);
                *slot = true;
            }
        }
    }
}

#[test]
fn malformed_frames_are_refused_with_the_offending_value() {
    let node = NodeId::new(1).unwrap();
    let knot = KnotFrame {
        sequence: 1,
        start_time_us: 0,
        knot_period_us: 1000,
        index: 0,
        count: 3,
        feedforward: 0.0,
        state: [0.0; 4],
        gain: [0.0; 4],
    };
    let good = encode(node, &Message::Knot(knot));
    // Every knot length but 48.
    for len in FD_LENGTHS.into_iter().filter(|&l| l != 48) {
        let mut data = good.data().to_vec();
        data.resize(len, 0);
        let frame = Frame::new(good.id() as u32, &data).unwrap();
        assert_eq!(
            decode(&frame),
            Err(DecodeError::WrongLength {
                function: Function::Knot,
                len
            })
        );
    }
    // Every float field of the knot, NaN.
    for at in (12..48).step_by(4) {
        let mut data = good.data().to_vec();
        data[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        let err = decode(&Frame::new(good.id() as u32, &data).unwrap()).unwrap_err();
        assert!(
            matches!(err, DecodeError::NonFinite { byte, .. } if byte == at),
            "{err:?}"
        );
    }
    // Unknown function codes and the reserved node 0.
    for code in [0u32, 6, 7, 8, 0xD, 0xF] {
        let frame = Frame::new(code << 7 | 1, &[0; 8]).unwrap();
        assert_eq!(
            decode(&frame),
            Err(DecodeError::UnknownFunction {
                id: (code << 7 | 1) as u16
            })
        );
    }
    assert_eq!(
        decode(&Frame::new(0x200, good.data()).unwrap()),
        Err(DecodeError::ReservedNode { id: 0x200 })
    );
    // Reserved status bits, unknown control command.
    let mut state = vec![0u8; 24];
    state[22] = 0x40;
    assert!(matches!(
        decode(&Frame::new(0x181, &state).unwrap()),
        Err(DecodeError::Reserved { byte: 22, .. })
    ));
    assert!(matches!(
        decode(&Frame::new(0x101, &[7, 0, 0, 0, 0, 0, 0, 0]).unwrap()),
        Err(DecodeError::Reserved { byte: 0, .. })
    ));
    // Frames themselves: 11-bit ids, FD lengths only.
    assert_eq!(
        Frame::new(0x800, &[]),
        Err(FrameError::IdTooLarge { id: 0x800 })
    );
    assert_eq!(
        Frame::new(0x100, &[0; 9]),
        Err(FrameError::BadLength { len: 9 })
    );
    // The messages name what is wrong.
    let text = DecodeError::WrongLength {
        function: Function::State,
        len: 8,
    }
    .to_string();
    assert!(text.contains("State") && text.contains("8 bytes") && text.contains("24"));
}

/// docs/reference.md §7, "Bus budget": the classic rows exactly, the CAN FD rows (marked estimates
/// there) within 6 %.
#[test]
fn frame_times_reproduce_the_reference_bus_budget() {
    assert_eq!(classic_frame_bits(8), (111, 135));
    assert_eq!(classic_frame_bits(6), (95, 115));
    // One MIT command (8 B) plus its reply (6 B): 206–250 µs at 1 Mbit/s.
    let (c, r) = (classic_frame_bits(8), classic_frame_bits(6));
    assert_eq!((c.0 + r.0, c.1 + r.1), (206, 250));
    for (bytes, data_bps, low_us, high_us) in [
        (8, 5e6, 52.0, 56.0),
        (64, 5e6, 143.0, 169.0),
        (64, 2e6, 308.0, 372.0),
    ] {
        let (best, worst) = fd_frame_time_s(bytes, 1e6, data_bps);
        let (best, worst) = (best * 1e6, worst * 1e6);
        assert!(
            (best - low_us).abs() <= 0.06 * low_us && (worst - high_us).abs() <= 0.06 * high_us,
            "{bytes} B at {data_bps} bit/s: {best:.1}–{worst:.1} µs vs {low_us}–{high_us} µs"
        );
    }
}

#[test]
fn bus_load_adds_up_the_frames_of_each_rate() {
    let traffic = Traffic {
        state_hz: 5000.0,
        policy_hz: 1000.0,
        knots: 3,
    };
    let (best, worst) = actuator_load(&traffic, 1e6, 5e6);
    let t = |f: Function| fd_frame_time_s(f.payload_len(), 1e6, 5e6);
    let by_hand = 5000.0 * t(Function::State).0
        + 3000.0 * t(Function::Knot).0
        + 10.0 * t(Function::Heartbeat).0;
    assert!((best - by_hand).abs() < 1e-12);
    assert!(worst > best);
    // A 5 kHz state stream and 1 kHz policies fill most of a 5 Mbit/s bus: one actuator.
    assert_eq!(actuators_per_bus(&traffic, 1e6, 5e6, 0.75), 0);
    assert_eq!(actuators_per_bus(&traffic, 1e6, 5e6, 1.0), 1);
    // State at 1 kHz and policies at 200 Hz: 15–17 % each, four actuators at ≤ 75 %.
    let slow = Traffic {
        state_hz: 1000.0,
        policy_hz: 200.0,
        knots: 3,
    };
    assert_eq!(actuators_per_bus(&slow, 1e6, 5e6, 0.75), 4);
}

#[test]
fn the_docs_show_the_computed_bus_load_table() {
    let docs = include_str!("../README.md");
    assert!(
        docs.contains(&sinew_can::busload::markdown_table()),
        "can/README.md's bus-load table is out of date: paste the one `cargo run -p sinew-can --example write_dbc` prints"
    );
}
