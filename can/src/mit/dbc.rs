//! The MIT frames of one motor as a DBC database (classic CAN), so that cantools, SavvyCAN or
//! Wireshark decode them with the motor model's scaling. The shipped `can/mit_ak80-9.dbc` is
//! [`dbc`] for motor 1 on an AK80-9 (a test keeps the two equal).
//!
//! DBC has no way to say that `FF … FC/FD/FE` are mode frames: a tool decodes those as a
//! command with every field at its top.

use std::fmt::Write;

use super::{Limits, Range};

/// One big-endian (Motorola) signal: `msb` is the DBC start bit (bit 7 − i of byte b is
/// 8b + 7 − i), `bits` its width.
struct Field {
    name: &'static str,
    msb: u32,
    range: Range,
    unit: &'static str,
}

fn signal(out: &mut String, f: &Field, receiver: &str) {
    let r = f.range;
    let scale = (r.max as f64 - r.min as f64) / r.max_raw() as f64;
    let _ = writeln!(
        out,
        " SG_ {} : {}|{}@0+ ({},{}) [{}|{}] \"{}\" {receiver}",
        f.name, f.msb, r.bits, scale, r.min as f64, r.min as f64, r.max as f64, f.unit
    );
}

/// The DBC text for motor `motor_id` with `limits` (the model named `model` in comments),
/// replying on `master_id`.
///
/// ```
/// use sinew_can::mit::{dbc, model};
///
/// let text = dbc("AK80-9", &model("AK80-9").unwrap().limits, 1, 0);
/// assert!(text.contains("BO_ 1 MitCommand_1: 8 Host"));
/// assert!(text.contains(" SG_ p_des : 7|16@0+ (0.00038147554741741054,-12.5)"));
/// ```
pub fn dbc(model: &str, limits: &Limits, motor_id: u8, master_id: u16) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "VERSION \"sinew-can mit 1\"\n");
    let _ = writeln!(out, "NS_ :\n\tCM_\n\tBA_\n\tBA_DEF_\n\tBA_DEF_DEF_\n");
    let _ = writeln!(out, "BS_:\n");
    let motor = format!("Motor{motor_id}");
    let _ = writeln!(out, "BU_: Host {motor}\n");
    let _ = writeln!(out, "BO_ {motor_id} MitCommand_{motor_id}: 8 Host");
    for f in [
        Field {
            name: "p_des",
            msb: 7,
            range: limits.position,
            unit: "rad",
        },
        Field {
            name: "v_des",
            msb: 23,
            range: limits.velocity,
            unit: "rad/s",
        },
        Field {
            name: "kp",
            msb: 27,
            range: limits.kp,
            unit: "N.m/rad",
        },
        Field {
            name: "kd",
            msb: 47,
            range: limits.kd,
            unit: "N.m.s/rad",
        },
        Field {
            name: "t_ff",
            msb: 51,
            range: limits.torque,
            unit: "N.m",
        },
    ] {
        signal(&mut out, &f, &motor);
    }
    let _ = writeln!(out, "\nBO_ {master_id} MitReply_{motor_id}: 6 {motor}");
    let _ = writeln!(out, " SG_ motor_id : 7|8@0+ (1,0) [0|255] \"\" Host");
    for f in [
        Field {
            name: "p",
            msb: 15,
            range: limits.position,
            unit: "rad",
        },
        Field {
            name: "v",
            msb: 31,
            range: limits.velocity,
            unit: "rad/s",
        },
        Field {
            name: "t",
            msb: 35,
            range: limits.reply_torque(),
            unit: "N.m",
        },
    ] {
        signal(&mut out, &f, "Host");
    }
    let _ = writeln!(
        out,
        "\nCM_ \"MIT mini-cheetah protocol, {model} ranges (can/mit_motors.toml); FF..FF FC/FD/FE on the command id are the enter / exit motor mode and set-zero frames\";"
    );
    let _ = writeln!(out, "BA_DEF_  \"BusType\" STRING ;");
    let _ = writeln!(out, "BA_DEF_DEF_  \"BusType\" \"CAN\";");
    out
}
