//! Writes MIT frames for motor 1 on an AK80-9 with the values Sinew's decoder reads from them,
//! one JSON object a line (`{"id", "data" (hex), "signals"}`), for a check with cantools and
//! `can/mit_ak80-9.dbc` (`can/scripts/cantools_check_mit.sh`): commands across the ranges
//! (ends and out-of-range values included) and replies.
//!
//!     cargo run -p sinew-can --example record_mit_frames -- OUT.jsonl

use std::io::Write;
use std::process::ExitCode;

use sinew_can::mit::{
    decode_command, decode_reply, encode_command, encode_reply, model, Command, MitDecodeError,
    MitMessage, ModelTableError, Reply,
};

/// Why the frames could not be recorded.
#[derive(Debug, thiserror::Error)]
enum RecordError {
    /// No output path on the command line.
    #[error("usage: record_mit_frames OUT.jsonl")]
    Usage,
    /// The AK80-9 is missing from the shipped motor table.
    #[error(transparent)]
    Model(#[from] ModelTableError),
    /// A frame just encoded did not decode.
    #[error("decoding an encoded frame: {0}")]
    Decode(#[from] MitDecodeError),
    /// The output file could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The output path.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("record_mit_frames: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), RecordError> {
    let path = std::env::args().nth(1).ok_or(RecordError::Usage)?;
    let write = |source| RecordError::Write {
        path: path.clone(),
        source,
    };
    let limits = model("AK80-9")?.limits;
    let file = std::fs::File::create(&path).map_err(write)?;
    let mut out = std::io::BufWriter::new(file);
    let hex = |b: &[u8]| b.iter().map(|b| format!("{b:02X}")).collect::<String>();
    let mut frames = 0;
    for k in 0..64 {
        let s = k as f32 / 63.0; // 0 … 1 across every range, then past both ends
        let across = |lo: f32, hi: f32| lo - 0.1 * (hi - lo) + 1.2 * s * (hi - lo);
        let command = Command {
            position: across(-12.5, 12.5),
            velocity: across(50.0, -50.0),
            kp: across(0.0, 500.0),
            kd: across(5.0, 0.0),
            torque: across(-18.0, 18.0),
        };
        let (bytes, _) = encode_command(&limits, &command);
        if let MitMessage::Command(c) = decode_command(&limits, &bytes)? {
            writeln!(
                out,
                r#"{{"id": 1, "data": "{}", "signals": {{"p_des": {}, "v_des": {}, "kp": {}, "kd": {}, "t_ff": {}}}}}"#,
                hex(&bytes),
                c.position,
                c.velocity,
                c.kp,
                c.kd,
                c.torque
            )
            .map_err(write)?;
            frames += 1;
        }
        let reply = Reply {
            motor_id: 1,
            position: command.velocity / 4.0,
            velocity: command.position * 4.0,
            torque: -command.torque,
        };
        let (bytes, _) = encode_reply(&limits, &reply);
        let r = decode_reply(&limits, &bytes)?;
        writeln!(
            out,
            r#"{{"id": 0, "data": "{}", "signals": {{"motor_id": {}, "p": {}, "v": {}, "t": {}}}}}"#,
            hex(&bytes),
            r.motor_id,
            r.position,
            r.velocity,
            r.torque
        )
        .map_err(write)?;
        frames += 1;
    }
    out.flush().map_err(write)?;
    println!("wrote {frames} frames to {path}");
    Ok(())
}
