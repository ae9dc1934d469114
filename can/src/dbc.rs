//! The protocol as a DBC database, so standard CAN tools (cantools, SavvyCAN, Vector CANdb++,
//! Wireshark) decode the traffic. The shipped file `can/sinew.dbc` is [`dbc`] for nodes 1–4
//! (a test keeps the two equal); [`MESSAGES`] is the signal table it is written from, and
//! [`signal_value`] reads one signal out of a frame the way a DBC tool does.
//!
//! ```
//! use sinew_can::dbc::{dbc, message, signal_value};
//! use sinew_can::protocol::{encode, Message, NodeId, SyncFrame};
//!
//! let node = NodeId::new(1).unwrap();
//! let frame = encode(node, &Message::Sync(SyncFrame { until_us: 1_500 }));
//! let sync = message(frame.id() >> 7).unwrap();
//! assert_eq!(signal_value(&frame, &sync.signals[0]), 1.5e-3); // "until" in s
//! assert!(dbc(&[node]).contains("BO_ 641 Sync_1: 4 Host"));
//! ```

use std::fmt::Write;

use crate::protocol::{Frame, Function, Message, NodeId};

/// How a signal's bits are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Unsigned integer.
    Unsigned,
    /// Two's-complement integer.
    Signed,
    /// IEEE-754 single (32 bits).
    Float,
}

/// One signal: little-endian bits `start`..`start + bits` of the payload, times `scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    /// Name.
    pub name: &'static str,
    /// First bit (Intel numbering: bit i of byte b is 8b + i).
    pub start: usize,
    /// Width (bits).
    pub bits: usize,
    /// Encoding.
    pub kind: Kind,
    /// Physical value per raw unit.
    pub scale: f64,
    /// Physical unit.
    pub unit: &'static str,
    /// Value names (raw value, name), for enumerations.
    pub values: &'static [(u32, &'static str)],
}

/// One message: a function's frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MessageSpec {
    /// The function.
    pub function: Function,
    /// Name (the node id is appended in the DBC).
    pub name: &'static str,
    /// Sent by the board (else by the host).
    pub from_board: bool,
    /// Its signals.
    pub signals: &'static [Signal],
}

const fn sig(
    name: &'static str,
    start: usize,
    bits: usize,
    kind: Kind,
    scale: f64,
    unit: &'static str,
) -> Signal {
    Signal {
        name,
        start,
        bits,
        kind,
        scale,
        unit,
        values: &[],
    }
}

const fn float(name: &'static str, byte: usize, unit: &'static str) -> Signal {
    sig(name, 8 * byte, 32, Kind::Float, 1.0, unit)
}

const fn micros(name: &'static str, byte: usize) -> Signal {
    sig(name, 8 * byte, 32, Kind::Unsigned, 1e-6, "s")
}

const fn count(name: &'static str, byte: usize) -> Signal {
    sig(name, 8 * byte, 32, Kind::Unsigned, 1.0, "")
}

const fn flag(name: &'static str, bit: usize) -> Signal {
    sig(name, bit, 1, Kind::Unsigned, 1.0, "")
}

/// The signal table of every message, in function-code order.
pub const MESSAGES: [MessageSpec; 6] = [
    MessageSpec {
        function: Function::Fault,
        name: "Fault",
        from_board: true,
        signals: &[
            Signal {
                values: &[(1, "Watchdog"), (2, "Plant")],
                ..sig("code", 0, 8, Kind::Unsigned, 1.0, "")
            },
            micros("time", 4),
        ],
    },
    MessageSpec {
        function: Function::Control,
        name: "Control",
        from_board: false,
        signals: &[
            Signal {
                values: &[(0, "Disable"), (1, "Enable")],
                ..sig("command", 0, 8, Kind::Unsigned, 1.0, "")
            },
            micros("watchdog", 4),
        ],
    },
    MessageSpec {
        function: Function::State,
        name: "State",
        from_board: true,
        signals: &[
            micros("time", 0),
            float("motor_angle", 4, "rad"),
            float("joint_angle", 8, "rad"),
            float("motor_velocity", 12, "rad/s"),
            float("joint_velocity", 16, "rad/s"),
            sig("current", 160, 16, Kind::Signed, 1e-3, "A"),
            Signal {
                values: &[
                    (0, "Tracking"),
                    (1, "Stale"),
                    (2, "NoPolicy"),
                    (3, "BadInput"),
                ],
                ..sig("mode", 176, 2, Kind::Unsigned, 1.0, "")
            },
            flag("enabled", 178),
            flag("watchdog", 179),
            flag("fault", 180),
            flag("clamped", 181),
            sig("sequence", 184, 8, Kind::Unsigned, 1.0, ""),
        ],
    },
    MessageSpec {
        function: Function::Knot,
        name: "Knot",
        from_board: false,
        signals: &[
            count("sequence", 0),
            micros("start_time", 4),
            sig("knot_period", 64, 16, Kind::Unsigned, 1e-6, "s"),
            sig("index", 80, 8, Kind::Unsigned, 1.0, ""),
            sig("count", 88, 8, Kind::Unsigned, 1.0, ""),
            float("u_ff", 12, "A"),
            float("x_motor_angle", 16, "rad"),
            float("x_motor_velocity", 20, "rad/s"),
            float("x_joint_angle", 24, "rad"),
            float("x_joint_velocity", 28, "rad/s"),
            float("k_motor_angle", 32, "A/rad"),
            float("k_motor_velocity", 36, "A.s/rad"),
            float("k_joint_angle", 40, "A/rad"),
            float("k_joint_velocity", 44, "A.s/rad"),
        ],
    },
    MessageSpec {
        function: Function::Sync,
        name: "Sync",
        from_board: false,
        signals: &[micros("until", 0)],
    },
    MessageSpec {
        function: Function::Heartbeat,
        name: "Heartbeat",
        from_board: true,
        signals: &[
            micros("time", 0),
            count("received", 4),
            count("malformed", 8),
            count("bad_values", 12),
            count("stale", 16),
            count("applied", 20),
            count("incomplete", 24),
            count("watchdog_trips", 28),
        ],
    },
];

/// The message of a function code.
pub fn message(function_code: u16) -> Option<&'static MessageSpec> {
    MESSAGES.iter().find(|m| m.function as u16 == function_code)
}

/// The physical value of `signal` in `frame` (raw bits × scale), as a DBC tool computes it.
pub fn signal_value(frame: &Frame, signal: &Signal) -> f64 {
    let data = frame.data();
    let mut raw = 0u64;
    for i in 0..signal.bits {
        let bit = signal.start + i;
        raw |= u64::from(data[bit / 8] >> (bit % 8) & 1) << i;
    }
    let value = match signal.kind {
        Kind::Unsigned => raw as f64,
        Kind::Signed => {
            let shift = 64 - signal.bits;
            ((raw << shift) as i64 >> shift) as f64
        }
        Kind::Float => f32::from_bits(raw as u32) as f64,
    };
    value * signal.scale
}

/// The physical values of a message's fields, named as the DBC signals, read from the message
/// struct itself (not from [`MESSAGES`]): what a DBC tool must find in the frame.
pub fn field_values(message: &Message) -> Vec<(&'static str, f64)> {
    let us = |t: u32| t as f64 * 1e-6;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    match message {
        Message::Knot(k) => vec![
            ("sequence", k.sequence as f64),
            ("start_time", us(k.start_time_us)),
            ("knot_period", k.knot_period_us as f64 * 1e-6),
            ("index", k.index as f64),
            ("count", k.count as f64),
            ("u_ff", k.feedforward as f64),
            ("x_motor_angle", k.state[0] as f64),
            ("x_motor_velocity", k.state[1] as f64),
            ("x_joint_angle", k.state[2] as f64),
            ("x_joint_velocity", k.state[3] as f64),
            ("k_motor_angle", k.gain[0] as f64),
            ("k_motor_velocity", k.gain[1] as f64),
            ("k_joint_angle", k.gain[2] as f64),
            ("k_joint_velocity", k.gain[3] as f64),
        ],
        Message::State(s) => vec![
            ("time", us(s.time_us)),
            ("motor_angle", s.motor_angle as f64),
            ("joint_angle", s.joint_angle as f64),
            ("motor_velocity", s.motor_velocity as f64),
            ("joint_velocity", s.joint_velocity as f64),
            ("current", s.current_ma as f64 * 1e-3),
            ("mode", s.status.mode as u8 as f64),
            ("enabled", flag(s.status.enabled)),
            ("watchdog", flag(s.status.watchdog)),
            ("fault", flag(s.status.fault)),
            ("clamped", flag(s.status.clamped)),
            ("sequence", s.sequence as f64),
        ],
        Message::Control(c) => vec![
            ("command", c.command as u8 as f64),
            ("watchdog", us(c.watchdog_us)),
        ],
        Message::Sync(s) => vec![("until", us(s.until_us))],
        Message::Fault(f) => vec![("code", f.code as u8 as f64), ("time", us(f.time_us))],
        Message::Heartbeat(h) => vec![
            ("time", us(h.time_us)),
            ("received", h.received as f64),
            ("malformed", h.malformed as f64),
            ("bad_values", h.bad_values as f64),
            ("stale", h.stale as f64),
            ("applied", h.applied as f64),
            ("incomplete", h.incomplete as f64),
            ("watchdog_trips", h.watchdog_trips as f64),
        ],
    }
}

/// The DBC text for boards `nodes`: one message per function and node (name `Function_n`),
/// CAN FD frames with bit-rate switch.
pub fn dbc(nodes: &[NodeId]) -> String {
    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "VERSION \"sinew-can 1\"\n\nNS_ :\n\tBA_\n\tBA_DEF_\n\tBA_DEF_DEF_\n\tSIG_VALTYPE_\n\tVAL_\n\nBS_:\n");
    let boards: Vec<String> = nodes.iter().map(|n| format!("Board{}", n.get())).collect();
    let _ = writeln!(w, "BU_: Host {}\n", boards.join(" "));
    let mut valtypes = String::new();
    let mut value_tables = String::new();
    let mut formats = String::new();
    for node in nodes {
        for m in &MESSAGES {
            let id = m.function.id(*node);
            let board = format!("Board{}", node.get());
            let (sender, receiver) = if m.from_board {
                (board.as_str(), "Host")
            } else {
                ("Host", board.as_str())
            };
            let _ = writeln!(
                w,
                "BO_ {id} {}_{}: {} {sender}",
                m.name,
                node.get(),
                m.function.payload_len()
            );
            for s in m.signals {
                let sign = if s.kind == Kind::Unsigned { '+' } else { '-' };
                // Shortest decimal of the range, not the binary expansion of ×1e-6.
                let tidy = |v: f64| (v * 1e9).round() / 1e9;
                let (lo, hi) = match s.kind {
                    Kind::Float => (0.0, 0.0),
                    Kind::Unsigned => (0.0, ((1u64 << s.bits) - 1) as f64 * s.scale),
                    Kind::Signed => {
                        let half = (1u64 << (s.bits - 1)) as f64;
                        (-half * s.scale, (half - 1.0) * s.scale)
                    }
                };
                let (lo, hi) = (tidy(lo), tidy(hi));
                let _ = writeln!(
                    w,
                    " SG_ {} : {}|{}@1{sign} ({},0) [{lo}|{hi}] \"{}\" {receiver}",
                    s.name, s.start, s.bits, s.scale, s.unit
                );
                if s.kind == Kind::Float {
                    let _ = writeln!(valtypes, "SIG_VALTYPE_ {id} {} : 1;", s.name);
                }
                if !s.values.is_empty() {
                    let names: Vec<String> = s
                        .values
                        .iter()
                        .map(|(v, n)| format!("{v} \"{n}\""))
                        .collect();
                    let _ = writeln!(value_tables, "VAL_ {id} {} {} ;", s.name, names.join(" "));
                }
            }
            let _ = writeln!(w);
            let _ = writeln!(formats, "BA_ \"VFrameFormat\" BO_ {id} 14;");
            let _ = writeln!(formats, "BA_ \"CANFD_BRS\" BO_ {id} 1;");
        }
    }
    let _ = writeln!(w, "BA_DEF_  \"BusType\" STRING ;");
    let _ = writeln!(
        w,
        "BA_DEF_ BO_  \"VFrameFormat\" ENUM  \"StandardCAN\",\"ExtendedCAN\",\"reserved\",\"J1939PG\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"StandardCAN_FD\",\"ExtendedCAN_FD\";"
    );
    let _ = writeln!(w, "BA_DEF_ BO_  \"CANFD_BRS\" ENUM  \"0\",\"1\";");
    let _ = writeln!(w, "BA_DEF_DEF_  \"BusType\" \"CAN FD\";");
    let _ = writeln!(w, "BA_DEF_DEF_  \"VFrameFormat\" \"StandardCAN_FD\";");
    let _ = writeln!(w, "BA_DEF_DEF_  \"CANFD_BRS\" \"1\";");
    let _ = writeln!(w, "BA_ \"BusType\" \"CAN FD\";");
    out.push_str(&formats);
    out.push_str(&valtypes);
    out.push_str(&value_tables);
    out
}
