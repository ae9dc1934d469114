//! The MIT mini-cheetah CAN protocol, as the CubeMars AK-series and other quasi-direct-drive
//! actuators speak it: the host sends an impedance command (p_des, v_des, kp, kd, τ_ff), the
//! motor board closes τ = kp·(p_des − p) + kd·(v_des − v) + τ_ff at its own rate and answers
//! every frame with its position, velocity and torque. `no_std`, allocation-free.
//!
//! # Frames (classic CAN, 11-bit identifiers, 1 Mbit/s)
//!
//! | frame | id | bytes | content (big-endian bit fields) |
//! |---|---|---|---|
//! | command | motor id | 8 | p_des 16 bit, v_des 12, kp 12, kd 12, τ_ff 12 |
//! | enter motor mode | motor id | 8 | `FF FF FF FF FF FF FF FC` |
//! | exit motor mode | motor id | 8 | `FF FF FF FF FF FF FF FD` |
//! | set zero | motor id | 8 | `FF FF FF FF FF FF FF FE` (the present position becomes p = 0) |
//! | reply | master id (0) | 6 | motor id 8 bit, p 16, v 12, τ 12 |
//!
//! Command bytes: `[p₁₅..p₈] [p₇..p₀] [v₁₁..v₄] [v₃..v₀ kp₁₁..kp₈] [kp₇..kp₀] [kd₁₁..kd₄]
//! [kd₃..kd₀ τ₁₁..τ₈] [τ₇..τ₀]`; reply bytes: `[id] [p₁₅..p₈] [p₇..p₀] [v₁₁..v₄]
//! [v₃..v₀ τ₁₁..τ₈] [τ₇..τ₀]`. This is the layout of Ben Katz's mini-cheetah motor firmware
//! (`CAN_com.cpp`: `unpack_cmd`, `pack_reply`), which the CubeMars AK manual documents for its
//! "MIT mode" (docs/mit_protocol.md gives the sources).
//!
//! # Packing
//!
//! Each field maps a physical value x in a per-motor range [x_min, x_max] linearly onto an
//! unsigned integer of `bits` bits, with the firmware's single-precision arithmetic:
//! raw = trunc((x − x_min)·(2^bits − 1)/(x_max − x_min)) and back
//! x = raw·(x_max − x_min)/(2^bits − 1) + x_min. The step is (x_max − x_min)/(2^bits − 1) and
//! truncation puts a round trip at most one step below the value. Values outside the range
//! (and NaN) are saturated to the range and flagged ([`Saturation`]): the frame is still valid,
//! as the firmware's host code clamps before packing. The ranges depend on the motor model
//! ([`Limits`]; the shipped table is `can/mit_motors.toml`, read by `sinew_can::mit::models`).
//! The reply's torque uses the symmetric range ±max(|τ_min|, |τ_max|), as the firmware does.
//!
//! ```
//! use sinew_can::mit::{decode_command, encode_command, Command, Limits, MitMessage};
//!
//! let ak80_9 = Limits::symmetric(12.5, 50.0, 500.0, 5.0, 18.0);
//! let hold = Command { position: 0.0, velocity: 0.0, kp: 0.0, kd: 0.0, torque: 0.0 };
//! let (bytes, saturation) = encode_command(&ak80_9, &hold);
//! // 0 rad is mid-range: trunc(12.5·65535/25) = 32767 = 0x7FFF.
//! assert_eq!(bytes, [0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF]);
//! assert!(!saturation.any());
//! let MitMessage::Command(back) = decode_command(&ak80_9, &bytes).unwrap() else { panic!() };
//! assert!((back.position - 0.0).abs() <= ak80_9.position.step());
//! ```

mod codec;

pub use codec::{
    check_decoder, command_fields, decode_command, decode_reply, encode_command, encode_reply,
    reply_fields, Command, Limits, LimitsError, MitDecodeError, MitMessage, Range, Reply,
    Saturation, COMMAND_BITS, COMMAND_LEN, ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, REPLY_LEN, SET_ZERO,
};

#[cfg(feature = "std")]
mod backend;
#[cfg(feature = "std")]
mod dbc;
#[cfg(feature = "std")]
mod models;
#[cfg(feature = "std")]
mod motor;
#[cfg(feature = "std")]
mod node;
#[cfg(feature = "std")]
mod projection;

#[cfg(feature = "std")]
pub use backend::{MitBackend, MitBackendConfig, MitHostCounters, HELD_KNOTS};
#[cfg(feature = "std")]
pub use dbc::dbc;
#[cfg(feature = "std")]
pub use models::{model, models, models_from_str, ModelTableError, MotorModel, SHIPPED_TABLE};
#[cfg(feature = "std")]
pub use motor::{MitMotor, MitMotorConfig, MitMotorError, MotorCounters, MotorMode, SafeCommand};
#[cfg(feature = "std")]
pub use node::{MitNode, MitNodeError, FIRST_FRAME_WAIT};
#[cfg(feature = "std")]
pub use projection::impedance_command;
