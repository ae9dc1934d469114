//! The MIT frames against the published packing: golden bytes worked out by hand from the
//! firmware's formula raw = trunc((x − x_min)·(2^bits − 1)/(x_max − x_min)) and bit layout
//! (docs/mit_protocol.md), an independent bit-level reference packer, round trips at the range
//! ends, saturation, the mode frames and the decoder's promises on arbitrary bytes.

use proptest::prelude::*;
use sinew_can::mit::{
    check_decoder, decode_command, decode_reply, encode_command, encode_reply, model, models,
    models_from_str, Command, Limits, MitDecodeError, MitMessage, ModelTableError, Reply,
    ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, SET_ZERO,
};

/// The AK80-9's ranges: p ±12.5 rad, v ±50 rad/s, kp 0–500 N·m/rad, kd 0–5 N·m·s/rad,
/// τ ±18 N·m.
fn ak80_9() -> Limits {
    model("AK80-9").unwrap().limits
}

#[test]
fn golden_command_frame() {
    // p = 1 rad:      (1 + 12.5)·65535/25 = 35388.9  → 35388 = 0x8A3C
    // v = −2 rad/s:   (−2 + 50)·4095/100  = 1965.6   → 1965  = 0x7AD
    // kp = 20:        20·4095/500         = 163.8    → 163   = 0x0A3
    // kd = 0.5:       0.5·4095/5          = 409.5    → 409   = 0x199
    // τ = 1.5 N·m:    (1.5 + 18)·4095/36  = 2218.125 → 2218  = 0x8AA
    // bytes: 8A 3C | 7A | D·0 | A3 | 19 | 9·8 | AA
    let command = Command {
        position: 1.0,
        velocity: -2.0,
        kp: 20.0,
        kd: 0.5,
        torque: 1.5,
    };
    let (bytes, saturation) = encode_command(&ak80_9(), &command);
    assert_eq!(bytes, [0x8A, 0x3C, 0x7A, 0xD0, 0xA3, 0x19, 0x98, 0xAA]);
    assert!(!saturation.any());
}

#[test]
fn golden_command_at_the_range_ends() {
    // p = 12.5 → 0xFFFF, v = −50 → 0x000, kp = 500 → 0xFFF, kd = 0 → 0x000, τ = 18 → 0xFFF.
    let command = Command {
        position: 12.5,
        velocity: -50.0,
        kp: 500.0,
        kd: 0.0,
        torque: 18.0,
    };
    let (bytes, saturation) = encode_command(&ak80_9(), &command);
    assert_eq!(bytes, [0xFF, 0xFF, 0x00, 0x0F, 0xFF, 0x00, 0x0F, 0xFF]);
    assert!(!saturation.any());
    let MitMessage::Command(back) = decode_command(&ak80_9(), &bytes).unwrap() else {
        panic!("a command")
    };
    assert_eq!(back, command, "the range ends are exact");
}

#[test]
fn golden_reply_frame() {
    // id 1; p = −1 rad: 11.5·65535/25 = 30146.1 → 0x75C2; v = 3 rad/s: 53·4095/100 = 2170.35
    // → 0x87A; τ = −2 N·m: 16·4095/36 = 1820 → 0x71C. Bytes: 01 75 C2 87 A·7 1C.
    let reply = Reply {
        motor_id: 1,
        position: -1.0,
        velocity: 3.0,
        torque: -2.0,
    };
    let (bytes, saturation) = encode_reply(&ak80_9(), &reply);
    assert_eq!(bytes, [0x01, 0x75, 0xC2, 0x87, 0xA7, 0x1C]);
    assert!(!saturation.any());
    let back = decode_reply(&ak80_9(), &bytes).unwrap();
    assert_eq!(back.motor_id, 1);
    assert!(
        (back.torque - -2.0).abs() < 1e-5,
        "1820 is exact: {}",
        back.torque
    );
}

#[test]
fn out_of_range_values_saturate_and_are_flagged() {
    let limits = ak80_9();
    let command = Command {
        position: 100.0,
        velocity: f32::NAN,
        kp: -3.0,
        kd: 2.0,
        torque: -1000.0,
    };
    let (bytes, s) = encode_command(&limits, &command);
    assert!(s.position && s.velocity && s.kp && !s.kd && s.torque);
    let MitMessage::Command(back) = decode_command(&limits, &bytes).unwrap() else {
        panic!("a command")
    };
    assert_eq!(back.position, 12.5);
    assert_eq!(back.velocity, -50.0, "NaN goes to the bottom of the range");
    assert_eq!(back.kp, 0.0);
    assert_eq!(back.torque, -18.0);
    let (_, s) = encode_reply(
        &limits,
        &Reply {
            motor_id: 3,
            position: -13.0,
            velocity: 0.0,
            torque: 19.0,
        },
    );
    assert!(s.position && !s.velocity && s.torque);
}

#[test]
fn mode_frames_win_over_commands_and_lengths_are_checked() {
    let limits = ak80_9();
    assert_eq!(
        decode_command(&limits, &ENTER_MOTOR_MODE),
        Ok(MitMessage::EnterMotorMode)
    );
    assert_eq!(
        decode_command(&limits, &EXIT_MOTOR_MODE),
        Ok(MitMessage::ExitMotorMode)
    );
    assert_eq!(decode_command(&limits, &SET_ZERO), Ok(MitMessage::SetZero));
    assert_eq!(
        ENTER_MOTOR_MODE,
        [0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC]
    );
    // FF … FB is an ordinary command (all fields at their top).
    let top = [0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFB];
    assert!(matches!(
        decode_command(&limits, &top),
        Ok(MitMessage::Command(_))
    ));
    assert_eq!(
        decode_command(&limits, &[0; 7]),
        Err(MitDecodeError::Length {
            expected: 8,
            got: 7
        })
    );
    assert_eq!(
        decode_reply(&limits, &[0; 8]),
        Err(MitDecodeError::Length {
            expected: 6,
            got: 8
        })
    );
}

#[test]
fn shipped_table_loads_and_bad_tables_name_the_model() {
    let all = models();
    for name in ["AK10-9", "AK60-6", "AK70-10", "AK80-6", "AK80-9", "AK80-64"] {
        let m = all.iter().find(|m| m.name == name).expect(name);
        assert!(m.source.contains("CubeMars"), "{name}: {}", m.source);
        assert_eq!(m.limits.position.bits, 16);
    }
    assert_eq!(model("AK80-64").unwrap().limits.torque.max, 144.0);
    let bad = r#"
[models.X1]
source = "test"
position = [-1.0, 1.0]
velocity = [-1.0, 1.0]
kp = [5.0, 5.0]
kd = [0.0, 1.0]
torque = [-1.0, 1.0]
"#;
    let err = models_from_str(bad, "bad.toml").unwrap_err();
    assert!(matches!(err, ModelTableError::Range { .. }));
    let text = err.to_string();
    assert!(
        text.contains("bad.toml") && text.contains("X1") && text.contains("kp"),
        "{text}"
    );
    let typo = bad.replace("kd =", "kdd =");
    let text = models_from_str(&typo, "typo.toml").unwrap_err().to_string();
    assert!(text.contains("typo.toml") && text.contains("kdd"), "{text}");
}

/// An independent reference: the firmware formula in double precision and the fields
/// assembled as one 64-bit big-endian word.
fn reference_command(limits: &Limits, c: &Command) -> [u8; 8] {
    let raw = |r: sinew_can::mit::Range, x: f32| {
        let x = (x as f64).clamp(r.min as f64, r.max as f64);
        let full = ((1u64 << r.bits) - 1) as f64;
        ((x - r.min as f64) * full / (r.max as f64 - r.min as f64)) as u64
    };
    let word = raw(limits.position, c.position) << 48
        | raw(limits.velocity, c.velocity) << 36
        | raw(limits.kp, c.kp) << 24
        | raw(limits.kd, c.kd) << 12
        | raw(limits.torque, c.torque);
    word.to_be_bytes()
}

fn fields(bytes: [u8; 8]) -> [u64; 5] {
    let w = u64::from_be_bytes(bytes);
    [
        w >> 48,
        (w >> 36) & 0xFFF,
        (w >> 24) & 0xFFF,
        (w >> 12) & 0xFFF,
        w & 0xFFF,
    ]
}

fn command_in(limits: Limits) -> impl Strategy<Value = Command> {
    let r = |r: sinew_can::mit::Range| r.min..=r.max;
    (
        r(limits.position),
        r(limits.velocity),
        r(limits.kp),
        r(limits.kd),
        r(limits.torque),
    )
        .prop_map(|(position, velocity, kp, kd, torque)| Command {
            position,
            velocity,
            kp,
            kd,
            torque,
        })
}

proptest! {
    #[test]
    fn encoder_agrees_with_the_reference_packer(c in command_in(ak80_9())) {
        let limits = ak80_9();
        let (bytes, s) = encode_command(&limits, &c);
        prop_assert!(!s.any());
        // Single against double precision: a truncation can differ by one count.
        for (a, b) in fields(bytes).iter().zip(fields(reference_command(&limits, &c))) {
            prop_assert!(a.abs_diff(b) <= 1, "{a} vs {b}");
        }
    }

    #[test]
    fn round_trip_is_at_most_one_step_below(c in command_in(ak80_9())) {
        let limits = ak80_9();
        let (bytes, _) = encode_command(&limits, &c);
        let Ok(MitMessage::Command(back)) = decode_command(&limits, &bytes) else {
            // An in-range command can only collide with the three mode patterns at the very
            // top of every field.
            prop_assert!(bytes[..7].iter().all(|b| *b == 0xFF));
            return Ok(());
        };
        for (r, x, y) in [
            (limits.position, c.position, back.position),
            (limits.velocity, c.velocity, back.velocity),
            (limits.kp, c.kp, back.kp),
            (limits.kd, c.kd, back.kd),
            (limits.torque, c.torque, back.torque),
        ] {
            let slack = 1e-6 * (r.max - r.min);
            prop_assert!(y <= x + slack && y >= x - r.step() - slack, "{x} → {y}, step {}", r.step());
        }
    }

    #[test]
    fn decoder_keeps_its_promises_on_arbitrary_bytes(
        bytes in proptest::collection::vec(any::<u8>(), 0..10),
        which in 0usize..7,
    ) {
        let all = models();
        let limits = all[which % all.len()].limits;
        let decoded = check_decoder(&limits, &bytes);
        prop_assert_eq!(decoded, bytes.len() == 8 || bytes.len() == 6);
    }
}

#[test]
fn shipped_dbc_is_the_generated_one() {
    let shipped = include_str!("../mit_ak80-9.dbc");
    let generated = sinew_can::mit::dbc("AK80-9", &ak80_9(), 1, 0);
    assert_eq!(
        shipped, generated,
        "regenerate: cargo run -p sinew-can --example write_mit_dbc > can/mit_ak80-9.dbc"
    );
}
