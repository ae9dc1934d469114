//! The candump log format of can-utils (`candump -L`), which `canplayer`, `cantools` and
//! Wireshark read: one frame per line, `(seconds.micros) iface ID##F DATA` for CAN FD, where
//! ID is three hex digits, F the flags nibble (1 = bit-rate switch) and DATA the payload in hex.
//!
//! ```
//! use sinew_can::candump::{format_line, parse_line};
//! use sinew_can::protocol::Frame;
//!
//! let frame = Frame::new(0x183, &[0xDE, 0xAD, 0xBE, 0xEF]).unwrap();
//! let line = format_line(1.25, "can0", &frame);
//! assert_eq!(line, "(1.250000) can0 183##1DEADBEEF");
//! assert_eq!(parse_line(&line).unwrap(), (1.25, "can0".to_string(), frame));
//! ```

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::TransportError;
use crate::protocol::Frame;

/// Why a candump line could not be read. Names the line's content.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum LogError {
    /// The line is not `(time) iface ID##FDATA`.
    #[error("not a candump CAN FD line: `{line}` ({reason})")]
    BadLine {
        /// The line.
        line: String,
        /// What is wrong.
        reason: &'static str,
    },
}

/// One log line for `frame` at `time_s` (s) on `iface`.
pub fn format_line(time_s: f64, iface: &str, frame: &Frame) -> String {
    let mut line = format!("({time_s:.6}) {iface} {:03X}##1", frame.id());
    for byte in frame.data() {
        line.push_str(&format!("{byte:02X}"));
    }
    line
}

/// Reads a line written by [`format_line`] (or by candump for an 11-bit CAN FD frame):
/// (time (s), interface, frame).
pub fn parse_line(line: &str) -> Result<(f64, String, Frame), LogError> {
    let bad = |reason| LogError::BadLine {
        line: line.to_string(),
        reason,
    };
    let mut parts = line.split_whitespace();
    let time = parts
        .next()
        .and_then(|t| t.strip_prefix('(')?.strip_suffix(')')?.parse::<f64>().ok())
        .ok_or_else(|| bad("no (time)"))?;
    let iface = parts.next().ok_or_else(|| bad("no interface"))?;
    let body = parts.next().ok_or_else(|| bad("no frame"))?;
    let (id, rest) = body
        .split_once("##")
        .ok_or_else(|| bad("not a CAN FD frame (no ##)"))?;
    let id = u32::from_str_radix(id, 16).map_err(|_| bad("identifier is not hex"))?;
    let hex = rest.get(1..).ok_or_else(|| bad("no flags nibble"))?;
    if hex.len() % 2 != 0 {
        return Err(bad("odd number of hex digits"));
    }
    let data = (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16))
        .collect::<Result<Vec<u8>, _>>()
        .map_err(|_| bad("payload is not hex"))?;
    let frame = Frame::new(id, &data).map_err(|_| bad("identifier or length out of range"))?;
    Ok((time, iface.to_string(), frame))
}

/// Writes frames to a candump log file, stamped with the wall clock.
pub struct CandumpWriter {
    out: BufWriter<File>,
    path: PathBuf,
    iface: String,
}

impl CandumpWriter {
    /// Creates (truncates) the log at `path`; lines name the interface `iface`.
    pub fn create(path: &Path, iface: &str) -> Result<Self, TransportError> {
        let file = File::create(path).map_err(|source| TransportError::Io {
            what: format!("creating candump log {}", path.display()),
            source,
        })?;
        Ok(Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            iface: iface.to_string(),
        })
    }

    /// Logs `frame` at `time_s` (s).
    pub fn write(&mut self, time_s: f64, frame: &Frame) -> Result<(), TransportError> {
        writeln!(self.out, "{}", format_line(time_s, &self.iface, frame)).map_err(|source| {
            TransportError::Io {
                what: format!("writing candump log {}", self.path.display()),
                source,
            }
        })
    }

    /// Logs `frame` now (seconds since the Unix epoch).
    pub fn write_now(&mut self, frame: &Frame) -> Result<(), TransportError> {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        self.write(now, frame)
    }

    /// Flushes the buffered lines to the file.
    pub fn flush(&mut self) -> Result<(), TransportError> {
        self.out.flush().map_err(|source| TransportError::Io {
            what: format!("flushing candump log {}", self.path.display()),
            source,
        })
    }
}

impl Drop for CandumpWriter {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}
