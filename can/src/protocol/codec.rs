//! Encoding and decoding of the protocol's frames (layouts in the parent module).

use super::{
    ControlCommand, ControlFrame, DecodeError, FaultCode, FaultFrame, Frame, Function,
    HeartbeatFrame, KnotFrame, Message, NodeId, StateFrame, Status, SyncFrame, MAX_KNOTS,
    MAX_PAYLOAD,
};

/// The frame carrying `message` for `node`.
pub fn encode(node: NodeId, message: &Message) -> Frame {
    let function = message.function();
    let mut data = [0u8; MAX_PAYLOAD];
    let mut w = Writer {
        data: &mut data,
        at: 0,
    };
    match message {
        Message::Knot(k) => {
            w.u32(k.sequence);
            w.u32(k.start_time_us);
            w.u16(k.knot_period_us);
            w.u8(k.index);
            w.u8(k.count);
            w.f32(k.feedforward);
            k.state.iter().for_each(|v| w.f32(*v));
            k.gain.iter().for_each(|v| w.f32(*v));
        }
        Message::State(s) => {
            w.u32(s.time_us);
            w.f32(s.motor_angle);
            w.f32(s.joint_angle);
            w.f32(s.motor_velocity);
            w.f32(s.joint_velocity);
            w.u16(s.current_ma as u16);
            w.u8(s.status.to_byte());
            w.u8(s.sequence);
        }
        Message::Control(c) => {
            w.u8(c.command as u8);
            w.at = 4;
            w.u32(c.watchdog_us);
        }
        Message::Sync(s) => w.u32(s.until_us),
        Message::Fault(fault) => {
            w.u8(fault.code as u8);
            w.at = 4;
            w.u32(fault.time_us);
        }
        Message::Heartbeat(h) => {
            for v in [
                h.time_us,
                h.received,
                h.malformed,
                h.bad_values,
                h.stale,
                h.applied,
                h.incomplete,
                h.watchdog_trips,
            ] {
                w.u32(v);
            }
        }
    }
    let len = function.payload_len();
    Frame::new(function.id(node) as u32, &data[..len]).expect("protocol lengths are FD lengths")
}

/// The node and message a frame carries, or why it is refused.
pub fn decode(frame: &Frame) -> Result<(NodeId, Message), DecodeError> {
    let id = frame.id();
    let node = NodeId::new((id & 0x7F) as u8).ok_or(DecodeError::ReservedNode { id })?;
    let function =
        Function::from_code((id >> 7) as u8).ok_or(DecodeError::UnknownFunction { id })?;
    let data = frame.data();
    if data.len() != function.payload_len() {
        return Err(DecodeError::WrongLength {
            function,
            len: data.len(),
        });
    }
    let r = Reader { data };
    let reserved_zero = |from: usize, to: usize| -> Result<(), DecodeError> {
        match (from..to).find(|&b| data[b] != 0) {
            Some(byte) => Err(DecodeError::Reserved { function, byte }),
            None => Ok(()),
        }
    };
    let message = match function {
        Function::Knot => {
            let (index, count, knot_period_us) = (r.u8(10), r.u8(11), r.u16(8));
            if !(2..=MAX_KNOTS as u8).contains(&count) || index >= count || knot_period_us == 0 {
                return Err(DecodeError::BadKnotLayout {
                    index,
                    count,
                    knot_period_us,
                });
            }
            Message::Knot(KnotFrame {
                sequence: r.u32(0),
                start_time_us: r.u32(4),
                knot_period_us,
                index,
                count,
                feedforward: r.finite(12)?,
                state: [r.finite(16)?, r.finite(20)?, r.finite(24)?, r.finite(28)?],
                gain: [r.finite(32)?, r.finite(36)?, r.finite(40)?, r.finite(44)?],
            })
        }
        Function::State => Message::State(StateFrame {
            time_us: r.u32(0),
            motor_angle: r.finite(4)?,
            joint_angle: r.finite(8)?,
            motor_velocity: r.finite(12)?,
            joint_velocity: r.finite(16)?,
            current_ma: r.u16(20) as i16,
            status: Status::from_byte(r.u8(22))?,
            sequence: r.u8(23),
        }),
        Function::Control => {
            reserved_zero(1, 4)?;
            let command = match r.u8(0) {
                0 => ControlCommand::Disable,
                1 => ControlCommand::Enable,
                _ => return Err(DecodeError::Reserved { function, byte: 0 }),
            };
            Message::Control(ControlFrame {
                command,
                watchdog_us: r.u32(4),
            })
        }
        Function::Sync => Message::Sync(SyncFrame { until_us: r.u32(0) }),
        Function::Fault => {
            reserved_zero(1, 4)?;
            let code = match r.u8(0) {
                1 => FaultCode::Watchdog,
                2 => FaultCode::Plant,
                _ => return Err(DecodeError::Reserved { function, byte: 0 }),
            };
            Message::Fault(FaultFrame {
                code,
                time_us: r.u32(4),
            })
        }
        Function::Heartbeat => Message::Heartbeat(HeartbeatFrame {
            time_us: r.u32(0),
            received: r.u32(4),
            malformed: r.u32(8),
            bad_values: r.u32(12),
            stale: r.u32(16),
            applied: r.u32(20),
            incomplete: r.u32(24),
            watchdog_trips: r.u32(28),
        }),
    };
    Ok((node, message))
}

/// The fuzz target's body: arbitrary bytes as `[id low, id high, payload…]` must never panic;
/// whatever decodes must re-encode to the same bytes (so decoding loses nothing it accepted).
/// Returns the decoded message, if any.
pub fn decode_arbitrary(bytes: &[u8]) -> Option<(NodeId, Message)> {
    let (id_bytes, payload) = bytes.split_at_checked(2)?;
    let id = u16::from_le_bytes([id_bytes[0], id_bytes[1]]) as u32;
    let frame = Frame::new(id, payload).ok()?;
    let (node, message) = decode(&frame).ok()?;
    let again = encode(node, &message);
    assert_eq!(again, frame, "decode → encode must give the bytes back");
    Some((node, message))
}

struct Writer<'a> {
    data: &'a mut [u8; MAX_PAYLOAD],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        self.data[self.at..self.at + bytes.len()].copy_from_slice(bytes);
        self.at += bytes.len();
    }
    fn u8(&mut self, v: u8) {
        self.put(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.put(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.put(&v.to_le_bytes());
    }
}

/// Reads fields of a payload whose length was checked against the function's.
struct Reader<'a> {
    data: &'a [u8],
}

impl Reader<'_> {
    fn bytes<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut b = [0; N];
        b.copy_from_slice(&self.data[at..at + N]);
        b
    }
    fn u8(&self, at: usize) -> u8 {
        self.data[at]
    }
    fn u16(&self, at: usize) -> u16 {
        u16::from_le_bytes(self.bytes(at))
    }
    fn u32(&self, at: usize) -> u32 {
        u32::from_le_bytes(self.bytes(at))
    }
    fn finite(&self, at: usize) -> Result<f32, DecodeError> {
        let value = f32::from_le_bytes(self.bytes(at));
        if value.is_finite() {
            Ok(value)
        } else {
            Err(DecodeError::NonFinite { byte: at, value })
        }
    }
}
